#pragma once
// The CSV form of dribble demonstrations, for logs of a real robot (`headstart demos import`):
// one row per decision, a header naming the columns (any order; other columns are ignored):
//   episode           integer >= 0; an episode's rows are contiguous, in decision order
//   ball_range_m, ball_bearing_rad, goal_range_m, goal_bearing_rad
//                     the raw observation the decision was made on (body frame, metres and
//                     radians, bearing positive to the left); an empty cell = not seen; ranges
//                     >= 0, bearings in [-pi, pi]
//   action            the action's name (the config's dribble action set)
//   reward            the reward that followed the decision (finite)
//   terminal          0 | 1: the episode ended in the MDP after this decision (goal, ball out)
//   truncated         0 | 1: the episode was cut after this decision (time limit)
//   goal              0 | 1: the episode scored in goal B (on its last decision row)
// Only an episode's last decision row may have terminal, truncated or goal set (goal needs
// terminal). An episode may end with one row whose action is empty: the observation after its
// last decision (where a truncation bootstraps); its reward, terminal, truncated and goal cells
// are empty. Fields may be quoted ("..." with "" for a quote); spaces and tabs around a field are
// trimmed. Parsing uses the fast-cpp-csv-parser library (Debian libfccp-dev); numbers are read
// with std::from_chars (exact round trip).

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace headstart::io {

/// The required columns, in the order above.
inline constexpr std::array<const char*, 10> kDemoCsvColumns = {
    "episode", "ball_range_m", "ball_bearing_rad", "goal_range_m", "goal_bearing_rad",
    "action",  "reward",       "terminal",         "truncated",    "goal"};

struct DemoCsvDecision {
  std::int64_t line = 0;                // in the file (the header is line 1)
  std::array<double, 4> observation{};  // ball_range_m, ball_bearing_rad, goal_range_m,
                                        // goal_bearing_rad; NaN = not seen
  std::string action;
  double reward = 0.0;
  bool terminal = false;
  bool truncated = false;
};

struct DemoCsvEpisode {
  std::int64_t label = 0;  // the episode column's value
  std::vector<DemoCsvDecision> decisions;
  bool goal = false;
  std::optional<std::array<double, 4>> final_observation;  // the row with an empty action
  std::int64_t final_line = 0;                             // its line, when there is one
};

/// A CSV larger than this is refused before it is read (about 4 million decision rows).
inline constexpr std::uintmax_t kMaxDemoCsvFileBytes = std::uintmax_t{256} << 20;

/// Reads and checks the whole file. Throws InputError "PATH:LINE: column NAME: what is wrong and
/// what is allowed" for a missing column (naming it), a malformed row, a number that does not
/// parse or is not finite, a negative range or a bearing outside [-pi, pi], a flag other than 0
/// or 1, an episode whose rows are not contiguous, a flag before an episode's last row, an empty
/// file; "PATH: ..." for a binary file (an HDF5 file named by mistake), one that is not a regular
/// file or one larger than kMaxDemoCsvFileBytes.
std::vector<DemoCsvEpisode> ReadDemoCsv(const std::string& path);

}  // namespace headstart::io
