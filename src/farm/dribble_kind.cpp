// The dribble task as a farm task (docs/methods.md, method 2): expert jobs (fsm, rl) run first and
// hand their Q-table and visit counts to the learner jobs of the same seed (scratch, qinit,
// imitative), or a learner reads an expert from an earlier results.h5. Summaries: the learners'
// table (episodes to 80% of the expert, final goal rate, surpassing, area under the curve), the
// experts' evaluation and the learning curves.

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "agents/dribble_agents.hpp"
#include "core/error.hpp"
#include "farm/demos_expert.hpp"
#include "farm/dribble_config.hpp"
#include "farm/expert_file.hpp"
#include "farm/job_world.hpp"
#include "farm/statistics.hpp"
#include "farm/task_kinds.hpp"
#include "io/report.hpp"
#include "io/results_layout.hpp"
#include "learn/encoding_text.hpp"
#include "tasks/episode_loop.hpp"

namespace headstart::farm {

namespace {

using agents::DribbleAgentKind;
namespace layout = io::layout;

// A learner's job attributes: the goal rate of the expert it learned from (the expert's own
// behaviour), of the greedy policy of the Qhat it was handed, and of uniform play on the same
// starts (its summaries compare against all three).
constexpr const char* kExpertGoalRateAttribute = "expert_goal_rate";
constexpr const char* kExpertQhatGoalRateAttribute = "expert_qhat_goal_rate";
constexpr const char* kRandomGoalRateAttribute = "random_goal_rate";
// An expert job's test passes (tasks::DribbleProtocol), each over the same learners' starts: its
// own behaviour (greedy), its table's greedy policy (only the FSM: the RL expert's behaviour is
// that policy), uniform play.
constexpr const char* kTestPhase = "test";
constexpr const char* kTestQhatPhase = "test_qhat";
constexpr const char* kTestRandomPhase = "test_random";

std::vector<std::string> ExpertTestPhases(agents::DribbleAgentKind kind) {
  if (kind == agents::DribbleAgentKind::kFsm) return {kTestPhase, kTestQhatPhase, kTestRandomPhase};
  return {kTestPhase, kTestRandomPhase};
}

agents::DribblePlay PlayOfPhase(const std::string& phase) {
  if (phase == kTestQhatPhase) return agents::DribblePlay::kTableGreedy;
  if (phase == kTestRandomPhase) return agents::DribblePlay::kUniform;
  return agents::DribblePlay::kOwn;
}
// ... and, for the demonstrations expert, how many episodes that rate is over.
constexpr const char* kExpertEpisodesAttribute = "expert_episodes";

bool IsExpertAgent(const std::string& agent) {
  return agents::IsExpert(agents::ParseDribbleAgentKind(agent));
}

// Swept keys a kind of agent does not read: its jobs are not multiplied by them. Scratch reads
// no expert at all: one job per seed, compared in the summary with every expert of the run.
const std::vector<std::string>& IgnoredKeys(const std::string& agent) {
  static const std::vector<std::string> expert = {"dribble.beta",         "dribble.expert",
                                                  "dribble.expert_robot", "dribble.expert_file",
                                                  "dribble.expert_job",   "dribble.episodes"};
  static const std::vector<std::string> scratch = {
      "dribble.beta",        "dribble.expert",     "dribble.expert_robot",
      "dribble.expert_file", "dribble.expert_job", "dribble.expert_episodes",
      "dribble.fsm_values",  "dribble.fsm_explore"};
  static const std::vector<std::string> qinit = {"dribble.beta"};
  static const std::vector<std::string> none;
  if (IsExpertAgent(agent)) return expert;
  const DribbleAgentKind kind = agents::ParseDribbleAgentKind(agent);
  if (kind == DribbleAgentKind::kScratch) return scratch;
  if (kind == DribbleAgentKind::kQInit) return qinit;
  return none;
}

bool IsScratch(const std::string& agent) {
  return agents::ParseDribbleAgentKind(agent) == DribbleAgentKind::kScratch;
}

bool Contains(const std::vector<std::string>& items, const std::string& item) {
  return std::find(items.begin(), items.end(), item) != items.end();
}

// The same id format as ExpandTask.
std::string JobId(const std::string& agent,
                  const std::vector<std::pair<std::string, std::string>>& point,
                  std::int64_t seed_index) {
  return farm::JobId("dribble", agent, point, seed_index);
}

std::string Join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : ",") + item;
  return out;
}

double GoalRate(const std::vector<tasks::EpisodeRecord>& episodes, const std::string& phase) {
  double goals = 0.0, count = 0.0;
  for (const auto& e : episodes) {
    if (e.phase != phase) continue;
    goals += static_cast<double>(e.goals > 0);
    count += 1.0;
  }
  return count > 0 ? goals / count : std::nan("");
}

// The goal rate of the greedy policy of an expert's table: its own test pass for the RL expert
// (its behaviour is that policy), the test_qhat pass for the FSM.
double QhatGoalRate(const std::vector<tasks::EpisodeRecord>& episodes, DribbleAgentKind expert) {
  return GoalRate(episodes, expert == DribbleAgentKind::kRl ? kTestPhase : kTestQhatPhase);
}

// What a learner takes from its expert.
struct ExpertData {
  std::shared_ptr<const learn::ExpertSnapshot> snapshot;
  double goal_rate = std::nan("");         // the expert's own behaviour
  double qhat_goal_rate = std::nan("");    // the greedy policy of the Qhat handed over
  double random_goal_rate = std::nan("");  // uniform play on the expert's test starts
  std::string source;                      // expert job id, or FILE:ID, or demos:FILE
  std::int64_t demo_episodes = 0;          // dribble.expert = demos: the file's episodes
};

void CheckCompatible(const std::string& what, const std::string& encoding,
                     const std::string& actions, const tasks::DribbleEncoding& own_encoding,
                     const std::vector<std::string>& own_actions) {
  if (encoding != own_encoding.Text()) {
    throw InputError(what +
                     ": the expert's state encoding differs from this learner's (dribble.*_edges "
                     "must match):\n" +
                     encoding + "\nvs\n" + own_encoding.Text());
  }
  if (actions != Join(own_actions)) {
    throw InputError(what + ": the expert's actions (" + actions +
                     ") differ from this learner's (" + Join(own_actions) +
                     "); dribble.actions and dribble.humanoid_side_steps must match");
  }
}

