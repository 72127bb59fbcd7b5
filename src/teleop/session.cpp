#include "teleop/session.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <sstream>

#include "core/error.hpp"
#include "farm/dribble_config.hpp"
#include "farm/experiment.hpp"
#include "farm/job_world.hpp"
#include "farm/progress.hpp"
#include "farm/replay_recorder.hpp"
#include "io/h5.hpp"
#include "io/replay.hpp"
#include "sim/robot_model.hpp"
#include "tasks/episode_loop.hpp"

namespace headstart::teleop {

using nlohmann::json;

namespace {

// The page's keys per action name: letters the replay viewer leaves free (it uses space, arrows,
// , . home end - + ? and 1-9).
struct DefaultKey {
  const char* action;
  const char* key;
};
constexpr DefaultKey kDefaultKeys[] = {
    {"walk_slow", "w"},  {"walk_fast", "r"},   {"turn_left", "a"},
    {"turn_right", "d"}, {"stop", "s"},        {"side_left", "q"},
    {"side_right", "e"}, {"behind_ball", "b"}, {"to_goal", "g"},
};

// A client's text as messages echo it: io::ShownValue, and bytes beyond ASCII as \xNN too, so an
// error message is valid UTF-8 JSON whatever arrived.
std::string Shown(const std::string& text) {
  std::string out;
  for (const char c : io::ShownValue(text)) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte < 0x80) {
      out += c;
    } else {
      char hex[5];
      std::snprintf(hex, sizeof hex, "\\x%02x", byte);
      out += hex;
    }
  }
  return out;
}

// Bit for bit, NaN equal to NaN (a not-seen value).
bool Same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

