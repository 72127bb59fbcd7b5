// The duel as a farm task (tasks/duel.hpp): each job is a pairing of two agents on one field.
// Expert jobs (fsm, rl) run first: the expert plays robot 1 against a greedy FSM at robot 0 and
// learns its Qhat and chat (the FSM off-policy while exploring, the RL expert by Q-learning).
// Learner jobs play robot 0 and depend on the expert job of their seed (duel.expert):
//   scratch               Q-learning against the fixed expert
//   imitative             lambda-mixed with the opponent expert's Qhat and chat, against it
//   selfplay              one Q-table playing both robots (learning from both sides)
//   imitative_vs_scratch  an imitative learner (robot 0) against a scratch learner (robot 1)
// After training every job plays greedy test episodes against the fixed expert on evaluation
// starts shared by the seed's jobs; with duel.cross_episodes > 0 every learner then plays that many
// greedy episodes against each expert job of its seed (phase cross_<expert>, on the first test
// starts and world noise, so the opponents are compared on the same episodes): the cross-table.
// Each robot is a dribbler: the dribble section's encoding, actions, perception and learning keys
// apply to both. Summaries: experts' win rate, learners' win/draw/loss against the expert, episodes
// to a 50% training win rate, and curves per block.

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>
#include <string_view>

#include "agents/dribble_agents.hpp"
#include "core/error.hpp"
#include "farm/dribble_config.hpp"
#include "farm/expert_file.hpp"
#include "farm/job_world.hpp"
#include "farm/statistics.hpp"
#include "farm/task_kinds.hpp"
#include "io/results_layout.hpp"
#include "tasks/duel.hpp"
#include "tasks/episode_loop.hpp"

namespace headstart::farm {

namespace {

namespace layout = io::layout;

// A learner's job attribute: the win rate of its expert (its summaries show it beside its own).
constexpr const char* kExpertWinRateAttribute = "expert_win_rate";

enum class Pairing { kFsm, kRl, kScratch, kImitative, kSelfPlay, kImitativeVsScratch };

const std::vector<std::string>& PairingNames() {
  static const std::vector<std::string> names = {"fsm",       "rl",       "scratch",
                                                 "imitative", "selfplay", "imitative_vs_scratch"};
  return names;
}

Pairing ParsePairing(const std::string& name) {
  const auto& names = PairingNames();
  const auto it = std::find(names.begin(), names.end(), name);
  HEADSTART_DEMAND(it != names.end(), "unknown duel pairing " + name);
  return static_cast<Pairing>(it - names.begin());
}

bool IsExpertPairing(const std::string& name) {
  const Pairing p = ParsePairing(name);
  return p == Pairing::kFsm || p == Pairing::kRl;
}

// Swept duel keys an expert does not read: its jobs are not multiplied by them.
constexpr std::array<std::string_view, 4> kExpertIgnored = {"duel.expert", "duel.expert_file",
                                                            "duel.expert_job", "duel.episodes"};

sim::RobotKind ParseKind(const io::Config& c, const std::string& key) {
  const std::string& name = c.GetString(key);
  if (name == "robosapien") return sim::RobotKind::kRoboSapien;
  if (name == "humanoid") return sim::RobotKind::kHumanoid;
  throw InputError(c.Origin(key) + ": " + key + " = '" + name + "': allowed robosapien, humanoid");
}

tasks::DuelSpec DuelSpecFromConfig(const io::Config& c) {
  tasks::DuelSpec s;
  s.dribble = DribbleSpecFromConfig(c);
  s.robots = {ParseKind(c, "duel.robot"), ParseKind(c, "duel.opponent_robot")};
  s.episode_seconds = c.GetDouble("duel.episode_seconds");
  s.concede_reward = c.GetDouble("duel.concede_reward");
  s.opponent_memory_s = c.GetDouble("duel.opponent_memory");
  s.possession_m = c.GetDouble("duel.possession_distance");
  s.opponent_bearing_edges_rad = EdgeList(c, "duel.opponent_bearing_edges", "deg", kPi / 180.0);
  s.opponent_distance_edges_m = EdgeList(c, "duel.opponent_distance_edges", "m", 1.0);
  tasks::ValidateDuelSpec(s);
  return s;
}

std::string Join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : ",") + item;
  return out;
}

double Measurement(const tasks::EpisodeRecord& e, const std::string& name) {
  for (const auto& [n, v] : e.measurements)
    if (n == name) return v;
  return std::nan("");
}

// Share of a job's episodes of one phase with measurement `name` > 0.
double Rate(const std::vector<tasks::EpisodeRecord>& episodes, const std::string& phase,
            const std::string& name) {
  double hits = 0.0, count = 0.0;
  for (const auto& e : episodes) {
    if (e.phase != phase) continue;
    hits += Measurement(e, name) > 0.0 ? 1.0 : 0.0;
    count += 1.0;
  }
  return count > 0 ? hits / count : std::nan("");
}

std::string TextAttribute(const JobResults& r, const std::string& object, const std::string& name) {
  for (const auto& [o, n, v] : r.attributes) {
    if (o == object && n == name && std::holds_alternative<std::string>(v))
      return std::get<std::string>(v);
  }
  return "";
}

