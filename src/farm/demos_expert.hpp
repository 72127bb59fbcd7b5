#pragma once
// The demonstrations expert (dribble.expert = demos): Qhat and chat from a demos.h5 file
// (io/demo_file.hpp) by offline Q-learning over its transitions (learn/offline_q.hpp), and the
// demonstrations' own goal rate for the learners' comparisons.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "io/config.hpp"
#include "io/demo_file.hpp"
#include "learn/offline_q.hpp"
#include "learn/tabular_q.hpp"
#include "tasks/dribble.hpp"

namespace headstart::farm {

/// Offline Q-learning stops when a sweep changes no Q(s, a) by 1e-9 or more (README,
/// "Demonstrations as an expert").
inline constexpr double kDemosTolerance = 1e-9;

struct DemosExpert {
  std::shared_ptr<const learn::ExpertSnapshot> snapshot;  // Qhat and chat(s)
  double goal_rate = 0.0;     // episodes with a goal / episodes in the file
  std::int64_t episodes = 0;  // in the file
  std::int64_t sweeps = 0;    // of the offline Q-learning
  std::string source;         // the file's path
};

/// The transitions of the demonstrations: row i continues to row i + 1's state, the last row to
/// the episode's final_state unless it is terminal (a last row neither terminal nor truncated, as
/// an import may give, bootstraps like a truncation).
std::vector<learn::Transition> DemoTransitions(const io::DemoFile& demos);

/// Reads dribble.expert_file and builds the expert with dribble.gamma. Throws InputError naming
/// the config key and the file for a missing, damaged or invalid file, and for one whose encoding,
/// actions or state count differ from the learner's.
DemosExpert DemosExpertFromConfig(const io::Config& config, const tasks::DribbleEncoding& encoding,
                                  const std::vector<std::string>& actions);

}  // namespace headstart::farm
