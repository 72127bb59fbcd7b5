#pragma once
// A tabular expert stored in an earlier run's results.h5: the Q-table, state visit counts and
// the encoding and action names of one job, read by the learners of the dribble and duel tasks
// (dribble.expert = file, duel.expert = file).

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "io/config.hpp"

namespace headstart::farm {

struct ExpertFile {
  std::string path, job;                // where it came from
  Eigen::MatrixXd q;                    // [state, action]
  std::vector<std::int64_t> visits;     // [state]
  std::string state_encoding, actions;  // the job's q attributes, as stored
  std::vector<std::string> phases;      // its episodes' phase and goal count, if stored
  std::vector<std::int64_t> goals;
};

/// Reads job `job_key`'s table from the results file in `file_key`. Throws InputError naming the
/// key (its origin) for a missing or foreign file or a job without a table.
ExpertFile ReadExpertFile(const io::Config& c, const std::string& file_key,
                          const std::string& job_key);

}  // namespace headstart::farm