double NumberAttribute(const JobResults& r, const std::string& name) {
  for (const auto& [o, n, v] : r.attributes) {
    if (o.empty() && n == name && std::holds_alternative<double>(v)) return std::get<double>(v);
  }
  return std::nan("");
}

// One robot's side of an episode: forwards to its agent, learns only if the agent learns in this
// job, and names the agent's columns after the robot (an agent playing both robots gets both).
class DuelSide final : public tasks::Agent {
 public:
  DuelSide(agents::TabularDribbleAgent* agent, bool learns, std::string prefix)
      : agent_(agent), learns_(learns), prefix_(std::move(prefix)) {}
  void BeginEpisode(const tasks::EpisodeKey& key) override { agent_->BeginEpisode(key); }
  tasks::Action Act(const tasks::Observation& observation, RandomStream& random) override {
    return agent_->Act(observation, random);
  }
  void Learn(const tasks::Transition& transition) override {
    if (learns_) agent_->Learn(transition);
  }
  void EndEpisode(tasks::Columns& columns) override {
    tasks::Columns own;
    agent_->EndEpisode(own);
    for (const auto& [name, value] : own) columns.emplace_back(prefix_ + name, value);
  }
  void Describe(tasks::AgentExtras& extras) const override { agent_->Describe(extras); }

 private:
  agents::TabularDribbleAgent* agent_;
  bool learns_;
  std::string prefix_;
};

struct ExpertData {
  std::shared_ptr<const learn::ExpertSnapshot> snapshot;
  double win_rate = std::nan("");
  std::string source;
};

ExpertData ExpertFromJob(const std::string& id, const FinishedJobs& finished,
                         const tasks::DuelEncoding& encoding,
                         const std::vector<std::string>& actions) {
  const auto it = finished.find(id);
  HEADSTART_DEMAND(it != finished.end() && it->second,
                   "duel expert job " + id + " has not finished");
  const JobResults& r = *it->second;
  const Eigen::MatrixXd* q = nullptr;
  const std::vector<std::int64_t>* visits = nullptr;
  for (const auto& [name, m] : r.matrices)
    if (name == layout::kQValues) q = &m;
  for (const auto& [name, v] : r.int_arrays)
    if (name == layout::kQVisits) visits = &v;
  HEADSTART_DEMAND(q && visits, "duel expert job " + id + " wrote no Q-table");
  if (TextAttribute(r, layout::kQGroup, layout::kStateEncodingAttribute) != encoding.Text() ||
      TextAttribute(r, layout::kQGroup, layout::kActionsAttribute) != Join(actions)) {
    throw InputError("duel.expert (job " + id +
                     "): the expert's state encoding or actions differ from this learner's");
  }
  ExpertData data;
  data.snapshot = std::make_shared<const learn::ExpertSnapshot>(*q, *visits);
  data.win_rate = Rate(r.episodes, "test", "loss_count");  // the expert plays robot 1
  data.source = id;
  return data;
}

// duel.expert = file: a duel job's table as it is, or a dribble job's (e.g. the dribble task's
// RL expert) spread over the opponent bins, each row repeated (DuelEncoding::StateOf), its visit
// counts likewise.
ExpertData ExpertFromFile(const io::Config& c, const tasks::DuelSpec& spec,
                          const tasks::DuelEncoding& encoding,
                          const std::vector<std::string>& actions) {
  const ExpertFile file = ReadExpertFile(c, "duel.expert_file", "duel.expert_job");
  const std::string what = c.Origin("duel.expert_job") + ": duel.expert_job = " + file.job;
  if (file.actions != Join(actions)) {
    throw InputError(what + ": the expert's actions (" + file.actions +
                     ") differ from this learner's (" + Join(actions) + ")");
  }
  ExpertData data;
  data.source = file.path + ":" + file.job;
  if (file.state_encoding == encoding.Text()) {
    data.snapshot = std::make_shared<const learn::ExpertSnapshot>(file.q, file.visits);
    return data;
  }
  const tasks::DribbleEncoding dribble(spec.dribble);
  if (file.state_encoding != dribble.Text() || file.q.rows() != dribble.states() ||
      static_cast<int>(file.visits.size()) != dribble.states()) {
    throw InputError(what +
                     ": the expert's state encoding is neither this duel's nor its dribble part's "
                     "(dribble.*_edges and duel.opponent_*_edges must match):\n" +
                     file.state_encoding + "\nvs\n" + encoding.Text());
  }
  const int k = encoding.opponent_states();
  Eigen::MatrixXd q(static_cast<Eigen::Index>(dribble.states()) * k, file.q.cols());
  std::vector<std::int64_t> visits(static_cast<std::size_t>(q.rows()));
  for (int s = 0; s < dribble.states(); ++s) {
    for (int o = 0; o < k; ++o) {
      const int state = encoding.StateOf(s, o);
      q.row(state) = file.q.row(s);
      visits[static_cast<std::size_t>(state)] = file.visits[static_cast<std::size_t>(s)];
    }
  }
  data.snapshot = std::make_shared<const learn::ExpertSnapshot>(q, visits);
  return data;
}