std::string Number(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

// The person's decisions: Act hands the environment the action the key asked for, and remembers
// the observation it was taken on (the demonstration's row).
class PersonAgent final : public tasks::Agent {
 public:
  int next = -1;
  tasks::Observation last;
  tasks::Action Act(const tasks::Observation& observation, RandomStream& /*random*/) override {
    last = observation;
    tasks::Action action;
    action.index = next;
    return action;
  }
};

std::array<double, 4> RawRow(const tasks::Observation& observation) {
  HEADSTART_DEMAND(observation.raw.size() >= 4, "a dribble observation has four raw values");
  return {observation.raw[0], observation.raw[1], observation.raw[2], observation.raw[3]};
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The world

TeleopWorld TeleopWorldFromConfig(const io::Config& config, const std::string& job_id) {
  // Learners whose expert file does not exist yet are not made: it may be the demonstrations
  // this session records.
  const farm::ExperimentSpec experiment = farm::BuildExperiment(
      std::make_shared<const io::Config>(config), farm::JobChecks::kSkipMissingExpertFiles);
  const farm::JobSpec* job = nullptr;
  std::string ids;
  for (const farm::JobSpec& j : experiment.jobs) {
    if (j.task != "dribble") continue;
    if (job_id.empty() || j.id == job_id) {
      job = &j;
      break;
    }
    if (ids.size() < 400) ids += (ids.empty() ? "" : ", ") + j.id;
  }
  if (job == nullptr) {
    // Where dribble.enabled was set, or that it was not.
    const std::string& origin = config.Origin("dribble.enabled");
    const std::string enabled =
        origin == io::kDefaultOrigin
            ? "dribble.enabled is not set (default " + config.GetText("dribble.enabled") + ")"
            : origin + ": dribble.enabled = " + config.GetText("dribble.enabled");
    throw InputError(job_id.empty()
                         ? enabled +
                               ": the config makes no dribble job (teleop drives the dribble "
                               "robot: set dribble.enabled = true and dribble.agents)"
                         : "--job " + job_id +
                               ": the config makes no such dribble job (its "
                               "dribble jobs: " +
                               ids + ")");
  }
  // The job's config carries its sweep point; without the [sweep] section (ToIni puts it last)
  // the text rebuilds this one world.
  std::string text = job->config->ToIni();
  if (const std::size_t at = text.find("\n[sweep]\n"); at != std::string::npos) text.resize(at + 1);
  if (text.rfind("[sweep]\n", 0) == 0) text.clear();
  TeleopWorld world = TeleopWorldFromText(text, "the config");
  world.job_id = job->id;
  world.seed_index = job->seed_index;
  return world;
}

TeleopWorld TeleopWorldFromText(const std::string& config_text, const std::string& what) {
  std::shared_ptr<const io::Config> config;
  try {
    config = std::make_shared<const io::Config>(
        io::LoadConfigText(farm::ExperimentSchema(), config_text, what + " (its config)"));
  } catch (const InputError& e) {
    throw InputError(what + ": its config does not load with this headstart: " + e.what());
  }
  TeleopWorld world;
  world.config = config;
  world.config_text = config->ToIni();
  world.world = farm::BuildWorldSpec(*config);
  world.spec = farm::DribbleSpecFromConfig(*config);
  world.run_seed = static_cast<std::uint64_t>(config->GetInt("run.seed"));
  return world;
}

std::unique_ptr<tasks::DribbleEnv> MakeTeleopEnv(const TeleopWorld& world, bool expert_starts) {
  return std::make_unique<tasks::DribbleEnv>(
      world.world, world.spec,
      tasks::DribbleProtocol{std::numeric_limits<std::int64_t>::max(), expert_starts});
}

io::DemoHeader TeleopDemoHeader(const TeleopWorld& world, const std::string& version) {
  const tasks::DribbleEncoding encoding(world.spec);
  io::DemoHeader header;
  header.config = world.config_text;
  header.encoding = encoding.Text();
  header.actions = tasks::DribbleActionNames(world.spec);
  header.states = encoding.states();
  header.robot = sim::RobotName(world.spec.robot);
  header.source = "teleop";
  header.version = version;
  return header;
}

Pacing ParsePacing(const std::string& text) {
  if (text == "turn") return Pacing::kTurn;
  if (text == "realtime") return Pacing::kRealtime;
  throw InputError("--pacing " + io::ShownValue(text) +
                   ": allowed turn (one decision per key press) or realtime (the world at "
                   "wall-clock speed, the held key acts)");
}

std::string PacingName(Pacing pacing) { return pacing == Pacing::kTurn ? "turn" : "realtime"; }

std::vector<KeyBinding> KeyBindings(const std::vector<std::string>& action_names) {
  std::vector<KeyBinding> bindings;
  for (std::size_t a = 0; a < action_names.size(); ++a) {
    for (const DefaultKey& d : kDefaultKeys) {
      if (action_names[a] == d.action) bindings.push_back({d.key, d.action, static_cast<int>(a)});
    }
  }
  bindings.push_back({kStartOverKey, "start over", -1});
  return bindings;
}

const KeyBinding* FindBinding(const std::vector<KeyBinding>& bindings, const std::string& key) {
  for (const KeyBinding& b : bindings) {
    if (b.key == key) return &b;
  }
  return nullptr;
}

// ---------------------------------------------------------------------------------------------
// The session

// One episode in progress: the env, the person's agent, the stepper, the rows so far.
class TeleopSession::Driver {
 public:
  Driver(const TeleopWorld& world, const tasks::EpisodeKey& key, bool live_replay)
      : env(MakeTeleopEnv(world)), key_(key), robot_(sim::RobotName(world.spec.robot)) {
    if (live_replay) {
      recorder.emplace(world.world);
      env->SetObserver(&*recorder);
    }
    slot.agent = &agent;
    stepper = std::make_unique<tasks::EpisodeStepper>(*env, key_, std::span(&slot, 1), false);
  }

  // One decision; the row it adds.
  void Decide(int action) {
    agent.next = action;
    stepper->Step();
    const tasks::StepOutcome& outcome = env->outcome();
    demo.observation.push_back(RawRow(agent.last));
    demo.state.push_back(agent.last.state_index);
    demo.action.push_back(action);
    demo.reward.push_back(outcome.rewards.at(0));
    demo.terminal.push_back(outcome.terminal ? 1 : 0);
    demo.truncated.push_back(outcome.truncated ? 1 : 0);
  }

  // The finished episode as a demonstration.
  io::DemoEpisode Finish(const std::string& pacing, tasks::EpisodeRecord& record) {
    record = stepper->Finish();
    demo.run_seed = static_cast<std::int64_t>(key_.run_seed);
    demo.seed_index = key_.seed_index;
    demo.episode = key_.episode;
    demo.pacing = pacing;
    demo.goals = record.goals;
    demo.final_state = env->Observe(0).state_index;
    demo.wall_time_utc = farm::UtcNow("%Y-%m-%dT%H:%M:%SZ");
    return demo;
  }

  // The replay of the episode so far (the recorder keeps recording).
  json Replay(const std::string& pacing) const {
    if (!recorder) return nullptr;
    farm::ReplayRecorder copy = *recorder;
    io::Replay replay = copy.Take();
    replay.title = "teleop episode " + std::to_string(key_.episode);
    replay.meta = {{"robot", robot_},
                   {"pacing", pacing},
                   {"run seed", std::to_string(key_.run_seed)},
                   {"seed index", std::to_string(key_.seed_index)},
                   {"episode", std::to_string(key_.episode)}};
    for (io::ReplayDecisions& d : replay.decisions) d.reward_name = "reward";
    return json::parse(io::ReplayJson(replay));
  }

  std::unique_ptr<tasks::DribbleEnv> env;
  PersonAgent agent;
  tasks::AgentSlot slot;
  std::optional<farm::ReplayRecorder> recorder;
  std::unique_ptr<tasks::EpisodeStepper> stepper;
  io::DemoEpisode demo;

 private:
  tasks::EpisodeKey key_;
  std::string robot_;
};

TeleopSession::TeleopSession(TeleopWorld world, Options options, EpisodeSink sink)
    : world_(std::move(world)),
      options_(options),
      sink_(std::move(sink)),
      action_names_(tasks::DribbleActionNames(world_.spec)),
      bindings_(KeyBindings(action_names_)),
      episode_(options.first_episode),
      recorded_(options.recorded),
      recorded_goals_(options.recorded_goals) {
  StartEpisode();
}

TeleopSession::~TeleopSession() = default;

void TeleopSession::StartEpisode() {
  driver_ = std::make_unique<Driver>(
      world_, tasks::EpisodeKey{world_.run_seed, world_.seed_index, episode_},
      options_.live_replay);
}

std::int64_t TeleopSession::decisions() const { return driver_->stepper->decisions(); }

double TeleopSession::decision_period_s() const { return 1.0 / world_.spec.decision_hz; }

json TeleopSession::Error(const std::string& message) {
  return json{{"type", "error"}, {"message", message}};
}

json TeleopSession::Hello() const {
  json keys = json::array();
  for (const KeyBinding& b : bindings_) keys.push_back({{"key", b.key}, {"action", b.action}});
  json hello = {{"type", "hello"},
                {"pacing", PacingName(options_.pacing)},
                {"robot", sim::RobotName(world_.spec.robot)},
                {"actions", action_names_},
                {"keys", keys},
                {"decision_period_s", decision_period_s()},
                {"episode_seconds", world_.spec.episode_seconds},
                {"job", world_.job_id}};
  hello["state"] = State();
  return hello;
}

json TeleopSession::State() const {
  json state = {{"type", "state"},
                {"episode", episode_},
                {"decision", decisions()},
                {"recorded", recorded_},
                {"recorded_goals", recorded_goals_},
                {"held", held_ ? json(action_names_[static_cast<std::size_t>(*held_)]) : json()}};
  state["replay"] = driver_->Replay(PacingName(options_.pacing));
  return state;
}

std::vector<json> TeleopSession::Decide(int action) {
  const learn::ActionMask& allowed = driver_->env->Observe(0).allowed;
  if (!allowed.empty() && !allowed[static_cast<std::size_t>(action)]) {
    return {Error("action " + action_names_[static_cast<std::size_t>(action)] +
                  " is not allowed in this state")};
  }
  driver_->Decide(action);
  if (!driver_->env->done()) return {State()};
  // The episode ended: record it, then start the next one.
  tasks::EpisodeRecord record;
  const io::DemoEpisode demo = driver_->Finish(PacingName(options_.pacing), record);
  std::vector<json> out;
  json end = {{"type", "episode_end"},
              {"episode", episode_},
              {"decisions", record.decisions},
              {"goals", record.goals},
              {"return", record.return_value},
              {"terminal", demo.terminal.back() == 1},
              {"truncated", demo.truncated.back() == 1},
              {"replay", driver_->Replay(PacingName(options_.pacing))}};
  try {
    recorded_ = sink_(demo);
    recorded_goals_ += record.goals;
    summaries_.push_back({episode_, record.decisions, record.goals, record.return_value,
                          demo.terminal.back() == 1, demo.truncated.back() == 1});
    end["recorded"] = true;
  } catch (const std::exception& e) {
    end["recorded"] = false;
    out.push_back(Error(std::string("episode ") + std::to_string(episode_) +
                        " was not recorded: " + e.what()));
  }
  end["recorded_episodes"] = recorded_;
  end["recorded_goals"] = recorded_goals_;
  out.insert(out.begin(), end);
  ++episode_;
  StartEpisode();
  out.push_back(State());
  return out;
}

std::vector<json> TeleopSession::Handle(const std::string& text) {
  json message;
  std::vector<std::string> fields;  // the message's own, as sent (the parser keeps a repeat's last)
  try {
    message = json::parse(text, [&fields](int depth, json::parse_event_t event, json& parsed) {
      if (depth == 1 && event == json::parse_event_t::key)
        fields.push_back(parsed.get<std::string>());
      return true;
    });
  } catch (const json::exception&) {
    return {Error("not JSON: send {\"type\":\"key\",\"key\":K,\"down\":true|false}")};
  }
  if (!message.is_object() || !message.contains("type") || !message["type"].is_string())
    return {Error("a message is a JSON object with a string \"type\" (allowed: key)")};
  // A misspelt "down" would otherwise read as its default, a press.
  std::sort(fields.begin(), fields.end());
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i > 0 && fields[i] == fields[i - 1])
      return {Error("field \"" + Shown(fields[i]) + "\" is given twice")};
    if (fields[i] != "type" && fields[i] != "key" && fields[i] != "down" && fields[i] != "repeat")
      return {
          Error("unknown field \"" + Shown(fields[i]) + "\" (allowed: type, key, down, repeat)")};
  }
  const std::string type = message["type"].get<std::string>();
  if (type != "key") return {Error("unknown message type '" + Shown(type) + "' (allowed: key)")};
  if (!message.contains("key") || !message["key"].is_string())
    return {Error("a key message needs \"key\": the key's name (a string)")};
  const json down = message.value("down", json(true));
  const json repeat = message.value("repeat", json(false));
  if (!down.is_boolean() || !repeat.is_boolean())
    return {Error("\"down\" and \"repeat\" are true or false")};
  const std::string key = message["key"].get<std::string>();
  const KeyBinding* binding = FindBinding(bindings_, key);
  if (binding == nullptr) {
    std::string keys;
    for (const KeyBinding& b : bindings_)
      keys += (keys.empty() ? "" : ", ") + b.key + " " + b.action;
    return {Error("key '" + Shown(key) + "' does nothing (keys: " + keys + ")")};
  }
  const bool is_down = down.get<bool>(), is_repeat = repeat.get<bool>();
  if (binding->index < 0) {  // start over: the episode in progress is dropped, same start again
    if (!is_down || is_repeat) return {};
    StartEpisode();
    held_.reset();
    held_key_.clear();
    return {State()};
  }
  if (options_.pacing == Pacing::kTurn) {
    // One decision per press: key releases and auto-repeats do nothing.
    if (!is_down || is_repeat) return {};
    return Decide(binding->index);
  }
  if (is_down) {
    held_ = binding->index;
    held_key_ = key;
  } else if (held_key_ == key) {
    held_.reset();
    held_key_.clear();
  }
  return {};
}

