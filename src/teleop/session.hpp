#pragma once
// A person driving the dribble robot: the session logic of `headstart teleop`, without a network.
// The teleop server (teleop/server.hpp) hands it the client's messages (JSON) and sends back what
// it returns; everything here can be driven by a test.
//
//   TeleopWorld       the config's dribble world (its first dribble job's config, sweep applied)
//   KeyBindings       keyboard keys of the action set (w walk_slow, r walk_fast, a/d turn, s stop,
//                     q/e side steps, b behind_ball, g to_goal; x starts the episode over)
//   TeleopSession     one episode at a time through the episode engine (tasks::EpisodeStepper):
//                     turn-based pacing takes one decision per key press, real time one decision
//                     per decision period of wall-clock time (Tick) with the held key's action
//                     (none held: stop). A finished episode goes to the sink (demos.h5).

#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "io/config.hpp"
#include "io/demo_file.hpp"
#include "io/replay.hpp"
#include "sim/world.hpp"
#include "tasks/dribble.hpp"
#include "tasks/env.hpp"

namespace headstart::teleop {

/// The dribble world of a config. Teleop drives the world of the config's first dribble job (or
/// `job_id`): that job's config with its sweep point applied and the sweep dropped, so its INI text
/// (config_text, stored in demos.h5) rebuilds exactly this world.
struct TeleopWorld {
  std::shared_ptr<const io::Config> config;
  std::string config_text;  // config->ToIni(): no [sweep] section
  std::shared_ptr<const sim::WorldSpec> world;
  tasks::DribbleSpec spec;
  std::uint64_t run_seed = 1;  // run.seed
  std::int64_t seed_index = 0;
  std::string job_id;  // the dribble job whose world this is
};

/// Throws InputError when the config makes no dribble job (or no job `job_id`, listing them).
TeleopWorld TeleopWorldFromConfig(const io::Config& config, const std::string& job_id = "");
/// The world of a demos file's `config` attribute; `what` names the file in messages.
TeleopWorld TeleopWorldFromText(const std::string& config_text, const std::string& what);

/// Every episode starts from the learners' start of its EpisodeKey (tasks::kDribbleLearnerStart),
/// as a learner's training episode of the same key does; with `expert_starts`, from the experts'
/// training start (tasks::kDribbleExpertStart), as `headstart demos record` plays them.
std::unique_ptr<tasks::DribbleEnv> MakeTeleopEnv(const TeleopWorld& world,
                                                 bool expert_starts = false);

/// demos.h5's root attributes for this world (source "teleop").
io::DemoHeader TeleopDemoHeader(const TeleopWorld& world, const std::string& version);

enum class Pacing { kTurn, kRealtime };
/// turn | realtime; InputError naming --pacing otherwise.
Pacing ParsePacing(const std::string& text);
std::string PacingName(Pacing pacing);

/// A key of the page and what it does: an action index, or a command (action -1).
struct KeyBinding {
  std::string key;     // KeyboardEvent.key, lower case
  std::string action;  // the action's name, or the command's ("start over")
  int index = -1;      // index into the action names; -1: the start-over command
};
inline constexpr const char* kStartOverKey = "x";
/// One key per action name of the set (unknown names get none), then x (start over).
std::vector<KeyBinding> KeyBindings(const std::vector<std::string>& action_names);
/// The binding of `key`, nullptr when none.
const KeyBinding* FindBinding(const std::vector<KeyBinding>& bindings, const std::string& key);

/// What a finished, recorded episode looks like to the person (the page's tally).
struct EpisodeSummary {
  std::int64_t episode = 0;  // EpisodeKey::episode
  std::int64_t decisions = 0;
  std::int64_t goals = 0;
  double return_value = 0.0;
  bool terminal = false, truncated = false;
};

/// Receives each finished episode (the server appends it to demos.h5) and returns the number of
/// episodes the file holds after it. Throws to refuse (the episode is then lost, the session goes
/// on).
using EpisodeSink = std::function<std::int64_t(const io::DemoEpisode&)>;

class TeleopSession {
 public:
  struct Options {
    Pacing pacing = Pacing::kTurn;
    std::int64_t first_episode = 0;  // EpisodeKey::episode of the first episode (file's count)
    std::int64_t recorded = 0;       // episodes in the file already
    std::int64_t recorded_goals = 0;
    bool live_replay = true;  // record the episode for the page (ReplayRecorder); off in tests
  };
  TeleopSession(TeleopWorld world, Options options, EpisodeSink sink);
  ~TeleopSession();
  TeleopSession(const TeleopSession&) = delete;
  TeleopSession& operator=(const TeleopSession&) = delete;