std::unique_ptr<tasks::DuelEnv> MakeDuelEnv(const JobSpec& job,
                                            std::shared_ptr<const sim::WorldSpec> world) {
  const io::Config& c = *job.config;
  const bool expert = IsExpertPairing(job.agent);
  const std::int64_t training = c.GetInt(expert ? "duel.expert_episodes" : "duel.episodes");
  return std::make_unique<tasks::DuelEnv>(std::move(world), DuelSpecFromConfig(c),
                                          tasks::DuelProtocol{training, expert});
}

class DuelJob final : public Job {
 public:
  DuelJob(const JobSpec& job, const ExperimentSpec& experiment, const FinishedJobs& finished)
      : world_(WorldFor(job, experiment)),
        run_seed_(experiment.seed),
        seed_index_(job.seed_index),
        job_hash_(HashString(job.stream_key)),
        spec_(DuelSpecFromConfig(*job.config)),
        encoding_(spec_),
        actions_(tasks::DribbleActionNames(spec_.dribble)) {
    const io::Config& c = *job.config;
    const agents::DribbleLearningParams params = DribbleLearningFromConfig(c);
    const int states = encoding_.states();
    const int actions = static_cast<int>(actions_.size());
    const double explore = c.GetDouble("dribble.fsm_explore");
    const auto robot_spec = [&](int r) {
      tasks::DribbleSpec s = spec_.dribble;
      s.robot = spec_.robots[static_cast<std::size_t>(r)];
      return s;
    };
    const auto own = [&](std::unique_ptr<agents::TabularDribbleAgent> agent, bool learns) {
      agents_.push_back(std::move(agent));
      learns_.push_back(learns);
      return agents_.back().get();
    };
    const auto fsm = [&](int r, bool learns) {
      // The duel's FSM keeps the off-policy table it has always learned (dribble.fsm_values is
      // a dribble key; README, Duel).
      return own(
          std::make_unique<agents::FsmExpert>(robot_spec(r), states, params, learns ? explore : 0.0,
                                              agents::FsmValues::kOffPolicy),
          learns);
    };
    const auto scratch = [&] {
      return own(std::make_unique<agents::QLearner>(states, actions, params), true);
    };
    const Pairing pairing = ParsePairing(job.agent);
    if (pairing == Pairing::kFsm || pairing == Pairing::kRl) {
      training_episodes_ = c.GetInt("duel.expert_episodes");
      agents::TabularDribbleAgent* opponent = fsm(0, false);
      agents::TabularDribbleAgent* expert = pairing == Pairing::kFsm ? fsm(1, true) : scratch();
      train_ = test_ = {opponent, expert};
      table_ = expert;
      table_robot_ = 1;
    } else {
      training_episodes_ = c.GetInt("duel.episodes");
      const bool from_file = c.GetString("duel.expert") == "file";
      if (from_file) {
        expert_ = ExpertFromFile(c, spec_, encoding_, actions_);
      } else {
        HEADSTART_DEMAND(!job.depends_on.empty(), "a duel learner depends on its expert job");
        expert_ = ExpertFromJob(job.depends_on.front(), finished, encoding_, actions_);
      }
      if (expert_.snapshot->states() != states || expert_.snapshot->actions() != actions) {
        throw InputError("duel.expert: the expert's table does not fit this learner's");
      }
      // The fixed expert at robot 1: a greedy FSM, or the RL expert's (or the file's) table
      // played greedily.
      agents::TabularDribbleAgent* fixed =
          c.GetString("duel.expert") == "fsm"
              ? fsm(1, false)
              : own(std::make_unique<agents::QLearner>(*expert_.snapshot, params), false);
      const auto imitative = [&] {
        return own(std::make_unique<agents::ImitativeLearner>(expert_.snapshot,
                                                              c.GetDouble("dribble.beta"), params),
                   true);
      };
      agents::TabularDribbleAgent* learner = nullptr;
      switch (pairing) {
        case Pairing::kScratch:
          learner = scratch();
          train_ = {learner, fixed};
          break;
        case Pairing::kImitative:
          learner = imitative();
          train_ = {learner, fixed};
          break;
        case Pairing::kSelfPlay:
          learner = scratch();
          train_ = {learner, learner};
          break;
        default:
          learner = imitative();
          train_ = {learner, scratch()};
          break;
      }
      test_ = {learner, fixed};
      table_ = learner;
      table_robot_ = 0;
      test_episodes_ = c.GetInt("duel.eval_episodes");
      cross_episodes_ = c.GetInt("duel.cross_episodes");
      if (cross_episodes_ > 0) {
        // The learner's own expert first; a file's is in no dependency.
        if (from_file) cross_.push_back({"file", fixed});
        for (const std::string& id : job.depends_on) {
          const JobSpec* dependency = experiment.FindJob(id);
          HEADSTART_DEMAND(dependency != nullptr, "duel expert job " + id + " is not in the run");
          agents::TabularDribbleAgent* opponent = nullptr;
          if (!from_file && id == job.depends_on.front()) {
            opponent = fixed;  // the learner's own expert, already playing its tests
          } else if (dependency->agent == "fsm") {
            opponent = fsm(1, false);
          } else {
            const ExpertData data = ExpertFromJob(id, finished, encoding_, actions_);
            opponent = own(std::make_unique<agents::QLearner>(*data.snapshot, params), false);
          }
          cross_.push_back({dependency->agent, opponent});
        }
      }
    }
    env_ = MakeDuelEnv(job, world_);
  }