std::vector<json> TeleopSession::Tick() {
  if (options_.pacing != Pacing::kRealtime) return {};
  int action = -1;
  if (held_) {
    action = *held_;
  } else {
    // Until the driver's first key the episode waits: a page left open would otherwise record
    // an episode of stops every episode_seconds, a demonstration of standing still.
    if (decisions() == 0) return {};
    const auto stop = std::find(action_names_.begin(), action_names_.end(), "stop");
    if (stop == action_names_.end()) return {};  // the macro set: wait for a key
    action = static_cast<int>(stop - action_names_.begin());
  }
  return Decide(action);
}

void TeleopSession::Disconnected() {
  // The next page starts the episode over: one demonstration is one driver's.
  if (decisions() > 0) StartEpisode();
  held_.reset();
  held_key_.clear();
}

// ---------------------------------------------------------------------------------------------
// Reproduction

namespace {

// Plays the recorded actions back.
class RecordedAgent final : public tasks::Agent {
 public:
  explicit RecordedAgent(const io::DemoEpisode& demo) : demo_(demo) {}
  std::size_t row = 0;
  tasks::Observation last;
  tasks::Action Act(const tasks::Observation& observation, RandomStream& /*random*/) override {
    last = observation;
    tasks::Action action;
    action.index = static_cast<int>(demo_.action.at(row));
    return action;
  }