std::string TextAttribute(const JobResults& r, const std::string& object, const std::string& name) {
  for (const auto& [o, n, v] : r.attributes) {
    if (o == object && n == name && std::holds_alternative<std::string>(v))
      return std::get<std::string>(v);
  }
  return "";
}

ExpertData ExpertFromJob(const std::string& id, const std::string& agent,
                         const FinishedJobs& finished, const tasks::DribbleEncoding& encoding,
                         const std::vector<std::string>& actions) {
  const auto it = finished.find(id);
  HEADSTART_DEMAND(it != finished.end() && it->second, "expert job " + id + " has not finished");
  const JobResults& r = *it->second;
  const Eigen::MatrixXd* q = nullptr;
  const std::vector<std::int64_t>* visits = nullptr;
  for (const auto& [name, m] : r.matrices)
    if (name == layout::kQValues) q = &m;
  for (const auto& [name, v] : r.int_arrays)
    if (name == layout::kQVisits) visits = &v;
  HEADSTART_DEMAND(q && visits, "expert job " + id + " wrote no " + layout::kQValues + " and " +
                                    layout::kQVisits);
  CheckCompatible("dribble.expert (job " + id + ")",
                  TextAttribute(r, layout::kQGroup, layout::kStateEncodingAttribute),
                  TextAttribute(r, layout::kQGroup, layout::kActionsAttribute), encoding, actions);
  ExpertData data;
  data.snapshot = std::make_shared<const learn::ExpertSnapshot>(*q, *visits);
  data.goal_rate = GoalRate(r.episodes, kTestPhase);
  data.qhat_goal_rate = QhatGoalRate(r.episodes, agents::ParseDribbleAgentKind(agent));
  data.random_goal_rate = GoalRate(r.episodes, kTestRandomPhase);
  data.source = id;
  return data;
}

ExpertData ExpertFromFile(const io::Config& c, const tasks::DribbleEncoding& encoding,
                          const std::vector<std::string>& actions) {
  const ExpertFile file = ReadExpertFile(c, "dribble.expert_file", "dribble.expert_job");
  CheckCompatible("dribble.expert_job = " + file.job, file.state_encoding, file.actions, encoding,
                  actions);
  ExpertData data;
  data.snapshot = std::make_shared<const learn::ExpertSnapshot>(file.q, file.visits);
  data.source = file.path + ":" + file.job;
  double n = 0, k = 0;
  for (std::size_t i = 0; i < file.phases.size(); ++i) {
    if (file.phases[i] != "test") continue;
    n += 1;
    k += static_cast<double>(file.goals[i] > 0);
  }
  if (n > 0) data.goal_rate = k / n;
  return data;
}

// The job's world: an expert trains on starts of its own first (then tests on the learners'), a
// learner trains on the learners' starts.
std::unique_ptr<tasks::DribbleEnv> MakeDribbleEnv(const JobSpec& job,
                                                  std::shared_ptr<const sim::WorldSpec> world) {
  const io::Config& c = *job.config;
  const bool expert = IsExpertAgent(job.agent);
  tasks::DribbleProtocol protocol;
  protocol.expert = expert;
  protocol.training_episodes = expert ? c.GetInt("dribble.expert_episodes") : job.episodes;
  if (expert) {
    protocol.test_episodes = c.GetInt("dribble.eval_episodes");
    protocol.test_phases = ExpertTestPhases(agents::ParseDribbleAgentKind(job.agent));
  }
  return std::make_unique<tasks::DribbleEnv>(std::move(world), DribbleSpecFromConfig(c),
                                             std::move(protocol));
}

class DribbleJob final : public Job {
 public:
  DribbleJob(const JobSpec& job, const ExperimentSpec& experiment, const FinishedJobs& finished)
      : world_(WorldFor(job, experiment)),
        run_seed_(experiment.seed),
        seed_index_(job.seed_index),
        job_hash_(HashString(job.stream_key)),
        spec_(DribbleSpecFromConfig(*job.config)),
        encoding_(spec_),
        actions_(tasks::DribbleActionNames(spec_)) {
    const io::Config& c = *job.config;
    const agents::DribbleLearningParams params = DribbleLearningFromConfig(c);
    const int states = encoding_.states();
    const int actions = static_cast<int>(actions_.size());
    const DribbleAgentKind kind = agents::ParseDribbleAgentKind(job.agent);
    if (agents::IsExpert(kind)) {
      training_episodes_ = c.GetInt("dribble.expert_episodes");
      if (kind == DribbleAgentKind::kFsm) {
        agent_ = std::make_unique<agents::FsmExpert>(
            spec_, states, params, c.GetDouble("dribble.fsm_explore"),
            agents::ParseFsmValues(c.GetString("dribble.fsm_values")));
      } else {
        agent_ = std::make_unique<agents::QLearner>(states, actions, params);
      }
    } else {
      training_episodes_ = job.episodes;
      if (kind == DribbleAgentKind::kScratch) {
        agent_ = std::make_unique<agents::QLearner>(states, actions, params);
      } else if (c.GetString("dribble.expert") == "file") {
        expert_ = ExpertFromFile(c, encoding_, actions_);
      } else if (c.GetString("dribble.expert") == "demos") {
        const DemosExpert demos = DemosExpertFromConfig(c, encoding_, actions_);
        expert_.snapshot = demos.snapshot;
        expert_.goal_rate = demos.goal_rate;  // the demonstrations' own; no Qhat or random play
        expert_.source = "demos:" + demos.source;
        expert_.demo_episodes = demos.episodes;
      } else {
        HEADSTART_DEMAND(job.depends_on.size() == 1, "a dribble learner depends on one expert job");
        const std::string& id = job.depends_on.front();
        const JobSpec* expert_job = experiment.FindJob(id);
        HEADSTART_DEMAND(expert_job != nullptr, "no expert job " + id);
        expert_ = ExpertFromJob(id, expert_job->agent, finished, encoding_, actions_);
      }
      if (expert_.snapshot &&
          (expert_.snapshot->states() != states || expert_.snapshot->actions() != actions)) {
        throw InputError("dribble.expert: the expert's table is " +
                         std::to_string(expert_.snapshot->states()) + " x " +
                         std::to_string(expert_.snapshot->actions()) + ", this learner's " +
                         std::to_string(states) + " x " + std::to_string(actions));
      }
      if (kind == DribbleAgentKind::kQInit)
        agent_ = std::make_unique<agents::QLearner>(*expert_.snapshot, params);
      if (kind == DribbleAgentKind::kImitative) {
        agent_ = std::make_unique<agents::ImitativeLearner>(expert_.snapshot,
                                                            c.GetDouble("dribble.beta"), params);
      }
    }
    HEADSTART_DEMAND(agent_ != nullptr, "unknown dribble agent " + job.agent);
    env_ = MakeDribbleEnv(job, world_);
  }