  tasks::EpisodeRecord RunEpisode(std::int64_t episode) override {
    const bool train = episode < training_episodes_;
    for (std::size_t i = 0; i < agents_.size(); ++i) {
      agents_[i]->SetEpisode(std::min(episode, training_episodes_));
      agents_[i]->SetGreedy(!(train && learns_[i]));
    }
    std::array<agents::TabularDribbleAgent*, 2> playing = train ? train_ : test_;
    // A cross-table episode: the learner against expert k on test start j (same start and world
    // noise as test episode j), recorded under its own index and phase.
    const std::int64_t cross_index = episode - training_episodes_ - test_episodes_;
    std::int64_t key_episode = episode;
    const CrossOpponent* cross = nullptr;
    if (!train && cross_episodes_ > 0 && cross_index >= 0) {
      const std::int64_t k = cross_index / cross_episodes_;
      HEADSTART_DEMAND(k < static_cast<std::int64_t>(cross_.size()), "duel episode beyond the job");
      cross = &cross_[static_cast<std::size_t>(k)];
      playing = {test_[0], cross->agent};
      key_episode = training_episodes_ + cross_index % cross_episodes_;
    }
    std::array<std::unique_ptr<DuelSide>, 2> sides;
    std::vector<tasks::AgentSlot> slots;
    for (int r = 0; r < 2; ++r) {
      sides[static_cast<std::size_t>(r)] = std::make_unique<DuelSide>(
          playing[static_cast<std::size_t>(r)], Learns(playing[static_cast<std::size_t>(r)]),
          env_->labels()[static_cast<std::size_t>(r)] + "_");
      slots.push_back({sides[static_cast<std::size_t>(r)].get(),
                       RandomStream(DeriveSeed(run_seed_, r == 0 ? "duel-agent-0" : "duel-agent-1",
                                               job_hash_, static_cast<std::uint64_t>(episode)))});
    }
    tasks::EpisodeRecord record =
        tasks::RunEpisode(*env_, {run_seed_, seed_index_, key_episode}, slots, train);
    if (cross) {
      record.episode = episode;
      record.phase = "cross_" + cross->name;
    }
    return record;
  }

  void SetObserver(tasks::EpisodeObserver* observer) override { env_->SetObserver(observer); }

  void CollectResults(JobResults& results) const override {
    const learn::TabularQ& q = table_->table();
    results.matrices.emplace_back(layout::kQValues, q.values());
    results.int_arrays.emplace_back(layout::kQVisits, q.state_visits());
    results.int_arrays.emplace_back(layout::kQPairVisits, q.pair_visits());
    results.attributes.emplace_back(layout::kQGroup, layout::kStateEncodingAttribute,
                                    encoding_.Text());
    results.attributes.emplace_back(layout::kQGroup, layout::kActionsAttribute, Join(actions_));
    results.attributes.emplace_back(
        layout::kQGroup, layout::kRobotAttribute,
        sim::RobotName(spec_.robots[static_cast<std::size_t>(table_robot_)]));
    if (expert_.snapshot) {
      results.attributes.emplace_back("", "expert", expert_.source);
      results.attributes.emplace_back("", kExpertWinRateAttribute, expert_.win_rate);
    }
  }

  void SaveState(JobState& state) const override {
    for (std::size_t i = 0; i < agents_.size(); ++i) {
      const learn::TabularQ& q = agents_[i]->table();
      const std::string n = std::to_string(i);
      state.matrices.emplace_back("q" + n, q.values());
      state.int_arrays.emplace_back("visits" + n, q.state_visits());
      state.int_arrays.emplace_back("pair_visits" + n, q.pair_visits());
    }
  }

  void LoadState(const JobState& state) override {
    for (std::size_t i = 0; i < agents_.size(); ++i) {
      const std::string n = std::to_string(i);
      const Eigen::MatrixXd* q = state.FindMatrix("q" + n);
      const std::vector<std::int64_t>* visits = state.FindInts("visits" + n);
      const std::vector<std::int64_t>* pairs = state.FindInts("pair_visits" + n);
      if (!q || !visits || !pairs)
        throw InputError("duel job state: needs q, visits and pair_visits of agent " + n);
      agents_[i]->SetTable(learn::TabularQ(*q, *visits, *pairs));
    }
  }

 private:
  bool Learns(const agents::TabularDribbleAgent* agent) const {
    for (std::size_t i = 0; i < agents_.size(); ++i)
      if (agents_[i].get() == agent) return learns_[i];
    return false;
  }

  std::shared_ptr<const sim::WorldSpec> world_;
  std::uint64_t run_seed_;
  std::int64_t seed_index_;
  std::uint64_t job_hash_;
  tasks::DuelSpec spec_;
  tasks::DuelEncoding encoding_;
  std::vector<std::string> actions_;
  std::int64_t training_episodes_ = 0;
  std::int64_t test_episodes_ = 0, cross_episodes_ = 0;  // learners: per phase and opponent
  struct CrossOpponent {
    std::string name;  // fsm | rl
    agents::TabularDribbleAgent* agent = nullptr;
  };
  std::vector<CrossOpponent> cross_;  // the cross-table's opponents, in dependency order
  ExpertData expert_;
  std::vector<std::unique_ptr<agents::TabularDribbleAgent>>
      agents_;  // owned, in construction order
  std::vector<bool> learns_;
  std::array<agents::TabularDribbleAgent*, 2> train_{}, test_{};  // robot 0, robot 1
  const agents::TabularDribbleAgent* table_ = nullptr;            // the job's stored table
  int table_robot_ = 0;
  std::unique_ptr<tasks::DuelEnv> env_;
};