 private:
  const io::DemoEpisode& demo_;
};

}  // namespace

bool IsDemoFile(const std::string& path) {
  try {
    const io::H5File file(path, io::H5File::Mode::kReadOnly);
    if (!file.AttributeNames("/").empty()) {
      const io::AttributeValue format = file.GetAttribute("/", "format");
      return std::holds_alternative<std::string>(format) &&
             std::get<std::string>(format) == io::kDemoFormat;
    }
  } catch (const std::exception&) {
  }
  return false;
}

Reproduction ReproduceDemoEpisode(const TeleopWorld& world, const io::DemoEpisode& demo,
                                  bool replay) {
  Reproduction out;
  if (!demo.reproducible()) {
    out.difference = "the episode has no EpisodeKey (imported): it cannot be re-simulated";
    return out;
  }
  const tasks::EpisodeKey key{static_cast<std::uint64_t>(demo.run_seed), demo.seed_index,
                              demo.episode};
  // Scripted demonstrations (headstart demos record) play the experts' training starts.
  const std::unique_ptr<tasks::DribbleEnv> env = MakeTeleopEnv(world, demo.pacing == "scripted");
  std::optional<farm::ReplayRecorder> recorder;
  if (replay) {
    recorder.emplace(world.world);
    env->SetObserver(&*recorder);
  }
  RecordedAgent agent(demo);
  tasks::AgentSlot slot;
  slot.agent = &agent;
  tasks::EpisodeStepper stepper(*env, key, std::span(&slot, 1), false);
  const auto row_text = [](std::size_t k) { return "decision " + std::to_string(k) + ": "; };
  for (std::size_t k = 0; k < demo.decisions(); ++k) {
    if (stepper.done()) {
      out.difference = row_text(k) + "the re-simulated episode ended after " + std::to_string(k) +
                       " decisions, the recording has " + std::to_string(demo.decisions());
      return out;
    }
    agent.row = k;
    stepper.Step();
    const std::array<double, 4> raw = RawRow(agent.last);
    for (std::size_t c = 0; c < raw.size(); ++c) {
      if (!Same(raw[c], demo.observation[k][c])) {
        out.difference = row_text(k) + "observation " + io::kDemoObservationColumns[c] +
                         " recorded " + Number(demo.observation[k][c]) + ", re-simulated " +
                         Number(raw[c]);
        return out;
      }
    }
    const tasks::StepOutcome& outcome = env->outcome();
    if (agent.last.state_index != demo.state[k]) {
      out.difference = row_text(k) + "state recorded " + std::to_string(demo.state[k]) +
                       ", re-simulated " + std::to_string(agent.last.state_index);
    } else if (!Same(outcome.rewards.at(0), demo.reward[k])) {
      out.difference = row_text(k) + "reward recorded " + Number(demo.reward[k]) +
                       ", re-simulated " + Number(outcome.rewards.at(0));
    } else if ((outcome.terminal ? 1 : 0) != demo.terminal[k] ||
               (outcome.truncated ? 1 : 0) != demo.truncated[k]) {
      out.difference = row_text(k) + "terminal/truncated recorded " +
                       std::to_string(demo.terminal[k]) + "/" + std::to_string(demo.truncated[k]) +
                       ", re-simulated " + std::to_string(outcome.terminal) + "/" +
                       std::to_string(outcome.truncated);
    }
    if (!out.difference.empty()) return out;
  }
  if (!stepper.done()) {
    out.difference = "the re-simulated episode goes on after the recording's " +
                     std::to_string(demo.decisions()) + " decisions";
    return out;
  }
  const tasks::EpisodeRecord record = stepper.Finish();
  if (env->Observe(0).state_index != demo.final_state) {
    out.difference = "final state recorded " + std::to_string(demo.final_state) +
                     ", re-simulated " + std::to_string(env->Observe(0).state_index);
  } else if (record.goals != demo.goals) {
    out.difference = "goals recorded " + std::to_string(demo.goals) + ", re-simulated " +
                     std::to_string(record.goals);
  }
  if (recorder) {
    out.replay = recorder->Take();
    out.replay->title = "demonstration episode " + std::to_string(demo.episode);
    out.replay->meta = {{"robot", sim::RobotName(world.spec.robot)},
                        {"pacing", demo.pacing},
                        {"recorded", demo.wall_time_utc},
                        {"run seed", std::to_string(demo.run_seed)},
                        {"seed index", std::to_string(demo.seed_index)},
                        {"episode", std::to_string(demo.episode)}};
    out.replay->result = {{"return", record.return_value},
                          {"decisions", static_cast<double>(record.decisions)},
                          {"goals", static_cast<double>(record.goals)},
                          {"final_reward", record.final_reward},
                          {"sim_seconds", record.sim_seconds}};
    for (io::ReplayDecisions& d : out.replay->decisions) d.reward_name = "reward";
  }
  return out;
}

}  // namespace headstart::teleop