  tasks::EpisodeRecord RunEpisode(std::int64_t episode) override {
    // Training episodes learn; the rest evaluate greedily (tasks::DribbleProtocol picks the
    // starts).
    const bool train = episode < training_episodes_;
    tasks::AgentSlot slot{agent_.get(),
                          RandomStream(DeriveSeed(run_seed_, "dribble-agent", job_hash_,
                                                  static_cast<std::uint64_t>(episode)))};
    agent_->SetEpisode(std::min(episode, training_episodes_));
    agent_->SetGreedy(!train);
    const tasks::DribbleProtocol& protocol = env_->protocol();
    const int pass = tasks::DribbleTestPass(protocol, episode);
    agent_->SetPlay(pass < 0 ? agents::DribblePlay::kOwn
                             : PlayOfPhase(protocol.test_phases[static_cast<std::size_t>(pass)]));
    return tasks::RunEpisode(*env_, {run_seed_, seed_index_, episode}, {&slot, 1}, train);
  }

  void SetObserver(tasks::EpisodeObserver* observer) override { env_->SetObserver(observer); }

  void CollectResults(JobResults& results) const override {
    const learn::TabularQ& q = agent_->table();
    results.matrices.emplace_back(layout::kQValues, q.values());
    results.int_arrays.emplace_back(layout::kQVisits, q.state_visits());
    results.int_arrays.emplace_back(layout::kQPairVisits, q.pair_visits());
    results.attributes.emplace_back(layout::kQGroup, layout::kStateEncodingAttribute,
                                    encoding_.Text());
    results.attributes.emplace_back(layout::kQGroup, layout::kActionsAttribute, Join(actions_));
    results.attributes.emplace_back(layout::kQGroup, layout::kRobotAttribute,
                                    sim::RobotName(spec_.robot));
    if (expert_.snapshot) {
      results.attributes.emplace_back("", "expert", expert_.source);
      results.attributes.emplace_back("", kExpertGoalRateAttribute, expert_.goal_rate);
      results.attributes.emplace_back("", kExpertQhatGoalRateAttribute, expert_.qhat_goal_rate);
      results.attributes.emplace_back("", kRandomGoalRateAttribute, expert_.random_goal_rate);
      if (expert_.demo_episodes > 0)
        results.attributes.emplace_back("", kExpertEpisodesAttribute, expert_.demo_episodes);
    }
  }

  void SaveState(JobState& state) const override {
    const learn::TabularQ& q = agent_->table();
    state.matrices.emplace_back("q", q.values());
    state.int_arrays.emplace_back("visits", q.state_visits());
    state.int_arrays.emplace_back("pair_visits", q.pair_visits());
  }

  void LoadState(const JobState& state) override {
    const Eigen::MatrixXd* q = state.FindMatrix("q");
    const std::vector<std::int64_t>* visits = state.FindInts("visits");
    const std::vector<std::int64_t>* pairs = state.FindInts("pair_visits");
    if (!q || !visits || !pairs)
      throw InputError("dribble job state: needs q, visits and pair_visits");
    agent_->SetTable(learn::TabularQ(*q, *visits, *pairs));
  }

  const learn::ExpertSnapshot* expert() const { return expert_.snapshot.get(); }

 private:
  std::shared_ptr<const sim::WorldSpec> world_;
  std::uint64_t run_seed_;
  std::int64_t seed_index_;
  std::uint64_t job_hash_;
  tasks::DribbleSpec spec_;
  tasks::DribbleEncoding encoding_;
  std::vector<std::string> actions_;
  std::int64_t training_episodes_ = 0;
  ExpertData expert_;
  std::unique_ptr<agents::TabularDribbleAgent> agent_;
  std::unique_ptr<tasks::DribbleEnv> env_;
};

