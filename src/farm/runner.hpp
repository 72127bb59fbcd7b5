#pragma once
// `headstart run`: output folder, resolved config, the job graph on worker threads, progress,
// results.h5, and the report at the end.

#include <atomic>
#include <filesystem>
#include <string>
#include <vector>

#include "farm/experiment.hpp"
#include "farm/replay.hpp"
#include "farm/shard.hpp"

namespace headstart::farm {

struct RunOptions {
  std::string out_dir;  // empty: runs/<name>-<UTC time>
  int threads = -1;     // -1: from the config (run.threads)
  bool quiet = false;   // no progress, no report
  bool resume = false;
  bool force = false;  // resume even when the run was started by a different build
  bool resume_if_present =
      false;                // resume when --out holds this run, else start (requeued cluster jobs)
  ShardId shard;            // run only this shard's jobs, in DIR/shard-K-of-N (see farm/shard.hpp)
  bool dry_run = false;     // print the jobs and an estimate, run nothing
  std::string resume_hint;  // the command that resumes this run, printed when interrupted
  std::vector<RecordSpec> record;  // --record: episodes whose replays go to DIR/replays/ID-eN.h5
};

/// Exit codes of a run (design: 0 done, 2 bad input, 1 internal error, 130 interrupted).
inline constexpr int kExitDone = 0;
inline constexpr int kExitInternal = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitInterrupted = 130;

/// Set by SIGINT/SIGTERM/SIGUSR1/SIGHUP (installed by InstallStopSignals); jobs stop at their next
/// episode boundary.
std::atomic<bool>& StopRequested();
/// The first stop signal (SIGINT, SIGTERM, SIGUSR1; SIGHUP unless ignored) requests a stop; a
/// second one ends the process at once, printing the same "interrupted" and "resume with:" lines
/// (the last checkpoints stay valid).
void InstallStopSignals();
/// For commands with nothing to checkpoint (a dry run, which times one episode per task that the
/// stop flag would let run to its end; a merge): the first stop signal writes text (a string
/// that lives as long as the process) to stderr and ends the process at once with
/// kExitInterrupted.
void InstallImmediateStopSignals(const char* text);

/// Runs the experiment and returns the exit code. Throws InputError for bad input (existing
/// output folder without --resume, unwritable folder, ...).
int RunExperiment(const ExperimentSpec& experiment, const RunOptions& options);

/// One argument as a POSIX shell reads it back (for printed commands such as the resume line):
/// as it is when no character in it is special to a shell, else in single quotes.
std::string ShellWord(const std::string& word);

/// The default output folder for a run started now: runs/<name>-<UTC time to the second>.
std::string DefaultOutDir(const std::string& name);
/// DefaultOutDir, made: with -2, -3, ... appended when a run started in the same second has it.
/// Throws InputError, making nothing, when the path (with a file of longest_file_name bytes in
/// it) would not fit the file system.
std::filesystem::path ClaimDefaultOutDir(const std::string& name, std::size_t longest_file_name);

}  // namespace headstart::farm
