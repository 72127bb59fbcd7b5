#pragma once
// Assembles results.h5 (format_version 1, see README "results.h5") from the finished jobs.

#include <string>
#include <vector>

#include "farm/experiment.hpp"
#include "farm/job.hpp"
#include "farm/summary.hpp"
#include "io/report.hpp"

namespace headstart::farm {

inline constexpr std::int64_t kResultsFormatVersion = io::kResultsFormatVersion;

struct JobTiming {
  double wall_seconds = 0.0;
  double episodes_per_second = 0.0;
};

struct RunTiming {
  std::string created_utc;  // ISO 8601
  double wall_seconds = 0.0;
  int threads = 1;
};

/// The episodes as a table: fixed columns first, then the task's measurements.
io::Table EpisodesTable(const std::vector<tasks::EpisodeRecord>& episodes);

/// Writes the whole file atomically (temporary file, verify, fsync, rename), reading the jobs'
/// results one at a time from `results`.
void WriteResultsFile(const std::string& path, const ExperimentSpec& experiment,
                      const JobResultsView& results, const std::vector<JobTiming>& timing,
                      const RunTiming& run_timing);

/// False for keys that never change results (run.threads, checkpoint.*): they may differ between
/// a run and its resumption, and files from different thread counts must compare equal.
bool AffectsResults(const std::string& key);

/// The resolved config text stored in results, with the keys that do not affect results at their
/// defaults.
std::string ResultsConfigText(const io::Config& config);

}  // namespace headstart::farm