void AddDribbleKeys(io::ConfigSchema& s) {
  const tasks::DribbleSpec d;
  AddTaskSwitchKeys(s, "dribble",
                    "Run dribble jobs: experts first, then the learners that read them.",
                    "fsm,rl,scratch,qinit,imitative",
                    "Comma-separated agents, one job each per seed: fsm and rl "
                    "(experts), scratch (Q-learning), "
                    "qinit (Q initialised from the expert's Qhat), imitative "
                    "(lambda-mixed with the expert).");
  s.Add(io::StringKey("dribble.robot", "robosapien", "The dribbling robot.",
                      {"robosapien", "humanoid"}));
  s.Add(io::StringKey("dribble.state_source", "vision",
                      "Where the state comes from: vision (ego memory of sightings, with not-seen "
                      "bins) or localisation (the pose filter's estimate for the goal).",
                      {"vision", "localisation"}));
  s.Add(io::StringKey("dribble.actions", "primitive",
                      "Action set: primitive (walk_slow, walk_fast, turn_left, turn_right, stop) "
                      "or macro (behind_ball, to_goal, turn_left, turn_right).",
                      {"primitive", "macro"}));
  s.Add(io::BoolKey("dribble.humanoid_side_steps", false,
                    "The humanoid's own primitive set: adds side_left and side_right (not "
                    "transferable to the RoboSapien)."));
  s.Add(io::StringKey("dribble.starts", "attacking_half",
                      "Start states: easy (behind the ball in front of goal B), attacking_half "
                      "(ball in goal B's half, robot 0.5-1.2 m from it, any heading), field "
                      "(ball anywhere, robot 0.5-2 m from it, any heading), field_facing_away "
                      "(as field, but goal B at least 60 deg to the robot's side or behind it).",
                      {"easy", "attacking_half", "field", "field_facing_away"}));
  s.Add(io::IntKey("dribble.episodes", 300, "1", "Training episodes of every learner job.", 1,
                   1000000));
  s.Add(io::IntKey("dribble.expert_episodes", 400, "1",
                   "Training episodes of an expert (the RL expert learns; the FSM collects "
                   "transitions for its Qhat, see dribble.fsm_values).",
                   1, 1000000));
  s.Add(io::IntKey("dribble.eval_episodes", 50, "1",
                   "Greedy evaluation episodes of an expert after training, on the learners' "
                   "starts: the expert goal rate.",
                   1, 1000000));
  s.Add(io::IntKey("dribble.block", 25, "1", "Episodes per block of the learning curves.", 1,
                   100000));
  s.Add(io::DoubleKey("dribble.decision_hz", d.decision_hz, "Hz",
                      "Decisions per simulated second (also the duel's): physics.hz / n for a "
                      "whole number n of physics steps per decision.",
                      0.1, 60));
  s.Add(io::DoubleKey("dribble.macro_hz", d.macro_hz, "Hz",
                      "Controller updates inside a macro-action (dribble.actions = macro): "
                      "physics.hz / n for a whole number n of physics steps per update, n dividing "
                      "a decision's steps.",
                      0.5, 240));
  s.Add(io::DoubleKey("dribble.episode_seconds", d.episode_seconds, "s",
                      "Time limit of an episode (simulated).", 1, 3600));
  s.Add(io::DoubleKey("dribble.goal_reward", d.goal_reward, "1", "Reward for a goal in goal B.",
                      -1000, 1000));
  s.Add(io::DoubleKey("dribble.out_reward", d.out_reward, "1",
                      "Reward when the ball leaves the field or enters goal A.", -1000, 1000));
  s.Add(io::DoubleKey(
      "dribble.shaping", d.shaping_weight, "1/m",
      "Weight of potential-based ball-to-goal distance shaping (0 = goal reward only).", 0, 100));
  s.Add(io::DoubleKey("dribble.gamma", d.gamma, "1", "Discount per decision.", 0, 1));
  s.Add(io::DoubleKey("dribble.alpha", 0.2, "1",
                      "Step size at episode 0 (constant rule) or unused (inverse_count).", 0.0001,
                      1));
  s.Add(io::DoubleKey("dribble.alpha_final", 0.1, "1",
                      "Step size reached after dribble.decay_episodes (linear schedule).", 0, 1));
  s.Add(io::StringKey("dribble.alpha_rule", "constant",
                      "Step-size rule: constant (the alpha schedule) or inverse_count (1/n(s,a)).",
                      {"constant", "inverse_count"}));
  s.Add(io::DoubleKey("dribble.epsilon", 0.2, "1", "Exploration rate at episode 0.", 0, 1));
  s.Add(io::DoubleKey("dribble.epsilon_final", 0.02, "1",
                      "Exploration rate reached after dribble.decay_episodes (linear schedule).", 0,
                      1));
  s.Add(io::IntKey("dribble.decay_episodes", 200, "1",
                   "Episodes over which alpha and epsilon move linearly to their final values.", 1,
                   1000000));
  s.Add(io::DoubleKey("dribble.fsm_explore", 0.2, "1",
                      "Probability that the FSM expert takes a uniform action while collecting "
                      "transitions (so its Qhat rates the other actions too).",
                      0, 1));
  s.Add(io::StringKey("dribble.fsm_values", "on_policy",
                      "What the FSM expert hands its learners as Qhat: on_policy, Q^FSM (the "
                      "value of an action followed by the FSM's own play; targets bootstrap on "
                      "the FSM's choice), or off_policy (Q-learning from its exploratory play).",
                      {"on_policy", "off_policy"}));
  s.Add(io::DoubleKey("dribble.beta", 0.5, "1",
                      "Imitation rate beta of lambda = c/(1 + c + beta chat): how similar the "
                      "learner is to its expert.",
                      0, 1));
  s.Add(io::StringKey("dribble.expert", "fsm",
                      "The learners' expert: the fsm or rl job of the same seed, file "
                      "(dribble.expert_file, dribble.expert_job), or demos (demonstrations in "
                      "dribble.expert_file, a demos.h5).",
                      {"fsm", "rl", "file", "demos"}));
  s.Add(io::StringKey("dribble.expert_robot", "same",
                      "same: the expert job of the learner's robot; other: of the other robot "
                      "(needs [sweep] dribble.robot = robosapien, humanoid).",
                      {"same", "other"}));
  s.Add(io::StringKey("dribble.expert_file", "",
                      "results.h5 of an earlier run holding the expert (dribble.expert = file), or "
                      "a demos.h5 of demonstrations (dribble.expert = demos). A relative path is "
                      "looked up in the working directory, then in the assets folder."));
  s.Add(io::StringKey("dribble.expert_job", "", "Job id of the expert in dribble.expert_file."));
  s.Add(io::DoubleKey("dribble.memory", d.memory_s, "s",
                      "Vision: how long a ball sighting stays in the ego-centric memory.", 0.01,
                      600));
  s.Add(io::DoubleKey("dribble.goal_memory", d.goal_memory_s, "s",
                      "Vision: how long a goal-post sighting stays in the ego-centric memory.",
                      0.01, 600));
  s.Add(io::DoubleKey("dribble.ball_memory", d.ball_memory_s, "s",
                      "Localisation: how long the last ball sighting is kept.", 0.01, 600));
  s.Add(io::DoubleKey("dribble.humanoid_ball_tilt", RadToDeg(d.humanoid_ball_tilt_rad), "deg",
                      "Humanoid head tilt (down) while looking for the ball.", -90, 90));
  s.Add(io::DoubleKey("dribble.humanoid_goal_tilt", RadToDeg(d.humanoid_goal_tilt_rad), "deg",
                      "Humanoid head tilt (down) while looking for the goal.", -90, 90));
  s.Add(io::StringKey("dribble.ball_bearing_edges", "-180,-45,-15,15,45,180",
                      "Bin edges of the ball bearing (deg, ascending); a not-seen bin is added."));
  s.Add(io::StringKey("dribble.ball_distance_edges", "0,0.35,1.0,20",
                      "Bin edges of the ball distance (m, ascending); a not-seen bin is added."));
  s.Add(io::StringKey("dribble.goal_bearing_edges", "-180,-40,-10,10,40,180",
                      "Bin edges of the goal bearing (deg, ascending); a not-seen bin is added."));
  s.Add(io::StringKey("dribble.goal_distance_edges", "",
                      "Bin edges of the goal distance (m); empty leaves it out of the state."));
}