void AddDuelKeys(io::ConfigSchema& s) {
  const tasks::DuelSpec d;
  AddTaskSwitchKeys(s, "duel",
                    "Run duel jobs: two robots, one ball, each attacking the other's goal; experts "
                    "first, then the learners that play them.",
                    "fsm,rl,scratch,imitative,selfplay,imitative_vs_scratch",
                    "Comma-separated pairings, one job each per seed: fsm and rl (experts at "
                    "robot 1 against a greedy FSM), scratch and imitative (learners against the "
                    "fixed duel.expert; imitative lambda-mixes with its Qhat), selfplay (one "
                    "table plays both robots), imitative_vs_scratch (both learning).");
  s.Add(io::StringKey("duel.robot", "robosapien", "Robot 0 (team 0, attacks goal B): the learner.",
                      {"robosapien", "humanoid"}));
  s.Add(io::StringKey("duel.opponent_robot", "robosapien",
                      "Robot 1 (team 1, attacks goal A): the expert or the opponent learner.",
                      {"robosapien", "humanoid"}));
  s.Add(io::StringKey("duel.expert", "fsm",
                      "The learners' fixed opponent and imitated expert: the fsm or rl duel job of "
                      "the same seed, or file (duel.expert_file, duel.expert_job: a duel job's "
                      "table, or a dribble job's, e.g. the dribble task's RL expert, spread over "
                      "the opponent bins).",
                      {"fsm", "rl", "file"}));
  s.Add(io::StringKey("duel.expert_file", "",
                      "results.h5 of an earlier run holding the expert (duel.expert = file). A "
                      "relative path is looked up in the working directory, then in the assets "
                      "folder."));
  s.Add(io::StringKey("duel.expert_job", "",
                      "Job id inside duel.expert_file, e.g. dribble-rl-s00 or duel-rl-s00."));
  s.Add(
      io::IntKey("duel.episodes", 300, "1", "Training episodes of every learner job.", 1, 1000000));
  s.Add(io::IntKey("duel.expert_episodes", 300, "1",
                   "Training episodes of an expert (the FSM collects transitions for its Qhat, the "
                   "RL expert learns against a greedy FSM).",
                   1, 1000000));
  s.Add(
      io::IntKey("duel.eval_episodes", 50, "1",
                 "Greedy test episodes of every job after training, against the fixed expert "
                 "(experts: against a greedy FSM), on evaluation starts shared by the seed's jobs.",
                 1, 1000000));
  s.Add(io::IntKey("duel.cross_episodes", 0, "1",
                   "Greedy episodes of every learner against each expert of duel.agents after its "
                   "test (the cross-table; they reuse the first test starts). 0: none.",
                   0, 1000000));
  s.Add(io::IntKey("duel.block", 25, "1",
                   "Training episodes per block of the win/draw/loss curves.", 1, 100000));
  s.Add(io::DoubleKey("duel.episode_seconds", d.episode_seconds, "s",
                      "Time limit of a duel episode (simulated); a timeout is a draw.", 1, 3600));
  s.Add(io::DoubleKey(
      "duel.concede_reward", d.concede_reward, "1",
      "Reward of a robot when the ball enters the goal it defends (dribble.goal_reward when it "
      "scores, dribble.out_reward when the ball goes out).",
      -1000, 1000));
  s.Add(io::DoubleKey("duel.opponent_memory", d.opponent_memory_s, "s",
                      "How long a sighting of the opponent stays in a robot's ego-centric memory.",
                      0.01, 600));
  s.Add(io::DoubleKey("duel.possession_distance", d.possession_m, "m",
                      "A robot has the ball while the ball's centre is this close to its centre "
                      "and nearer to it than to the other robot.",
                      0.05, 5));
  s.Add(io::StringKey(
      "duel.opponent_bearing_edges", "-180,-30,30,180",
      "Bin edges of the opponent's bearing (deg, ascending); a not-seen bin is added."));
  s.Add(io::StringKey(
      "duel.opponent_distance_edges", "0,0.6,20",
      "Bin edges of the opponent's distance (m, ascending); a not-seen bin is added."));
}

