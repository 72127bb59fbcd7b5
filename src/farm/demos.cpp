#include "farm/demos.hpp"

#include <algorithm>
#include <chrono>
#include <ctime>

#include "agents/dribble_agents.hpp"
#include "core/error.hpp"
#include "core/random.hpp"
#include "farm/dribble_config.hpp"
#include "farm/experiment.hpp"
#include "sim/robot_model.hpp"
#include "tasks/dribble.hpp"
#include "tasks/episode_loop.hpp"

namespace headstart::farm {
namespace {

std::string NowUtc() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

tasks::DribbleObservation ObservationOf(const std::array<double, 4>& raw) {
  tasks::DribbleObservation o;
  o.ball_range_m = raw[0];
  o.ball_bearing_rad = raw[1];
  o.goal_range_m = raw[2];
  o.goal_bearing_rad = raw[3];
  return o;
}

std::string Listed(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// Wraps the driver and keeps what the demos file holds of every decision: the observation and
// action at Act, the reward and the episode's end at Learn (the driver itself does not learn).
class RecordingAgent final : public tasks::Agent {
 public:
  explicit RecordingAgent(tasks::Agent& driver) : driver_(driver) {}

  void BeginEpisode(const tasks::EpisodeKey& key) override {
    episode_ = {};
    driver_.BeginEpisode(key);
  }
  tasks::Action Act(const tasks::Observation& observation, RandomStream& random) override {
    const tasks::Action action = driver_.Act(observation, random);
    HEADSTART_DEMAND(observation.raw.size() == 4, "a dribble observation has 4 raw values");
    episode_.observation.push_back(
        {observation.raw[0], observation.raw[1], observation.raw[2], observation.raw[3]});
    episode_.state.push_back(observation.state_index);
    episode_.action.push_back(action.index);
    return action;
  }
  void Learn(const tasks::Transition& t) override {
    episode_.reward.push_back(t.reward);
    episode_.terminal.push_back(t.terminal ? 1 : 0);
    episode_.truncated.push_back(t.truncated ? 1 : 0);
    episode_.final_state = t.after.state_index;
  }
  void EndEpisode(tasks::Columns& columns) override { driver_.EndEpisode(columns); }

  io::DemoEpisode& episode() { return episode_; }

 private:
  tasks::Agent& driver_;
  io::DemoEpisode episode_;
};

}  // namespace

io::DemoHeader DemoHeaderFor(const io::Config& c, const std::string& source) {
  const tasks::DribbleSpec spec = DribbleSpecFromConfig(c);
  const tasks::DribbleEncoding encoding(spec);
  // The header holds one encoding and action set: a sweep axis that changes them is refused (the
  // others, e.g. dribble.beta, do not concern demonstrations; the base values are used).
  for (const io::SweepAxis& axis : c.sweep()) {
    if (axis.key.rfind("dribble.", 0) != 0) continue;
    for (const std::string& value : axis.values) {
      const io::Config point = c.With(axis.key, value, axis.origin);
      const tasks::DribbleSpec other = DribbleSpecFromConfig(point);
      if (tasks::DribbleEncoding(other).Text() != encoding.Text() ||
          tasks::DribbleActionNames(other) != tasks::DribbleActionNames(spec) ||
          other.robot != spec.robot) {
        throw InputError(axis.origin + ": [sweep] " + axis.key + " = " + value +
                         ": changes the state encoding, actions or robot; demonstrations have "
                         "one: set " +
                         axis.key + " itself (--set " + axis.key +
                         "=VALUE) and drop the sweep axis");
      }
    }
  }
  io::DemoHeader h;
  h.config = c.ToIni();
  h.encoding = encoding.Text();
  h.actions = tasks::DribbleActionNames(spec);
  h.states = encoding.states();
  h.robot = sim::RobotName(spec.robot);
  h.source = source;
  h.version = HEADSTART_VERSION;
  return h;
}

io::DemoFile ImportDemos(const io::Config& c, const std::string& csv_path,
                         const std::vector<io::DemoCsvEpisode>& episodes) {
  io::DemoFile demos;
  demos.header = DemoHeaderFor(c, "import");
  const tasks::DribbleEncoding encoding(DribbleSpecFromConfig(c));
  const std::vector<std::string>& actions = demos.header.actions;
  const std::string now = NowUtc();
  for (const io::DemoCsvEpisode& in : episodes) {
    io::DemoEpisode e;
    e.pacing = "import";
    e.goals = in.goal ? 1 : 0;
    e.wall_time_utc = now;
    for (const io::DemoCsvDecision& d : in.decisions) {
      const auto it = std::find(actions.begin(), actions.end(), d.action);
      if (it == actions.end()) {
        throw InputError(csv_path + ":" + std::to_string(d.line) + ": column action: '" + d.action +
                         "' is not an action of this config (dribble.actions = " +
                         c.GetString("dribble.actions") + "); allowed: " + Listed(actions));
      }
      e.observation.push_back(d.observation);
      e.state.push_back(encoding.Encode(ObservationOf(d.observation)));
      e.action.push_back(it - actions.begin());
      e.reward.push_back(d.reward);
      e.terminal.push_back(d.terminal ? 1 : 0);
      e.truncated.push_back(d.truncated ? 1 : 0);
    }
    // Without the observation after the last decision, a truncation bootstraps from the last
    // decision's own state.
    e.final_state = in.final_observation ? encoding.Encode(ObservationOf(*in.final_observation))
                                         : e.state.back();
    demos.episodes.push_back(std::move(e));
  }
  return demos;
}

io::DemoFile RecordScriptedDemos(const io::Config& c, const ScriptedDemoOptions& options) {
  if (options.driver != "fsm") {
    throw InputError("--driver " + options.driver + ": unknown driver; allowed: fsm");
  }
  if (options.episodes < 1 || options.episodes > 1000000)
    throw InputError("--episodes " + std::to_string(options.episodes) + ": allowed 1 .. 1000000");
  if (!(options.explore >= 0.0 && options.explore <= 1.0))
    throw InputError("--explore " + std::to_string(options.explore) + ": allowed 0 .. 1");
  if (options.seed_index < 0)
    throw InputError("--seed-index " + std::to_string(options.seed_index) + ": allowed 0 or more");
  io::DemoFile demos;
  demos.header = DemoHeaderFor(c, "scripted");
  const tasks::DribbleSpec spec = DribbleSpecFromConfig(c);
  const auto run_seed = static_cast<std::uint64_t>(c.GetInt("run.seed"));
  tasks::DribbleEnv env(BuildWorldSpec(c), spec,
                        tasks::DribbleProtocol{options.episodes, /*expert=*/true});
  // The driver only drives (its table is not written), so what its values mean does not matter.
  agents::FsmExpert driver(spec, env.encoding().states(), DribbleLearningFromConfig(c),
                           options.explore, agents::FsmValues::kOnPolicy);
  driver.SetGreedy(options.explore == 0.0);
  RecordingAgent recorder(driver);
  const std::string now = NowUtc();
  for (std::int64_t episode = 0; episode < options.episodes; ++episode) {
    driver.SetEpisode(episode);
    tasks::AgentSlot slot{&recorder,
                          RandomStream(DeriveSeed(run_seed, "demos-driver",
                                                  static_cast<std::uint64_t>(options.seed_index),
                                                  static_cast<std::uint64_t>(episode)))};
    const tasks::EpisodeRecord record =
        tasks::RunEpisode(env, {run_seed, options.seed_index, episode}, {&slot, 1}, /*learn=*/true);
    io::DemoEpisode& e = recorder.episode();
    // A step whose physics diverged is not learned from (RunEpisode), so its decision has no
    // outcome: the demonstration ends before it, bootstrapping from the state it was taken in.
    if (e.action.size() > e.reward.size()) {
      e.observation.resize(e.reward.size());
      e.state.resize(e.reward.size());
      e.action.resize(e.reward.size());
    }
    if (e.action.empty()) continue;  // diverged at the first decision: nothing to keep
    e.run_seed = static_cast<std::int64_t>(run_seed);
    e.seed_index = options.seed_index;
    e.episode = episode;
    e.pacing = "scripted";
    e.goals = record.goals > 0 ? 1 : 0;
    e.wall_time_utc = now;
    demos.episodes.push_back(std::move(e));
  }
  return demos;
}

}  // namespace headstart::farm