void ExpandDribble(ExperimentSpec& spec) {
  const io::Config& c = *spec.config;
  if (!c.GetBool("dribble.enabled")) return;
  const std::vector<std::string> agents =
      ListValue(c, "dribble.agents", agents::DribbleAgentNames());
  std::map<std::string, std::string> first_value;  // of every sweep axis
  for (const io::SweepAxis& axis : c.sweep()) first_value[axis.key] = axis.values.front();

  ExperimentSpec grid = spec;
  grid.jobs.clear();  // the grid's jobs alone; spec's others count against the job limit
  ExpandTask(
      grid, "dribble", agents,
      [](JobSpec& job) {
        const io::Config& jc = *job.config;
        job.robot = jc.GetString("dribble.robot");
        job.episodes =
            IsExpertAgent(job.agent)
                ? jc.GetInt("dribble.expert_episodes") +
                      jc.GetInt("dribble.eval_episodes") *
                          static_cast<std::int64_t>(
                              ExpertTestPhases(agents::ParseDribbleAgentKind(job.agent)).size())
                : jc.GetInt("dribble.episodes");
        job.cost_estimate =
            static_cast<double>(job.episodes) * jc.GetDouble("dribble.episode_seconds");
      },
      spec.jobs.size());
  std::vector<JobSpec> experts, learners;
  std::set<std::string> expert_ids;
  for (JobSpec& job : grid.jobs) {
    const std::vector<std::string>& ignored = IgnoredKeys(job.agent);
    bool duplicate = false;
    std::vector<std::pair<std::string, std::string>> point;
    for (const auto& [key, value] : job.sweep_point) {
      if (!Contains(ignored, key)) {
        point.emplace_back(key, value);
      } else if (value != first_value[key]) {
        duplicate = true;
      }
    }
    if (duplicate) continue;
    job.sweep_point = point;
    job.id = JobId(job.agent, point, job.seed_index);
    if (IsExpertAgent(job.agent)) {
      expert_ids.insert(job.id);
      experts.push_back(std::move(job));
    } else {
      learners.push_back(std::move(job));
    }
  }
  for (JobSpec& job : learners) {
    const io::Config& jc = *job.config;
    const std::string expert = jc.GetString("dribble.expert");
    if (expert == "file" || expert == "demos" || IsScratch(job.agent)) continue;
    std::vector<std::pair<std::string, std::string>> point;
    bool robot_swept = false;
    for (const auto& [key, value] : job.sweep_point) {
      if (Contains(IgnoredKeys(expert), key)) continue;
      std::string v = value;
      if (key == "dribble.robot") {
        robot_swept = true;
        if (jc.GetString("dribble.expert_robot") == "other")
          v = v == "humanoid" ? "robosapien" : "humanoid";
      }
      point.emplace_back(key, v);
    }
    if (jc.GetString("dribble.expert_robot") == "other" && !robot_swept) {
      throw InputError(
          jc.Origin("dribble.expert_robot") +
          ": dribble.expert_robot = other needs [sweep] dribble.robot = robosapien, humanoid");
    }
    const std::string id = JobId(expert, point, job.seed_index);
    if (!expert_ids.count(id)) {
      throw InputError(jc.Origin("dribble.expert") + ": dribble.expert = " + expert +
                       " but dribble.agents (" + c.GetString("dribble.agents") +
                       ") makes no expert job " + id + ": add " + expert +
                       " to dribble.agents, or set dribble.expert = file");
    }
    job.depends_on.push_back(id);
  }
  for (auto& job : experts) spec.jobs.push_back(std::move(job));
  for (auto& job : learners) spec.jobs.push_back(std::move(job));
}

// ---------------------------------------------------------------------------------------------
// Summaries

double AttributeNumber(const JobResults& r, const std::string& name) {
  for (const auto& [o, n, v] : r.attributes) {
    if (o.empty() && n == name && std::holds_alternative<double>(v)) return std::get<double>(v);
  }
  return std::nan("");
}

std::int64_t AttributeInt(const JobResults& r, const std::string& name) {
  for (const auto& [o, n, v] : r.attributes) {
    if (o.empty() && n == name && std::holds_alternative<std::int64_t>(v))
      return std::get<std::int64_t>(v);
  }
  return 0;
}

std::vector<double> BlockRates(const std::vector<tasks::EpisodeRecord>& episodes,
                               std::int64_t block) {
  std::vector<double> rates;
  double goals = 0.0;
  std::int64_t n = 0;
  for (const auto& e : episodes) {
    if (e.phase != "train") continue;
    goals += static_cast<double>(e.goals > 0);
    if (++n == block) {
      rates.push_back(goals / static_cast<double>(block));
      goals = 0.0;
      n = 0;
    }
  }
  if (n > 0) rates.push_back(goals / static_cast<double>(n));
  return rates;
}