void ExpandDuel(ExperimentSpec& spec) {
  const io::Config& c = *spec.config;
  if (!c.GetBool("duel.enabled")) return;
  // Duel jobs take their learning and world settings from [dribble] (beta, alpha, epsilon, the
  // bins, ...) at its one value; a [dribble] axis would apply to the dribble jobs only and leave
  // the duel's on the base value without a word.
  for (const io::SweepAxis& axis : c.sweep()) {
    if (axis.key.rfind("dribble.", 0) != 0) continue;
    throw InputError(axis.origin + ": [sweep] " + axis.key +
                     ": duel jobs read the [dribble] keys but are not swept over them (they would "
                     "all use " +
                     axis.key + " = " + c.GetText(axis.key) +
                     "); in a run with duel.enabled give " + axis.key + " one value (--set " +
                     axis.key +
                     "=VALUE, no sweep) or run the duel on its "
                     "own");
  }
  const std::vector<std::string> pairings = ListValue(c, "duel.agents", PairingNames());
  std::map<std::string, std::string> first_value;
  for (const io::SweepAxis& axis : c.sweep()) first_value[axis.key] = axis.values.front();
  ExperimentSpec grid = spec;
  grid.jobs.clear();  // the grid's jobs alone; spec's others count against the job limit
  ExpandTask(
      grid, "duel", pairings,
      [](JobSpec& job) {
        const io::Config& jc = *job.config;
        job.robot = jc.GetString("duel.robot") + "," + jc.GetString("duel.opponent_robot");
        job.episodes =
            jc.GetInt(IsExpertPairing(job.agent) ? "duel.expert_episodes" : "duel.episodes") +
            jc.GetInt("duel.eval_episodes");
        // Two robots and two cameras: about twice a dribble episode of the same length.
        job.cost_estimate =
            2.0 * static_cast<double>(job.episodes) * jc.GetDouble("duel.episode_seconds");
      },
      spec.jobs.size());
  std::vector<JobSpec> experts, learners;
  std::set<std::string> expert_ids;
  for (JobSpec& job : grid.jobs) {
    if (IsExpertPairing(job.agent)) {
      bool duplicate = false;
      std::vector<std::pair<std::string, std::string>> point;
      for (const auto& [key, value] : job.sweep_point) {
        if (std::find(kExpertIgnored.begin(), kExpertIgnored.end(), key) == kExpertIgnored.end())
          point.emplace_back(key, value);
        else if (value != first_value[key])
          duplicate = true;
      }
      if (duplicate) continue;
      job.sweep_point = point;
      job.id = JobId("duel", job.agent, point, job.seed_index);
      expert_ids.insert(job.id);
      experts.push_back(std::move(job));
    } else {
      learners.push_back(std::move(job));
    }
  }
  std::set<const io::Config*> checked_files;
  for (JobSpec& job : learners) {
    const io::Config& jc = *job.config;
    const std::string expert = jc.GetString("duel.expert");
    std::vector<std::pair<std::string, std::string>> point;
    for (const auto& [key, value] : job.sweep_point) {
      if (std::find(kExpertIgnored.begin(), kExpertIgnored.end(), key) == kExpertIgnored.end())
        point.emplace_back(key, value);
    }
    const std::string id = JobId("duel", expert, point, job.seed_index);
    if (expert != "file" && !expert_ids.count(id)) {
      throw InputError(jc.Origin("duel.expert") + ": duel.expert = " + expert +
                       " but duel.agents (" + c.GetString("duel.agents") +
                       ") makes no expert job " + id + ": add " + expert + " to duel.agents");
    }
    if (expert != "file") job.depends_on.push_back(id);
    if (expert == "file" && checked_files.insert(job.config.get()).second) {
      // Checked now, before any folder is touched (a learner with cross-table dependencies is
      // not made at config time).
      const tasks::DuelSpec spec_of_point = DuelSpecFromConfig(jc);
      (void)ExpertFromFile(jc, spec_of_point, tasks::DuelEncoding(spec_of_point),
                           tasks::DribbleActionNames(spec_of_point.dribble));
    }
    // The cross-table's opponents: every other expert job of the seed and sweep point (and a
    // file's expert, which is no job).
    const std::int64_t cross = jc.GetInt("duel.cross_episodes");
    if (cross > 0) {
      for (const char* other : {"fsm", "rl"}) {
        const std::string other_id = JobId("duel", other, point, job.seed_index);
        if (other != expert && expert_ids.count(other_id)) job.depends_on.push_back(other_id);
      }
      const auto opponents =
          static_cast<std::int64_t>(job.depends_on.size()) + (expert == "file" ? 1 : 0);
      job.episodes += cross * opponents;
      job.cost_estimate +=
          2.0 * static_cast<double>(cross * opponents) * jc.GetDouble("duel.episode_seconds");
    }
  }
  for (auto& job : experts) spec.jobs.push_back(std::move(job));
  for (auto& job : learners) spec.jobs.push_back(std::move(job));
}

// ---------------------------------------------------------------------------------------------
// Summaries

struct BlockOutcomes {
  std::vector<double> win, draw, loss;
};

BlockOutcomes Blocks(const std::vector<tasks::EpisodeRecord>& episodes, std::int64_t block) {
  BlockOutcomes out;
  double w = 0, d = 0, l = 0;
  std::int64_t n = 0;
  const auto flush = [&] {
    const double count = static_cast<double>(n);
    out.win.push_back(w / count);
    out.draw.push_back(d / count);
    out.loss.push_back(l / count);
    w = d = l = 0;
    n = 0;
  };
  for (const auto& e : episodes) {
    if (e.phase != "train") continue;
    w += Measurement(e, "win_count") > 0 ? 1 : 0;
    l += Measurement(e, "loss_count") > 0 ? 1 : 0;
    d += Measurement(e, "draw_count") > 0 ? 1 : 0;
    if (++n == block) flush();
  }
  if (n > 0) flush();
  return out;
}

