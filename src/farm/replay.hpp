#pragma once
// Replays of finished runs: what `headstart replay` and `headstart run --record` need besides the
// recorder itself. A run folder holds config.ini (the resolved config) and results.h5 (every
// job's episode rows and handed-on tables); an episode is re-simulated from those alone.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "farm/experiment.hpp"
#include "farm/job.hpp"
#include "io/h5.hpp"
#include "io/replay.hpp"
#include "tasks/episode.hpp"

namespace headstart::farm {

/// A finished run folder's two files. Throws InputError naming the folder when it or a file is
/// missing.
struct FinishedRun {
  std::string dir;
  std::string config_path;   // DIR/config.ini
  std::string results_path;  // DIR/results.h5
};
FinishedRun OpenFinishedRun(const std::string& dir);

/// The stored row of one episode of a job. Throws InputError naming the file, the job (with the
/// jobs it holds when it has no such job) or the episode (with the valid range).
tasks::EpisodeRecord StoredEpisode(const io::H5File& results, const std::string& job,
                                   std::int64_t episode);

/// A finished job's results as its dependants read them (tables, arrays, their attributes and the
/// episode rows), from results.h5. Throws InputError when the file has no such job.
JobResults StoredJobResults(const io::H5File& results, const std::string& job);

/// "" when the replayed row reproduces the stored one (decisions, return, goals and final reward,
/// bit for bit); otherwise both rows, one line each, the differing fields marked.
std::string RowDifference(const tasks::EpisodeRecord& stored, const tasks::EpisodeRecord& replayed);

/// `--record JOB_PATTERN:EPISODES`: jobs whose id matches the shell-style pattern (* ? [...]),
/// episodes as a comma list of indices and ranges (0,5,10-12), `all`, or `last`.
struct RecordSpec {
  std::string text;  // as given, for messages
  std::string job_pattern;
  bool all = false;
  bool last = false;
  std::vector<std::pair<std::int64_t, std::int64_t>> ranges;  // inclusive

  bool MatchesJob(const std::string& job) const;
  bool Records(std::int64_t episode, std::int64_t episodes_in_job) const;
};
/// Throws InputError naming the --record value and what is allowed.
RecordSpec ParseRecordSpec(const std::string& text);
/// Throws InputError naming the --record value when it matches no job of the experiment, or when
/// an index or range it lists is in none of the jobs it matches (an overnight run would otherwise
/// end with those replays silently missing).
void CheckRecordSpecs(const std::vector<RecordSpec>& specs, const ExperimentSpec& experiment);

/// A re-simulated episode: the stored and the replayed rows of every episode 0..N of the job
/// (a job's episodes depend on the ones before: learners learn), and the first that differs.
struct Resimulation {
  JobSpec job;
  std::optional<io::Replay> replay;  // episode N's, when asked for
  std::vector<tasks::EpisodeRecord> stored, replayed;
  std::int64_t first_difference = -1;  // -1: every row reproduced
  std::string difference;              // RowDifference of that row
};

/// Re-runs `job` of the run in `folder` from its config.ini and seeds up to `episode`, with the
/// jobs it depends on rebuilt from results.h5, and compares every row with results.h5. Writes
/// nothing. Throws InputError for a missing job or episode or a config that no longer validates.
/// With `record`, episode N runs with a ReplayRecorder attached and its replay is returned.
Resimulation Resimulate(const FinishedRun& folder, const std::string& job, std::int64_t episode,
                        bool record = false);

/// The replay's header: title, meta (run, job, task, agent, episode, phase, seed) and the row.
void DescribeReplay(io::Replay& replay, const std::string& run_name, const JobSpec& job,
                    const tasks::EpisodeRecord& row);

/// The replay file name of an episode inside a run folder: DIR/replays/JOB-eN.EXT.
std::string ReplayPath(const std::string& run_dir, const std::string& job, std::int64_t episode,
                       const std::string& extension);

}  // namespace headstart::farm