// An expert a scratch row is compared with: its agent and sweep point, its goal rate and its
// Qhat policy's per seed index.
struct ScratchComparison {
  std::string expert;  // dribble.expert: fsm, rl, file or demos
  std::vector<std::pair<std::string, std::string>> point;
  std::string suffix;  // from learners: the expert keys of their point that name the expert
  std::string label;   // from learners: their point less beta, " key=value" each
  bool from_job = false;
  std::map<std::int64_t, std::pair<double, double>> rates;

  // A scratch group matches when the points agree on every key both have.
  bool Matches(const std::vector<std::pair<std::string, std::string>>& scratch_point) const {
    for (const auto& [key, value] : point) {
      for (const auto& [skey, svalue] : scratch_point) {
        if (key == skey && value != svalue) return false;
      }
    }
    if (from_job) return true;
    return point == scratch_point;  // the learners' point less the expert keys
  }
};

void AddDribbleSummaries(const ExperimentSpec& experiment, const JobResultsView& results,
                         std::vector<SummaryTable>& tables) {
  auto [labels, members] = GroupJobsWithEpisodes(experiment, results, "dribble");

  // Experts: greedy evaluation goal rate.
  SummaryTable experts;
  experts.name = "dribble_experts";
  experts.title =
      "dribble: experts on the learners' starts: goal rate of the expert's own behaviour "
      "(greedy), of the greedy policy of the Qhat it hands over (qhat; the RL expert's behaviour "
      "is that policy) and of uniform play on the same starts (random); mean with 95% percentile "
      "bootstrap interval over seeds; " +
      std::string(kIqmTitleNote);
  std::vector<std::string> e_group;
  std::vector<std::int64_t> e_seeds;
  SeedFigureColumns e_rate("goal_rate", FigureKind::kRate),
      q_rate("qhat_goal_rate", FigureKind::kRate), r_rate("random_goal_rate", FigureKind::kRate),
      t_rate("train_goal_rate", FigureKind::kRate);
  // Learners.
  SummaryTable learners;
  learners.name = "dribble_learners";
  learners.title =
      "dribble: learners over seeds: episodes to 80% of the expert's behaviour (expert) and of "
      "the greedy policy of the Qhat it handed over (qhat), censored at the run's episodes, mean "
      "± 95% Student-t CI; shares of seeds (reached, surpassed) with 95% Wilson intervals; rates "
      "(goal rates, "
      "auc, expert weight) with 95% percentile bootstrap intervals; " +
      std::string(kIqmTitleNote) +
      "; scratch reads no expert: one run per seed, a row per expert it is compared with";
  std::vector<std::string> l_group;
  std::vector<std::int64_t> l_seeds;
  const std::vector<std::pair<std::string, FigureKind>> figures = {
      {"episodes_to_80pct_expert", FigureKind::kMeasure},
      {"reached_80pct", FigureKind::kShare},
      {"final_goal_rate", FigureKind::kRate},
      {"expert_goal_rate", FigureKind::kRate},
      {"surpassed_expert", FigureKind::kShare},
      {"episodes_to_80pct_qhat", FigureKind::kMeasure},
      {"qhat_goal_rate", FigureKind::kRate},
      {"surpassed_qhat", FigureKind::kShare},
      {"auc", FigureKind::kRate},
      {"expert_weight_final", FigureKind::kRate}};
  std::vector<SeedFigureColumns> l_figures;
  for (const auto& [name, kind] : figures) l_figures.emplace_back(name, kind);
  // Demonstrations experts (dribble.expert = demos) run no job: their goal rate is the file's
  // own (episodes with a goal / episodes), keyed by file.
  std::map<std::string, std::pair<double, std::int64_t>> demos;
  // Curves.
  SummaryTable curve;
  curve.name = "dribble_curve";
  curve.title =
      "dribble: goal rate per block of training episodes (mean with 95% percentile bootstrap "
      "interval over seeds)";
  std::vector<std::string> c_group;
  std::vector<std::int64_t> c_block, c_end;
  SeedFigureColumns c_rate("goal_rate", FigureKind::kRate, /*with_iqm=*/false);

  // Scratch reads no expert: its rows compare one run per seed with each expert the other
  // learners of its point read (a row per expert, labelled with the expert keys of their point,
  // e.g. dribble.expert=rl or dribble.expert_robot=other), with the rates those learners carry.
  // Without such learners, with the expert jobs of its point (their groups come first).
  std::vector<ScratchComparison> comparisons;
  bool expert_swept = false;
  for (const JobSpec& job : experiment.jobs) {
    if (job.task != "dribble") continue;
    for (const auto& [key, value] : job.sweep_point) expert_swept |= key == "dribble.expert";
  }
  for (const std::string& label : labels) {
    const std::vector<std::size_t>& jobs = members[label];
    const JobSpec& first = experiment.jobs[jobs.front()];
    if (IsExpertAgent(first.agent) || IsScratch(first.agent)) continue;
    ScratchComparison c;
    c.expert = first.config->GetString("dribble.expert");
    for (const auto& [key, value] : first.sweep_point) {
      if (!Contains(IgnoredKeys("scratch"), key)) c.point.emplace_back(key, value);
      if (key == "dribble.beta") continue;
      // The row's label: the learners' point in its order, less beta.
      c.label += " " + key + "=" + value;
      if (Contains(IgnoredKeys("scratch"), key)) c.suffix += " " + key + "=" + value;
    }
    const auto same = [&](const ScratchComparison& o) {
      return o.point == c.point && o.suffix == c.suffix;
    };
    if (std::any_of(comparisons.begin(), comparisons.end(), same)) continue;
    for (const std::size_t i : jobs) {
      c.rates[experiment.jobs[i].seed_index] = {
          AttributeNumber(results[i], kExpertGoalRateAttribute),
          AttributeNumber(results[i], kExpertQhatGoalRateAttribute)};
    }
    comparisons.push_back(std::move(c));
  }

  for (const std::string& label : labels) {
    const std::vector<std::size_t>& jobs = members[label];
    const JobSpec& first = experiment.jobs[jobs.front()];
    const std::int64_t block = first.config->GetInt("dribble.block");
    std::vector<std::vector<double>> rates;
    for (const std::size_t i : jobs) rates.push_back(BlockRates(results[i].episodes, block));
    std::size_t blocks = rates.front().size();
    for (const auto& r : rates) blocks = std::min(blocks, r.size());
    std::int64_t train_episodes = 0;
    for (const auto& e : results[jobs.front()].episodes) train_episodes += e.phase == "train";
    for (std::size_t b = 0; b < blocks; ++b) {
      std::vector<double> values;
      for (const auto& r : rates) values.push_back(r[b]);
      c_group.push_back(label);
      c_block.push_back(static_cast<std::int64_t>(b));
      c_end.push_back(
          std::min<std::int64_t>(static_cast<std::int64_t>(b + 1) * block, train_episodes));
      c_rate.AddRow(values, label + " block " + std::to_string(b));
    }
    if (IsExpertAgent(first.agent)) {
      const DribbleAgentKind kind = agents::ParseDribbleAgentKind(first.agent);
      std::vector<double> eval, qhat, random, train;
      ScratchComparison c;
      c.expert = first.agent;
      c.point = first.sweep_point;
      c.from_job = true;
      for (const std::size_t i : jobs) {
        eval.push_back(GoalRate(results[i].episodes, kTestPhase));
        qhat.push_back(QhatGoalRate(results[i].episodes, kind));
        random.push_back(GoalRate(results[i].episodes, kTestRandomPhase));
        train.push_back(GoalRate(results[i].episodes, "train"));
        c.rates[experiment.jobs[i].seed_index] = {eval.back(), qhat.back()};
      }
      comparisons.push_back(std::move(c));
      e_group.push_back(label);
      e_seeds.push_back(static_cast<std::int64_t>(jobs.size()));
      e_rate.AddRow(eval, label);
      q_rate.AddRow(qhat, label);
      r_rate.AddRow(random, label);
      t_rate.AddRow(train, label);
      continue;
    }
    if (first.config->GetString("dribble.expert") == "demos" && !IsScratch(first.agent)) {
      const JobResults& r = results[jobs.front()];
      demos[first.config->GetString("dribble.expert_file")] = {
          AttributeNumber(r, kExpertGoalRateAttribute), AttributeInt(r, kExpertEpisodesAttribute)};
    }
    // Per seed: what the learner did, then a row per expert it is compared with.
    const std::size_t n = jobs.size();
    std::vector<double> final_rate(n), auc(n), weight_final(n);
    for (std::size_t k = 0; k < n; ++k) {
      const JobResults& r = results[jobs[k]];
      // The final goal rate: the last fifth of training (at least one block).
      std::vector<const tasks::EpisodeRecord*> train;
      for (const auto& e : r.episodes)
        if (e.phase == "train") train.push_back(&e);
      const std::size_t tail =
          std::max<std::size_t>(static_cast<std::size_t>(block), train.size() / 5);
      double goals = 0.0, weight = 0.0, goals_all = 0.0;
      std::size_t counted = 0;
      for (std::size_t j = train.size() > tail ? train.size() - tail : 0; j < train.size();
           ++j, ++counted) {
        goals += static_cast<double>(train[j]->goals > 0);
        for (const auto& [name, value] : train[j]->measurements)
          if (name == "expert_weight_mean") weight += value;
      }
      for (const auto* e : train) goals_all += static_cast<double>(e->goals > 0);
      final_rate[k] = counted ? goals / static_cast<double>(counted) : std::nan("");
      auc[k] = train.empty() ? std::nan("") : goals_all / static_cast<double>(train.size());
      weight_final[k] = counted ? weight / static_cast<double>(counted) : std::nan("");
    }
    const auto add_row = [&](const std::string& row_label, const std::vector<double>& expert,
                             const std::vector<double>& qhat) {
      std::map<std::string, std::vector<double>> per_seed;
      for (std::size_t k = 0; k < n; ++k) {
        const std::vector<double>& rate = rates[k];
        // The end of the first block at 80 % of `target` (NaN: never, or no target).
        const auto reached_at = [&](double target) {
          for (std::size_t b = 0; b < rate.size() && !std::isnan(target); ++b) {
            if (rate[b] >= 0.8 * target)
              return static_cast<double>(
                  std::min<std::int64_t>(static_cast<std::int64_t>(b + 1) * block, train_episodes));
          }
          return std::nan("");
        };
        const double reached = reached_at(expert[k]);
        const double reached_qhat = reached_at(qhat[k]);
        // No expert to compare with (a scratch run alone) leaves the expert figures empty.
        const bool has_expert = !std::isnan(expert[k]);
        per_seed["episodes_to_80pct_expert"].push_back(!has_expert ? std::nan("")
                                                       : std::isnan(reached)
                                                           ? static_cast<double>(train_episodes)
                                                           : reached);
        per_seed["reached_80pct"].push_back(!has_expert           ? std::nan("")
                                            : std::isnan(reached) ? 0.0
                                                                  : 1.0);
        per_seed["final_goal_rate"].push_back(final_rate[k]);
        per_seed["expert_goal_rate"].push_back(expert[k]);
        per_seed["surpassed_expert"].push_back(!has_expert                 ? std::nan("")
                                               : final_rate[k] > expert[k] ? 1.0
                                                                           : 0.0);
        // Experts without a measured Qhat policy (demonstrations) leave the qhat figures empty.
        per_seed["episodes_to_80pct_qhat"].push_back(std::isnan(qhat[k]) ? std::nan("")
                                                     : std::isnan(reached_qhat)
                                                         ? static_cast<double>(train_episodes)
                                                         : reached_qhat);
        per_seed["qhat_goal_rate"].push_back(qhat[k]);
        per_seed["surpassed_qhat"].push_back(std::isnan(qhat[k])       ? std::nan("")
                                             : final_rate[k] > qhat[k] ? 1.0
                                                                       : 0.0);
        per_seed["auc"].push_back(auc[k]);
        per_seed["expert_weight_final"].push_back(weight_final[k]);
      }
      l_group.push_back(row_label);
      l_seeds.push_back(static_cast<std::int64_t>(n));
      for (std::size_t f = 0; f < figures.size(); ++f)
        l_figures[f].AddRow(per_seed[figures[f].first], row_label);
    };
    if (!IsScratch(first.agent)) {
      std::vector<double> expert(n), qhat(n);
      for (std::size_t k = 0; k < n; ++k) {
        expert[k] = AttributeNumber(results[jobs[k]], kExpertGoalRateAttribute);
        qhat[k] = AttributeNumber(results[jobs[k]], kExpertQhatGoalRateAttribute);
      }
      add_row(label, expert, qhat);
      continue;
    }
    bool compared = false;
    const std::string own_expert = first.config->GetString("dribble.expert");
    const bool from_learners = std::any_of(
        comparisons.begin(), comparisons.end(),
        [&](const ScratchComparison& c) { return !c.from_job && c.Matches(first.sweep_point); });
    for (const ScratchComparison& c : comparisons) {
      if (!c.Matches(first.sweep_point) || (from_learners && c.from_job)) continue;
      std::string suffix = c.suffix;
      std::string row_label = first.agent + c.label;
      if (c.from_job) {
        suffix = " dribble.expert=" + c.expert;
        for (const auto& entry : c.point) {
          const bool shared = std::any_of(first.sweep_point.begin(), first.sweep_point.end(),
                                          [&](const auto& kv) { return kv.first == entry.first; });
          if (!shared) suffix += " " + entry.first + "=" + entry.second;
        }
      }
      // Labels as before: without dribble.expert in the sweep, the configured expert's row is
      // plain "scratch".
      if (!expert_swept && c.expert == own_expert && suffix == " dribble.expert=" + c.expert)
        suffix.clear();
      if (c.from_job) row_label = label + suffix;
      std::vector<double> expert(n, std::nan("")), qhat(n, std::nan(""));
      for (std::size_t k = 0; k < n; ++k) {
        const auto it = c.rates.find(experiment.jobs[jobs[k]].seed_index);
        if (it == c.rates.end()) continue;
        expert[k] = it->second.first;
        qhat[k] = it->second.second;
      }
      add_row(row_label, expert, qhat);
      compared = true;
    }
    if (!compared)
      add_row(label, std::vector<double>(n, std::nan("")), std::vector<double>(n, std::nan("")));
  }
  // One experts row per demonstrations file, its rate's interval over the file's episodes (the
  // seeds column counts them): the demonstrations are one sample of the demonstrator, not seeds.
  for (const auto& [file, rate_episodes] : demos) {
    const auto [rate, episodes] = rate_episodes;
    if (episodes <= 0 || std::isnan(rate)) continue;
    const std::string label = demos.size() == 1 ? "demos" : "demos dribble.expert_file=" + file;
    const auto goals = std::llround(rate * static_cast<double>(episodes));
    std::vector<double> per_episode(static_cast<std::size_t>(episodes), 0.0);
    std::fill_n(per_episode.begin(), std::min<std::int64_t>(goals, episodes), 1.0);
    e_group.push_back(label);
    e_seeds.push_back(episodes);
    e_rate.AddRow(per_episode, label, /*iqm=*/false);
    q_rate.AddRow({}, label, /*iqm=*/false);  // not measured: the demonstrations run no job
    r_rate.AddRow({}, label, /*iqm=*/false);
    if (experts.title.find("demos:") == std::string::npos) {
      experts.title +=
          "; demos: the demonstrations' own goal rate, seeds and intervals over the file's "
          "episodes";
    }
    t_rate.AddRow(per_episode, label, /*iqm=*/false);
  }
  learners.table.columns.push_back({"group", l_group});
  learners.table.columns.push_back({"seeds", l_seeds});
  for (const auto& columns : l_figures) columns.AppendTo(learners.table);
  experts.table.columns = {{"group", e_group}, {"seeds", e_seeds}};
  e_rate.AppendTo(experts.table);
  q_rate.AppendTo(experts.table);
  r_rate.AppendTo(experts.table);
  t_rate.AppendTo(experts.table);
  curve.table.columns = {{"group", c_group}, {"block", c_block}, {"episode_end", c_end}};
  c_rate.AppendTo(curve.table);
  if (!e_group.empty()) tables.push_back(std::move(experts));
  if (!l_group.empty()) tables.push_back(std::move(learners));
  if (!c_group.empty()) tables.push_back(std::move(curve));
}

}  // namespace

