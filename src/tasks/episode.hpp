#pragma once
// One row of a job's episodes table, the common currency between tasks and the farm's results.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace headstart::tasks {

struct EpisodeRecord {
  std::int64_t episode = 0;
  std::string phase = "train";  // train | test | play
  std::int64_t decisions = 0;
  double return_value = 0.0;  // sum of rewards (discounting is the learner's business)
  double mean_reward = 0.0;
  double final_reward = 0.0;
  std::int64_t goals = 0;
  double sim_seconds = 0.0;
  // Task-specific figures (distance walked, localisation error, ...): the same names in the same
  // order in every episode of a job; units in the name's suffix (_m, _s, _rad, _count).
  std::vector<std::pair<std::string, double>> measurements;

  void Measure(const std::string& name, double value) { measurements.emplace_back(name, value); }
};

}  // namespace headstart::tasks
