#pragma once
// Demonstrations made outside a run (`headstart demos import | record`): a demos.h5
// (io/demo_file.hpp) from a robot's CSV log encoded with a config's dribble encoding, or from a
// scripted driver playing the dribble task. The human driver is `headstart teleop`.

#include <cstdint>
#include <string>
#include <vector>

#include "io/config.hpp"
#include "io/demo_csv.hpp"
#include "io/demo_file.hpp"

namespace headstart::farm {

/// The root attributes for demonstrations of `config`'s dribble task: its resolved INI text, state
/// encoding, action names, state count and robot, `source` and this build's version. Throws
/// InputError for a config whose [sweep] varies dribble.* keys (demonstrations have one encoding:
/// set the keys themselves) or whose dribble keys are invalid.
io::DemoHeader DemoHeaderFor(const io::Config& config, const std::string& source);

/// The episodes of a CSV log (io::ReadDemoCsv) encoded with the config's dribble encoding. Throws
/// InputError "CSV:LINE: column action: ..." for an action outside the config's action set.
io::DemoFile ImportDemos(const io::Config& config, const std::string& csv_path,
                         const std::vector<io::DemoCsvEpisode>& episodes);

/// A scripted driver of the dribble task.
struct ScriptedDemoOptions {
  std::string driver = "fsm";  // fsm: the hand-coded behaviour of the fsm expert
  std::int64_t episodes = 20;
  double explore = 0.0;  // probability of a uniform action instead of the driver's, per decision
  std::int64_t seed_index = 0;
};

/// Plays episodes 0 .. episodes - 1 of the config's dribble task (the experts' training starts of
/// seed index `seed_index` under run.seed) with the scripted driver and records every decision.
/// Deterministic: the same config and options give the same episodes.
io::DemoFile RecordScriptedDemos(const io::Config& config, const ScriptedDemoOptions& options);

}  // namespace headstart::farm