TaskKind DribbleTaskKind() {
  TaskKind kind;
  kind.name = "dribble";
  kind.add_keys = AddDribbleKeys;
  kind.expand = ExpandDribble;
  kind.make_job = [](const JobSpec& job, const ExperimentSpec& experiment,
                     const FinishedJobs& finished) {
    return std::unique_ptr<Job>(std::make_unique<DribbleJob>(job, experiment, finished));
  };
  kind.make_env = [](const JobSpec& job, const ExperimentSpec& experiment) {
    return std::unique_ptr<tasks::Env>(MakeDribbleEnv(job, WorldFor(job, experiment)));
  };
  kind.expert_file = [](const JobSpec& job) {
    // Only a learner that learns from an expert reads the file (an expert or scratch does not).
    const std::string expert = job.config->GetString("dribble.expert");
    if ((expert != "file" && expert != "demos") || IsExpertAgent(job.agent) || IsScratch(job.agent))
      return std::string();
    return ResolveInputFile(*job.config, "dribble.expert_file");
  };
  kind.add_summaries = AddDribbleSummaries;
  kind.summary_attributes = {kExpertGoalRateAttribute, kExpertQhatGoalRateAttribute,
                             kRandomGoalRateAttribute, kExpertEpisodesAttribute};
  kind.progress_signal = {"learners' goal rate",
                          [](const JobSpec& job, const tasks::EpisodeRecord& e) {
                            return IsExpertAgent(job.agent) || e.phase != "train" ? std::nan("")
                                   : e.goals > 0                                  ? 1.0
                                                                                  : 0.0;
                          }};
  return kind;
}

}  // namespace headstart::farm
