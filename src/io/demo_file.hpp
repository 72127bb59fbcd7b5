#pragma once
// demos.h5: dribble demonstrations (a person at the teleop page, a CSV import from a real robot, a
// scripted driver), one group per finished episode, appended atomically one episode at a time so a
// killed writer loses at most the episode it was writing. Layout (format_version 1):
//   /            attrs format = "headstart-demos", format_version, config, encoding, actions
//                ('\n'-joined), observation_columns ('\n'-joined), states, robot, source, version
//   /episodes/NNNNNN  (6 digits, consecutive from 0) attrs run_seed, seed_index, episode, pacing,
//                goals, decisions, final_state, wall_time_utc; datasets observation [decisions x 4]
//                float64, state, action int64, reward float64, terminal, truncated uint8
// The README's "Demonstrations: demos.h5" section is the reader's documentation.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace headstart::io {

inline constexpr const char* kDemoFormat = "headstart-demos";
inline constexpr std::int64_t kDemoFormatVersion = 1;
/// The raw observation columns, in order (NaN = not seen).
inline constexpr std::array<const char*, 4> kDemoObservationColumns = {
    "ball_range_m", "ball_bearing_rad", "goal_range_m", "goal_bearing_rad"};
/// The allowed `source` and `pacing` values.
inline constexpr std::array<const char*, 3> kDemoSources = {"teleop", "import", "scripted"};
inline constexpr std::array<const char*, 4> kDemoPacings = {"turn", "realtime", "import",
                                                            "scripted"};
inline constexpr std::array<const char*, 2> kDemoRobots = {"robosapien", "humanoid"};

/// The root attributes: what produced the demonstrations and how states and actions are numbered.
struct DemoHeader {
  std::string config;                // resolved INI text of the producing config
  std::string encoding;              // learn::EncodingText of the dribble encoding
  std::vector<std::string> actions;  // action names in index order
  std::int64_t states = 0;           // the encoding's state count
  std::string robot;                 // robosapien | humanoid
  std::string source;                // teleop | import | scripted
  std::string version;               // the writing binary's version (not compared on append)
};

/// One finished episode, one row per decision.
struct DemoEpisode {
  // The EpisodeKey that reproduces the episode's start; -1 for all three: not reproducible.
  std::int64_t run_seed = -1;
  std::int64_t seed_index = -1;
  std::int64_t episode = -1;
  std::string pacing;                              // turn | realtime | import | scripted
  std::int64_t goals = 0;                          // goals into goal B (0 or 1)
  std::int64_t final_state = 0;                    // encoded state after the last decision
  std::string wall_time_utc;                       // ISO-8601, when it was recorded
  std::vector<std::array<double, 4>> observation;  // kDemoObservationColumns order
  std::vector<std::int64_t> state;
  std::vector<std::int64_t> action;
  std::vector<double> reward;
  std::vector<std::uint8_t> terminal;   // goal or ball out: only the last row may be 1
  std::vector<std::uint8_t> truncated;  // time limit: only the last row may be 1

  std::size_t decisions() const { return action.size(); }
  /// Whether the episode has an EpisodeKey to be re-simulated from (imported logs have none).
  bool reproducible() const { return run_seed >= 0 && seed_index >= 0 && episode >= 0; }
};

struct DemoFile {
  DemoHeader header;
  std::vector<DemoEpisode> episodes;
};

/// Throws InputError naming `what` (a file and an episode group) for any violation of the format
/// a reader checks: known source, pacing and robot, at least one action and state, lengths equal
/// and >= 1, finite observations or NaN, state and final_state in [0, states), action in range,
/// finite rewards, terminal/truncated in {0, 1} and only on the last row, goals in {0, 1}.
void ValidateDemoHeader(const DemoHeader& header, const std::string& what);
void ValidateDemoEpisode(const DemoHeader& header, const DemoEpisode& episode,
                         const std::string& what);

/// Appends one episode to `path`, creating the file (with `header`) if it does not exist. An
/// existing file is read and validated first, and its header must equal `header` in every field
/// but `version` (else InputError naming the file and the attribute). The new file (every old
/// episode plus this one) is written through a temporary file in the same folder, checked, fsynced
/// and renamed over `path` (io::WriteFileAtomically): on any error the old file is untouched.
/// Returns the index of the appended episode.
std::size_t AppendDemoEpisode(const std::string& path, const DemoHeader& header,
                              const DemoEpisode& episode);

/// Reads and validates a whole demos file; any violation is an InputError naming the file, the
/// episode group and the dataset or attribute.
DemoFile ReadDemoFile(const std::string& path);

/// Writes a whole demos file atomically (used by import and record, which build every episode
/// first, so nothing is written on error). Validates everything first.
void WriteDemoFile(const std::string& path, const DemoFile& demos);

/// The 6-digit group name of episode `index` ("/episodes/000042").
std::string DemoEpisodeGroup(std::size_t index);

}  // namespace headstart::io