void AddDuelSummaries(const ExperimentSpec& experiment, const JobResultsView& results,
                      std::vector<SummaryTable>& tables) {
  auto [labels, members] = GroupJobsWithEpisodes(experiment, results, "duel");
  SummaryTable experts;
  experts.name = "duel_experts";
  experts.title =
      "duel: experts (robot 1) in greedy test episodes against a greedy FSM at robot 0: win and "
      "draw "
      "rates, mean with 95% percentile bootstrap interval over seeds; " +
      std::string(kIqmTitleNote);
  std::vector<std::string> e_group;
  std::vector<std::int64_t> e_seeds;
  SeedFigureColumns e_win("win_rate", FigureKind::kRate), e_draw("draw_rate", FigureKind::kRate);

  SummaryTable learners;
  learners.name = "duel_learners";
  learners.title =
      "duel: learners (robot 0) over seeds: greedy test win/draw/loss rates against the fixed "
      "expert and "
      "the final training win rate (95% percentile bootstrap), episodes to a 50% training win rate "
      "(censored at the training episodes; 95% Student-t), share of seeds reaching it (95% "
      "Wilson); " +
      std::string(kIqmTitleNote);
  std::vector<std::string> l_group, l_expert;
  std::vector<std::int64_t> l_seeds;
  const std::vector<std::pair<std::string, FigureKind>> figures = {
      {"test_win_rate", FigureKind::kRate},
      {"test_draw_rate", FigureKind::kRate},
      {"test_loss_rate", FigureKind::kRate},
      {"final_train_win_rate", FigureKind::kRate},
      {"episodes_to_50pct_win", FigureKind::kMeasure},
      {"reached_50pct_win", FigureKind::kShare},
      {"expert_win_rate", FigureKind::kRate}};
  std::vector<SeedFigureColumns> l_figures;
  for (const auto& [name, kind] : figures) l_figures.emplace_back(name, kind);

  SummaryTable cross;
  cross.name = "duel_cross";
  cross.title =
      "duel: the cross-table, every learner (robot 0, greedy) against each expert of its seed "
      "(duel.cross_episodes episodes on the same starts): win/draw/loss rates, mean with 95% "
      "percentile bootstrap interval over seeds; " +
      std::string(kIqmTitleNote);
  std::vector<std::string> x_group, x_opponent;
  std::vector<std::int64_t> x_seeds;
  SeedFigureColumns x_win("win_rate", FigureKind::kRate), x_draw("draw_rate", FigureKind::kRate),
      x_loss("loss_rate", FigureKind::kRate);

  SummaryTable curve;
  curve.name = "duel_curve";
  curve.title =
      "duel: robot 0's win, draw and loss rates per block of training episodes (mean with 95% "
      "percentile "
      "bootstrap interval over seeds)";
  std::vector<std::string> c_group;
  std::vector<std::int64_t> c_block, c_end;
  SeedFigureColumns c_win("win_rate", FigureKind::kRate, false),
      c_draw("draw_rate", FigureKind::kRate, false), c_loss("loss_rate", FigureKind::kRate, false);

  for (const std::string& label : labels) {
    const std::vector<std::size_t>& jobs = members[label];
    const JobSpec& first = experiment.jobs[jobs.front()];
    const std::int64_t block = first.config->GetInt("duel.block");
    std::vector<BlockOutcomes> outcomes;
    for (const std::size_t i : jobs) outcomes.push_back(Blocks(results[i].episodes, block));
    std::size_t blocks = outcomes.front().win.size();
    for (const auto& o : outcomes) blocks = std::min(blocks, o.win.size());
    std::int64_t train_episodes = 0;
    for (const auto& e : results[jobs.front()].episodes) train_episodes += e.phase == "train";
    for (std::size_t b = 0; b < blocks; ++b) {
      std::vector<double> w, d, l;
      for (const auto& o : outcomes) {
        w.push_back(o.win[b]);
        d.push_back(o.draw[b]);
        l.push_back(o.loss[b]);
      }
      c_group.push_back(label);
      c_block.push_back(static_cast<std::int64_t>(b));
      c_end.push_back(
          std::min<std::int64_t>(static_cast<std::int64_t>(b + 1) * block, train_episodes));
      const std::string row = label + " block " + std::to_string(b);
      c_win.AddRow(w, row);
      c_draw.AddRow(d, row);
      c_loss.AddRow(l, row);
    }
    if (IsExpertPairing(first.agent)) {
      std::vector<double> win, draw;
      for (const std::size_t i : jobs) {
        win.push_back(Rate(results[i].episodes, "test", "loss_count"));
        draw.push_back(Rate(results[i].episodes, "test", "draw_count"));
      }
      e_group.push_back(label);
      e_seeds.push_back(static_cast<std::int64_t>(jobs.size()));
      e_win.AddRow(win, label);
      e_draw.AddRow(draw, label);
      continue;
    }
    std::map<std::string, std::vector<double>> per_seed;
    for (std::size_t k = 0; k < jobs.size(); ++k) {
      const JobResults& r = results[jobs[k]];
      const std::vector<double>& win = outcomes[k].win;
      double reached = std::nan("");
      for (std::size_t b = 0; b < win.size() && std::isnan(reached); ++b) {
        if (win[b] >= 0.5)
          reached = static_cast<double>(
              std::min<std::int64_t>(static_cast<std::int64_t>(b + 1) * block, train_episodes));
      }
      std::vector<const tasks::EpisodeRecord*> train;
      for (const auto& e : r.episodes)
        if (e.phase == "train") train.push_back(&e);
      const std::size_t tail =
          std::max<std::size_t>(static_cast<std::size_t>(block), train.size() / 5);
      double wins = 0.0, counted = 0.0;
      for (std::size_t j = train.size() > tail ? train.size() - tail : 0; j < train.size();
           ++j, counted += 1.0) {
        wins += Measurement(*train[j], "win_count") > 0 ? 1.0 : 0.0;
      }
      per_seed["test_win_rate"].push_back(Rate(r.episodes, "test", "win_count"));
      per_seed["test_draw_rate"].push_back(Rate(r.episodes, "test", "draw_count"));
      per_seed["test_loss_rate"].push_back(Rate(r.episodes, "test", "loss_count"));
      per_seed["final_train_win_rate"].push_back(counted > 0 ? wins / counted : std::nan(""));
      per_seed["episodes_to_50pct_win"].push_back(
          std::isnan(reached) ? static_cast<double>(train_episodes) : reached);
      per_seed["reached_50pct_win"].push_back(std::isnan(reached) ? 0.0 : 1.0);
      per_seed["expert_win_rate"].push_back(NumberAttribute(r, kExpertWinRateAttribute));
    }
    for (const char* opponent : {"file", "fsm", "rl"}) {
      const std::string phase = std::string("cross_") + opponent;
      std::vector<double> win, draw, loss;
      for (const std::size_t i : jobs) {
        const double w = Rate(results[i].episodes, phase, "win_count");
        if (std::isnan(w)) continue;  // no such opponent in this job
        win.push_back(w);
        draw.push_back(Rate(results[i].episodes, phase, "draw_count"));
        loss.push_back(Rate(results[i].episodes, phase, "loss_count"));
      }
      if (win.empty()) continue;
      x_group.push_back(label);
      x_opponent.push_back(opponent);
      x_seeds.push_back(static_cast<std::int64_t>(win.size()));
      x_win.AddRow(win, label + " vs " + opponent);
      x_draw.AddRow(draw, label + " vs " + opponent);
      x_loss.AddRow(loss, label + " vs " + opponent);
    }
    l_group.push_back(label);
    l_expert.push_back(first.config->GetString("duel.expert"));
    l_seeds.push_back(static_cast<std::int64_t>(jobs.size()));
    for (std::size_t f = 0; f < figures.size(); ++f)
      l_figures[f].AddRow(per_seed[figures[f].first], label);
  }
  experts.table.columns = {{"group", e_group}, {"seeds", e_seeds}};
  e_win.AppendTo(experts.table);
  e_draw.AppendTo(experts.table);
  learners.table.columns = {{"group", l_group}, {"opponent", l_expert}, {"seeds", l_seeds}};
  for (const auto& columns : l_figures) columns.AppendTo(learners.table);
  cross.table.columns = {{"group", x_group}, {"opponent", x_opponent}, {"seeds", x_seeds}};
  x_win.AppendTo(cross.table);
  x_draw.AppendTo(cross.table);
  x_loss.AppendTo(cross.table);
  curve.table.columns = {{"group", c_group}, {"block", c_block}, {"episode_end", c_end}};
  c_win.AppendTo(curve.table);
  c_draw.AppendTo(curve.table);
  c_loss.AppendTo(curve.table);
  if (!e_group.empty()) tables.push_back(std::move(experts));
  if (!l_group.empty()) tables.push_back(std::move(learners));
  if (!x_group.empty()) tables.push_back(std::move(cross));
  if (!c_group.empty()) tables.push_back(std::move(curve));
}

}  // namespace