  /// What the page needs first: pacing, actions, keys, robot, decision period, and the state.
  nlohmann::json Hello() const;
  /// The episode so far: key, decisions, tallies and (live_replay) the replay of the episode so
  /// far ("headstart-replay" JSON, as the replay viewer reads it).
  nlohmann::json State() const;

  /// Handles one client message (text of a WebSocket frame). Returns the messages to send to that
  /// client: {"type":"error","message":...} for anything malformed or not allowed (never throws
  /// for bad input), a state after a decision, an episode_end when one was recorded.
  /// Messages: {"type":"key","key":K,"down":true|false,"repeat":bool}.
  std::vector<nlohmann::json> Handle(const std::string& text);

  /// Real time: one decision with the held key's action (stop if none is held; the macro set has
  /// no stop: nothing happens until a key is held). An episode starts with its first held key:
  /// before it, nothing happens. Returns the messages to send (none when idle).
  std::vector<nlohmann::json> Tick();
  /// Wall-clock seconds between Ticks: one decision period (1 / dribble.decision_hz).
  double decision_period_s() const;
  /// The client went away: the held key is released and the episode in progress is dropped
  /// (the next client starts it over from the same start: one demonstration, one driver).
  void Disconnected();

  Pacing pacing() const { return options_.pacing; }
  std::int64_t episode() const { return episode_; }
  std::int64_t decisions() const;
  std::int64_t recorded() const { return recorded_; }
  std::int64_t recorded_goals() const { return recorded_goals_; }
  const std::vector<KeyBinding>& bindings() const { return bindings_; }
  /// The summaries of the episodes recorded by this session, in order.
  const std::vector<EpisodeSummary>& summaries() const { return summaries_; }

 private:
  class Driver;
  std::vector<nlohmann::json> Decide(int action);
  void StartEpisode();
  static nlohmann::json Error(const std::string& message);

  TeleopWorld world_;
  Options options_;
  EpisodeSink sink_;
  std::vector<std::string> action_names_;
  std::vector<KeyBinding> bindings_;
  std::int64_t episode_ = 0, recorded_ = 0, recorded_goals_ = 0;
  std::optional<int> held_;  // real time: the action of the key held down
  std::string held_key_;
  std::vector<EpisodeSummary> summaries_;
  std::unique_ptr<Driver> driver_;
};

/// Re-runs a recorded episode's actions from its EpisodeKey in the world of `config_text` (the
/// learners' starts; the experts' training starts for pacing "scripted", farm/demos.hpp) and
/// compares every row (observation, state, reward, terminal, truncated, bit for bit) and the
/// final state and goals. "" when it reproduces; otherwise the first difference. With `replay`,
/// the re-simulated episode is recorded as a replay (tasks' snapshots, as `headstart replay`).
struct Reproduction {
  std::string difference;  // "" = reproduced
  std::optional<io::Replay> replay;
};
/// A demos.h5 (its root attribute format is "headstart-demos"), without reading it further.
bool IsDemoFile(const std::string& path);

Reproduction ReproduceDemoEpisode(const TeleopWorld& world, const io::DemoEpisode& episode,
                                  bool replay = false);

}  // namespace headstart::teleop