TaskKind DuelTaskKind() {
  TaskKind kind;
  kind.name = "duel";
  kind.add_keys = AddDuelKeys;
  kind.expand = ExpandDuel;
  kind.make_job = [](const JobSpec& job, const ExperimentSpec& experiment,
                     const FinishedJobs& finished) {
    return std::unique_ptr<Job>(std::make_unique<DuelJob>(job, experiment, finished));
  };
  kind.expert_file = [](const JobSpec& job) {
    // The learners read it; the duel's own experts (fsm, rl pairings) train without one.
    if (job.config->GetString("duel.expert") != "file" || IsExpertPairing(job.agent))
      return std::string();
    return ResolveInputFile(*job.config, "duel.expert_file");
  };
  kind.add_summaries = AddDuelSummaries;
  // The cross-table's episodes are against other opponents (every expert): they are duel_cross's,
  // and would otherwise mix into a learner's figures against its own opponent.
  kind.in_episode_summary = [](const std::string& phase) { return phase.rfind("cross_", 0) != 0; };
  kind.episode_summary_text = "train and test episodes (not the cross-table's, see duel_cross)";
  kind.summary_attributes = {kExpertWinRateAttribute};
  kind.progress_signal = {
      "learners' win rate", [](const JobSpec& job, const tasks::EpisodeRecord& e) {
        return IsExpertPairing(job.agent) || e.phase != "train" ? std::nan("")
                                                                : static_cast<double>(e.goals > 0);
      }};
  return kind;
}

}  // namespace headstart::farm
