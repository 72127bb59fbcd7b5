#include "farm/runner.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <numeric>
#include <optional>
#include <set>

#include "core/error.hpp"
#include "core/signals.hpp"
#include "farm/checkpoint.hpp"
#include "farm/job_world.hpp"
#include "farm/jobs.hpp"
#include "farm/progress.hpp"
#include "farm/provenance.hpp"
#include "farm/replay_recorder.hpp"
#include "farm/results_file.hpp"
#include "farm/run_folder.hpp"
#include "farm/run_job.hpp"
#include "farm/scheduler.hpp"
#include "farm/shard.hpp"
#include "io/file_system.hpp"
#include "io/report.hpp"

#ifndef HEADSTART_VERSION
#define HEADSTART_VERSION "0.0.0"
#endif

namespace headstart::farm {

// One argument as a POSIX shell reads it back: as it is when it holds only characters no shell
// treats specially, else in single quotes (a quote inside as '\'').
std::string ShellWord(const std::string& word) {
  const bool plain = !word.empty() && std::all_of(word.begin(), word.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) ||
           (c != '\0' && std::strchr("_./=:,+-@%", c) != nullptr);
  });
  if (plain) return word;
  std::string quoted = "'";
  for (const char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

namespace fs = std::filesystem;

std::atomic<bool>& StopRequested() {
  static std::atomic<bool> stop{false};
  return stop;
}

namespace {

bool RecordsEpisode(const std::vector<RecordSpec>& record, const JobSpec& job,
                    std::int64_t episode) {
  for (const RecordSpec& spec : record) {
    if (spec.MatchesJob(job.id) && spec.Records(episode, job.episodes)) return true;
  }
  return false;
}

std::atomic<int> g_signals{0};  // lock-free, so safe to touch in a signal handler
static_assert(std::atomic<int>::is_always_lock_free && std::atomic<bool>::is_always_lock_free);

// What a second signal prints before ending the process at once: a handler may only write(2), so
// the text is prepared when the run folder is known ("interrupted: " COUNT kInterruptTail).
constexpr std::size_t kInterruptTextSize = 16384;
char g_interrupt_tail[kInterruptTextSize] = " jobs finished before the run started\n";
std::atomic<std::size_t> g_interrupt_tail_length{38};
std::atomic<const std::atomic<std::int64_t>*> g_jobs_done{nullptr};

void WriteAll(const char* text, std::size_t length) {
  while (length > 0) {
    const ssize_t written = ::write(STDERR_FILENO, text, length);
    if (written <= 0) return;
    text += written;
    length -= static_cast<std::size_t>(written);
  }
}

void OnStopSignal(int number) {
  // One hangup often arrives twice (the shell forwards it, then the kernel sends its own to the
  // foreground group): SIGHUP only ever asks for the orderly stop, never for the one at once.
  if (number == SIGHUP) {
    StopRequested().store(true);
    return;
  }
  if (g_signals.fetch_add(1) > 0) {
    // Second signal: stop at once (the last checkpoints stay valid), saying so like the first.
    char count[24];
    std::size_t at = sizeof count;
    const std::atomic<std::int64_t>* done = g_jobs_done.load();
    std::int64_t value = done ? done->load() : 0;
    do {
      count[--at] = static_cast<char>('0' + value % 10);
      value /= 10;
    } while (value > 0 && at > 0);
    WriteAll("\ninterrupted: ", 14);
    WriteAll(count + at, sizeof count - at);
    WriteAll(g_interrupt_tail, g_interrupt_tail_length.load());
    _exit(kExitInterrupted);
  }
  StopRequested().store(true);
}

// Called before the jobs start, while no signal handler can be reading the text.
void PrepareInterruptText(const std::string& tail, const std::atomic<std::int64_t>* jobs_done) {
  const std::size_t length = std::min(tail.size(), kInterruptTextSize);
  g_interrupt_tail_length.store(0);
  std::memcpy(g_interrupt_tail, tail.data(), length);
  g_interrupt_tail_length.store(length);
  g_jobs_done.store(jobs_done);
}

// Seconds per unit of cost_estimate for each task, from timing the first episode of the task's
// first job that needs no other job's results; with the bytes of that episode's row in results.h5
// (the fixed columns, the phase a variable-length string, then one double per measurement).
std::map<std::string, double> MeasureCostRates(const ExperimentSpec& experiment,
                                               std::map<std::string, double>* row_bytes = nullptr) {
  std::map<std::string, double> rates;
  for (const JobSpec& job : experiment.jobs) {
    if (rates.count(job.task) || !job.depends_on.empty() || job.episodes == 0) continue;
    const auto start = std::chrono::steady_clock::now();
    const tasks::EpisodeRecord episode = MakeJob(job, experiment, {})->RunEpisode(0);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    rates[job.task] = seconds / (job.cost_estimate / static_cast<double>(job.episodes));
    if (row_bytes)
      (*row_bytes)[job.task] =
          7 * 8.0 + 16.0 + 8.0 * static_cast<double>(episode.measurements.size());
  }
  return rates;
}

// A job's size in results.h5, estimated from a job of the same task and agent made but not run:
// its learned tables have their final shapes from the start; each episode adds one row.
struct JobSizeSample {
  double learned_bytes = 0.0;  // matrices and arrays
  double datasets = 0.0;       // the episodes table and every matrix or array
  double row_bytes = 0.0;      // one episode's row
};

// HDF5's bytes per dataset beyond its data (object header, the job group's attributes shared
// out): measured on the results.h5 of the reduced 440-job overnight run (README, Performance),
// 5.2 kB per dataset.
constexpr double kResultsBytesPerDataset = 5200.0;

double EstimatedBytes(const JobSizeSample& sample, std::int64_t episodes) {
  return sample.learned_bytes + sample.row_bytes * static_cast<double>(episodes) +
         sample.datasets * kResultsBytesPerDataset;
}

// Per task and agent, from jobs that need no other job's results (row bytes from MeasureCostRates).
std::map<std::pair<std::string, std::string>, JobSizeSample> SampleJobSizes(
    const ExperimentSpec& experiment, const std::map<std::string, double>& row_bytes) {
  std::map<std::pair<std::string, std::string>, JobSizeSample> samples;
  for (const JobSpec& job : experiment.jobs) {
    const auto key = std::make_pair(job.task, job.agent);
    if (samples.count(key) || !job.depends_on.empty()) continue;
    JobResults r;
    MakeJob(job, experiment, {})->CollectResults(r);
    JobSizeSample sample;
    for (const auto& [name, m] : r.matrices)
      sample.learned_bytes += 8.0 * static_cast<double>(m.size());
    for (const auto& [name, v] : r.int_arrays)
      sample.learned_bytes += 8.0 * static_cast<double>(v.size());
    for (const auto& [name, v] : r.string_arrays) {
      for (const auto& text : v) sample.learned_bytes += 16.0 + static_cast<double>(text.size());
    }
    sample.datasets =
        1.0 + static_cast<double>(r.matrices.size() + r.int_arrays.size() + r.string_arrays.size());
    const auto row = row_bytes.find(job.task);
    sample.row_bytes = row == row_bytes.end() ? 0.0 : row->second;
    samples[key] = sample;
  }
  return samples;
}

// A learner that needs an expert's results takes its task's largest sample (its tables have the
// expert's shapes, or the same shapes as the task's other learners).
const JobSizeSample* SizeSampleOf(
    const std::map<std::pair<std::string, std::string>, JobSizeSample>& samples,
    const JobSpec& job) {
  const auto own = samples.find({job.task, job.agent});
  if (own != samples.end()) return &own->second;
  const JobSizeSample* largest = nullptr;
  for (const auto& [key, sample] : samples) {
    if (key.first == job.task && (!largest || sample.learned_bytes > largest->learned_bytes))
      largest = &sample;
  }
  return largest;
}

std::string FormatMegabytes(double bytes) {
  char text[32];
  std::snprintf(text, sizeof text, bytes < 1e5 ? "%.2f MB" : "%.1f MB", bytes / 1e6);
  return text;
}

void PrintDryRun(const ExperimentSpec& experiment, int threads, const ShardId& shard) {
  std::map<std::string, double> row_bytes;
  const std::map<std::string, double> rates = MeasureCostRates(experiment, &row_bytes);
  const auto size_samples = SampleJobSizes(experiment, row_bytes);
  std::vector<std::size_t> listed;
  if (shard.sharded()) {
    listed = ShardJobs(experiment, shard);
  } else {
    for (std::size_t i = 0; i < experiment.jobs.size(); ++i) listed.push_back(i);
  }
  // The job column as wide as the longest listed id, so that the columns stay aligned.
  int id_width = 20;
  for (const std::size_t i : listed)
    id_width = std::max(id_width, static_cast<int>(experiment.jobs[i].id.size()));
  std::printf("%-*s %-9s %-10s %-10s %5s %9s %10s %9s\n", id_width, "job", "task", "agent", "robot",
              "seed", "episodes", "estimate", "disk");
  double total = 0.0, longest = 0.0, total_bytes = 0.0;
  std::int64_t episodes = 0;
  for (const std::size_t i : listed) {
    const JobSpec& job = experiment.jobs[i];
    const auto rate = rates.find(job.task);
    const double seconds = rate == rates.end() ? NAN : rate->second * job.cost_estimate;
    if (std::isfinite(seconds)) {
      total += seconds;
      longest = std::max(longest, seconds);
    }
    episodes += job.episodes;
    const JobSizeSample* size = SizeSampleOf(size_samples, job);
    const double bytes = size ? EstimatedBytes(*size, job.episodes) : NAN;
    if (std::isfinite(bytes)) total_bytes += bytes;
    std::printf("%-*s %-9s %-10s %-10s %5lld %9lld %10s %9s\n", id_width, job.id.c_str(),
                job.task.c_str(), job.agent.c_str(), job.robot.c_str(),
                static_cast<long long>(job.seed_index), static_cast<long long>(job.episodes),
                ProgressReporter::FormatDuration(seconds).c_str(),
                std::isfinite(bytes) ? FormatMegabytes(bytes).c_str() : "?");
  }
  // Work spread over the threads, but never shorter than the longest job.
  const double wall = std::max(total / threads, longest);
  std::printf(
      "%s%zu jobs, %lld episodes, %d threads: about %s of work, %s wall time "
      "(from timing one episode per task on this machine)\n",
      shard.sharded() ? ("shard " + shard.text() + ": ").c_str() : "", listed.size(),
      static_cast<long long>(episodes), threads, ProgressReporter::FormatDuration(total).c_str(),
      ProgressReporter::FormatDuration(wall).c_str());
  // The file's own part: the resolved config and about four summary tables per task.
  std::set<std::string> tasks;
  for (const std::size_t i : listed) tasks.insert(experiment.jobs[i].task);
  total_bytes += static_cast<double>(ResultsConfigText(*experiment.config).size()) +
                 4.0 * static_cast<double>(tasks.size()) * kResultsBytesPerDataset;
  // The checkpoints hold the same tables while the run lasts; results.h5 replaces them at the end.
  std::printf(
      "%sresults.h5 about %s (the job checkpoints as much again while the run lasts; "
      "estimated from each agent's tables and one episode's row per task)\n",
      shard.sharded() ? ("shard " + shard.text() + ": ").c_str() : "",
      FormatMegabytes(total_bytes).c_str());
  if (shard.sharded()) {
    const std::vector<int> partition = PartitionJobs(experiment, shard.count);
    const std::vector<double> work = ShardWork(experiment, partition, shard.count, rates);
    const double mean = std::accumulate(work.begin(), work.end(), 0.0) / shard.count;
    std::printf(
        "%d shards: estimated work per shard %s (mean) to %s (costliest), %.3f x the mean\n",
        shard.count, ProgressReporter::FormatDuration(mean).c_str(),
        ProgressReporter::FormatDuration(*std::max_element(work.begin(), work.end())).c_str(),
        mean > 0 ? *std::max_element(work.begin(), work.end()) / mean : 1.0);
  }
}

// The stop signals: SIGINT, SIGTERM, SIGUSR1 (the warning many Slurm sites send before
// preempting) and SIGHUP (the terminal closed: an ssh session dropped), unless SIGHUP is ignored
// (nohup), which is left as the user asked.
void OnStopSignals(void (*handler)(int)) {
  struct sigaction action {};
  action.sa_handler = handler;
  sigemptyset(&action.sa_mask);
  for (const int number : {SIGINT, SIGTERM, SIGUSR1}) sigaction(number, &action, nullptr);
  if (!SignalIgnored(SIGHUP)) sigaction(SIGHUP, &action, nullptr);
}

std::atomic<const char*> g_immediate_stop_text{""};
static_assert(std::atomic<const char*>::is_always_lock_free, "read in a signal handler");

void OnImmediateStopSignal(int) {
  const char* text = g_immediate_stop_text.load();
  WriteAll(text, std::strlen(text));  // strlen is async-signal-safe
  _exit(kExitInterrupted);
}

}  // namespace

void InstallStopSignals() { OnStopSignals(OnStopSignal); }

void InstallImmediateStopSignals(const char* text) {
  g_immediate_stop_text.store(text);
  OnStopSignals(OnImmediateStopSignal);
}

std::string DefaultOutDir(const std::string& name) {
  return (fs::path("runs") / (name + "-" + UtcNow("%Y%m%dT%H%M%SZ"))).string();
}

namespace {

// The default folder's path must fit the run's longest file name, with room for the longest
// suffix ClaimDefaultOutDir may add; checked before anything is made (and by the dry run).
std::string CheckDefaultOutDir(const std::string& name, std::size_t longest_file_name) {
  const std::string base = DefaultOutDir(name);
  CheckPathFits(fs::path(base + "-1000"), longest_file_name,
                "the default output folder " + base + " (no --out given)");
  return base;
}

}  // namespace

fs::path ClaimDefaultOutDir(const std::string& name, std::size_t longest_file_name) {
  // Runs started within one second (a shell loop over seeds, or two at once) get folders of their
  // own: making a folder is atomic, so each takes the first name of -2, -3, ... that it creates.
  const std::string base = CheckDefaultOutDir(name, longest_file_name);
  std::error_code error;
  fs::create_directories(fs::path(base).parent_path(), error);
  for (int k = 1; k <= 1000 && !error; ++k) {
    const fs::path dir = k == 1 ? fs::path(base) : fs::path(base + "-" + std::to_string(k));
    if (fs::create_directory(dir, error)) return dir;
  }
  return base;  // the run folder's own checks name what is wrong with it
}

namespace {

// The longest file name a run creates in its folders: a checkpoint's temporary.
std::size_t LongestFileName(const ExperimentSpec& experiment) {
  std::size_t longest = std::string("results.h5.tmp-4194304").size();
  for (const JobSpec& job : experiment.jobs)
    longest = std::max(longest, job.id.size() + std::string(".h5.tmp-4194304").size());
  return longest;
}

struct GraphOutcome {
  std::vector<JobTiming> timing;  // by index into experiment.jobs
  bool stopped = false;           // a stop request left some job unfinished
};

// Runs `selected` (indices into experiment.jobs, dependencies included) on `executor`, each job
// from its checkpoint in `folder`. A finished job's results live only in its checkpoint: a
// learner reads its expert from there, and the results file is assembled from there, so memory
// holds the running jobs and nothing of the finished ones.
GraphOutcome RunJobGraph(const ExperimentSpec& experiment, const std::vector<std::size_t>& selected,
                         const RunFolder& folder, Executor& executor, ProgressCounters& counters,
                         const CheckpointCadence& cadence, const std::vector<RecordSpec>& records) {
  std::map<std::string, std::size_t> local_of;
  for (std::size_t k = 0; k < selected.size(); ++k) local_of[experiment.jobs[selected[k]].id] = k;
  std::vector<WorkItem> items(selected.size());
  for (std::size_t k = 0; k < selected.size(); ++k) {
    const JobSpec& job = experiment.jobs[selected[k]];
    items[k].cost = job.cost_estimate;
    for (const auto& dep : job.depends_on) {
      const auto it = local_of.find(dep);
      HEADSTART_DEMAND(it != local_of.end(),
                       "job " + job.id + " depends on " + dep + ", which this run does not hold");
      items[k].dependencies.push_back(it->second);
    }
  }
  GraphOutcome outcome;
  outcome.timing.resize(experiment.jobs.size());
  std::atomic<bool>& stop = StopRequested();
  // After a job fails (a full disk, a bad expert file) the others stop at their next episode
  // without writing more: the run exits with the first error.
  std::atomic<bool> failed{false};
  std::atomic<bool> unfinished{false};
  RunJobHooks hooks;
  hooks.cadence = cadence;
  hooks.stop = &stop;
  hooks.abandon = &failed;
  const auto run_unguarded = [&](std::size_t k) {
    const std::size_t i = selected[k];
    const JobSpec& spec = experiment.jobs[i];
    JobCheckpoint checkpoint;
    checkpoint.job_id = spec.id;
    if (folder.resuming()) {
      if (auto saved = ReadJobCheckpoint(folder.checkpoint_path(spec.id).string(), spec.id))
        checkpoint = std::move(*saved);  // its fingerprint was checked when the run resumed
    }
    checkpoint.fingerprint = JobFingerprint(spec);
    const bool was_finished = checkpoint.finished;
    const auto make_job = [&] {
      // Dependencies finished before this job started (the executor guarantees it).
      std::vector<JobResults> storage;
      storage.reserve(spec.depends_on.size());
      FinishedJobs dependencies;
      for (const std::string& dep : spec.depends_on) {
        auto saved = ReadJobCheckpoint(folder.checkpoint_path(dep).string(), dep);
        HEADSTART_DEMAND(saved && saved->finished,
                         "job " + dep + " has not finished before " + spec.id);
        storage.push_back(ResultsOf(std::move(*saved)));
        dependencies[dep] = &storage.back();
      }
      return MakeJob(spec, experiment, dependencies);
    };
    RunJobHooks job_hooks = hooks;
    job_hooks.episode_done = [&](const tasks::EpisodeRecord& record) {
      counters.RecordEpisode(spec, record);
      counters.episodes_done.fetch_add(1);
    };
    const std::string path = folder.checkpoint_path(spec.id).string();
    job_hooks.save = [&path](const JobCheckpoint& c) { WriteJobCheckpoint(path, c); };
    // --record: a recorder only observes, so a recorded episode's row is the one an unrecorded
    // run gives.
    std::optional<ReplayRecorder> recorder;
    if (!records.empty()) {
      job_hooks.observer_for = [&](std::int64_t e) -> tasks::EpisodeObserver* {
        if (!RecordsEpisode(records, spec, e)) return nullptr;
        recorder.emplace(WorldFor(spec, experiment));
        return &*recorder;
      };
      job_hooks.observed = [&](std::int64_t e, const tasks::EpisodeRecord& row) {
        io::Replay replay = recorder->Take();
        DescribeReplay(replay, folder.dir().filename().string(), spec, row);
        fs::create_directories(folder.dir() / "replays");
        io::WriteReplayH5(ReplayPath(folder.dir().string(), spec.id, e, "h5"), replay);
      };
    }
    const JobOutcome result = RunJob(spec, make_job, checkpoint, job_hooks);
    if (result != JobOutcome::kFinished) {
      unfinished.store(true);
      return;
    }
    const double wall = checkpoint.wall_seconds;
    outcome.timing[i] = {wall, wall > 0 ? static_cast<double>(spec.episodes) / wall : 0.0};
    if (!was_finished) counters.jobs_done.fetch_add(1);
  };
  const auto run = [&](std::size_t k) {
    try {
      run_unguarded(k);
    } catch (...) {
      counters.jobs_failed.fetch_add(1);
      failed.store(true);
      throw;
    }
  };
  const std::size_t completed = executor.Run(items, run, stop);
  outcome.stopped = unfinished.load() || completed < items.size();
  return outcome;
}

// A shard's folder sits in OUT beside the other shards' and, once they are merged, results.h5.
// A shard started anew where a finished run or shards of another split are would run to the end
// and then not merge, and so would a run of one process started among shards: refused before
// they start (and by the dry run tools/slurm/submit makes).
void CheckShardParent(const fs::path& out_dir, const ShardId& shard) {
  std::error_code error;
  if (!shard.sharded()) {
    // A merged folder holds results.h5 beside its shards: the run folder's own checks apply.
    if (fs::exists(out_dir / "results.h5", error)) return;
    for (const auto& entry : fs::directory_iterator(out_dir, error)) {
      if (!entry.is_directory() || !ShardOfFolderName(entry.path().filename().string())) continue;
      throw InputError(entry.path().string() +
                       ": shards of a run are there (run the others with --shard, then headstart "
                       "merge " +
                       out_dir.string() +
                       "), so a run of one process here would block their merge; choose another "
                       "--out (nothing was changed)");
    }
    return;
  }
  if (fs::exists(out_dir / ShardFolderName(shard))) return;
  if (fs::exists(out_dir / "results.h5")) {
    throw InputError((out_dir / "results.h5").string() +
                     ": a finished run is already there (merged shards or one process), so this "
                     "shard could not be merged; choose another --out (nothing was changed)");
  }
  // A run of one process leaves config.ini (and its checkpoints) long before results.h5; shards
  // write nothing beside their folders until the merge.
  if (fs::exists(out_dir / "config.ini")) {
    throw InputError((out_dir / "config.ini").string() +
                     ": an unfinished run of one process is there (resume it with --resume, "
                     "without --shard), so this shard could not be merged; choose another --out "
                     "(nothing was changed)");
  }
  for (const auto& entry : fs::directory_iterator(out_dir, error)) {
    const std::optional<ShardId> other = ShardOfFolderName(entry.path().filename().string());
    if (other && other->count != shard.count) {
      throw InputError(entry.path().string() + ": a shard of this folder's run split " +
                       std::to_string(other->count) + " ways is there; give --shard K/" +
                       std::to_string(other->count) +
                       " or choose another --out (nothing was changed)");
    }
  }
}

// The other shards of this split already in OUT must be of this run too, started by the build
// (and with the robot and expert files) this shard was started by, or the merge would refuse them
// after every shard ran: the merge compares the builds that started the shards, so a shard that
// exists is judged by its own provenance.txt (its resume checks this build against it), a new one
// by this build. Nothing is made or locked.
void CheckSiblingShards(const ExperimentSpec& experiment, const fs::path& out,
                        const ShardId& shard) {
  std::error_code error;
  if (!shard.sharded() || !fs::is_directory(out, error)) return;
  const fs::path own = out / ShardFolderName(shard);
  const std::optional<io::Provenance> own_start = ReadRunProvenance(own.string());
  const io::Provenance& reference = own_start ? *own_start : experiment.provenance;
  for (const auto& entry : fs::directory_iterator(out, error)) {
    const std::optional<ShardId> other = ShardOfFolderName(entry.path().filename().string());
    if (!other || other->count != shard.count || entry.path() == own || !entry.is_directory())
      continue;
    RunFolder::Check(entry.path(), *experiment.config, FolderMode::kResumeIfPresent,
                     kShardManifest);
    const std::optional<io::Provenance> started = ReadRunProvenance(entry.path().string());
    if (!started || reference.build.empty()) continue;
    const std::string mismatch = ShardStartMismatch(reference, own.filename().string(), *started,
                                                    entry.path().filename().string());
    if (mismatch.empty()) continue;
    throw InputError((entry.path() / "provenance.txt").string() + ": " + mismatch +
                     ", and the merge needs every shard of a run started by one build with the "
                     "same files: run this shard with that build and those files, or start the "
                     "whole sweep in another --out (nothing was changed)");
  }
}

// What the run would refuse in its --out, refused by the dry run too, with nothing made or locked:
// the lock's own checks (the path fits, and is a folder if it exists), the shard's parent, the
// folder itself and, for a resume, the build that started it; the shards of this split already
// there (tools/slurm/submit dry-runs shard 1 only).
void CheckOutForDryRun(const ExperimentSpec& experiment, const fs::path& out, const ShardId& shard,
                       FolderMode mode, bool force) {
  const fs::path dir = shard.sharded() ? out / ShardFolderName(shard) : out;
  CheckPathFits(dir, LongestFileName(experiment), "--out " + dir.string());
  std::error_code error;
  for (const fs::path& folder : {out, dir}) {
    if (fs::exists(folder, error) && !fs::is_directory(folder, error))
      throw InputError("--out " + folder.string() + ": not a folder");
  }
  CheckShardParent(out, shard);
  RunFolder::Check(dir, *experiment.config, mode, shard.sharded() ? kShardManifest : "results.h5");
  if (mode != FolderMode::kStart && fs::exists(dir / "config.ini", error))
    (void)CheckResumeBuild(dir.string(), experiment, force, /*dry_run=*/true);
  CheckSiblingShards(experiment, out, shard);
}

}  // namespace

int RunExperiment(const ExperimentSpec& experiment, const RunOptions& options) {
  const int threads =
      ResolveThreadCount(options.threads >= 0 ? options.threads : experiment.threads);
  const ShardId& shard = options.shard;
  if (shard.sharded() && options.out_dir.empty()) {
    throw InputError("--shard " + shard.text() +
                     " needs --out DIR, the folder every shard and the merge share");
  }
  const FolderMode mode = options.resume              ? FolderMode::kResume
                          : options.resume_if_present ? FolderMode::kResumeIfPresent
                                                      : FolderMode::kStart;
  if (options.dry_run) {
    if (!options.out_dir.empty()) {
      CheckOutForDryRun(experiment, options.out_dir, shard, mode, options.force);
    } else {
      CheckDefaultOutDir(experiment.name, LongestFileName(experiment));
    }
    PrintDryRun(experiment, threads, shard);
    return kExitDone;
  }
  // Without --out (only a fresh start: resuming needs it) the run claims a folder of its own.
  const fs::path out_dir = !options.out_dir.empty()
                               ? fs::path(options.out_dir)
                               : ClaimDefaultOutDir(experiment.name, LongestFileName(experiment));
  CheckShardParent(out_dir, shard);
  CheckSiblingShards(experiment, out_dir, shard);
  const RunFolder folder(shard.sharded() ? out_dir / ShardFolderName(shard) : out_dir,
                         *experiment.config, mode, LongestFileName(experiment),
                         shard.sharded() ? kShardManifest : "results.h5");
  const fs::path results_path = folder.results_path();
  const ResumeBuildCheck build_check =
      folder.resuming() ? CheckResumeBuild(folder.dir().string(), experiment, options.force)
                        : ResumeBuildCheck{};
  const std::string& resumed_by_other_builds = build_check.history;
  if (folder.complete()) {
    if (shard.sharded()) {
      std::cerr << "headstart: shard " << shard.text() << " in " << folder.dir().string()
                << " has finished; nothing to resume\n";
    } else {
      if (!options.quiet)
        std::cout << io::ReportText(results_path.string(), io::ReportFormat::kText);
      std::cerr << "headstart: " << results_path.string()
                << " is already complete; nothing to resume\n";
    }
    return kExitDone;
  }
  std::vector<std::size_t> selected;
  if (shard.sharded()) {
    selected = ShardJobs(experiment, shard);
  } else {
    selected.resize(experiment.jobs.size());
    for (std::size_t i = 0; i < selected.size(); ++i) selected[i] = i;
  }
  const std::size_t n = selected.size();
  std::int64_t episodes = 0;
  for (const std::size_t i : selected) episodes += experiment.jobs[i].episodes;
  if (!folder.resuming()) WriteRunProvenance(folder.dir().string(), experiment);

  ProgressCounters counters;
  if (folder.resuming()) {
    for (const std::size_t i : selected) {
      const std::string path = folder.checkpoint_path(experiment.jobs[i].id).string();
      const auto saved = [&] {
        try {
          return ReadJobCheckpoint(path, experiment.jobs[i].id);
        } catch (const InputError& error) {
          throw InputError(std::string(error.what()) +
                           " (a job's checkpoint: remove it, and the job runs again from its "
                           "first episode)");
        }
      }();
      if (!saved) continue;
      RequireCheckpointOf(*saved, experiment.jobs[i], path);
      counters.episodes_done.fetch_add(static_cast<std::int64_t>(saved->episodes.size()));
      counters.episodes_resumed.fetch_add(static_cast<std::int64_t>(saved->episodes.size()));
      if (saved->finished) counters.jobs_done.fetch_add(1);
    }
    // Every checkpoint is this run's: the resume runs, so a forced one is recorded now.
    if (build_check.forced) RecordForcedResume(folder.dir().string(), *build_check.forced);
  }
  const std::string resume_command =
      (options.resume_hint.empty() ? std::string("headstart run CONFIG...") : options.resume_hint) +
      (shard.sharded() ? " --shard " + shard.text() : std::string()) + " --resume --out " +
      ShellWord(std::filesystem::absolute(out_dir).string());
  PrepareInterruptText(" of " + std::to_string(n) +
                           " jobs finished; those started keep their last checkpoints in " +
                           folder.jobs_dir().string() + "\nresume with: " + resume_command + "\n",
                       &counters.jobs_done);
  ProgressReporter progress(static_cast<std::int64_t>(n), episodes, options.quiet);
  const auto started = std::chrono::steady_clock::now();
  CheckpointCadence cadence;
  cadence.episodes = experiment.config->GetInt("checkpoint.episodes");
  cadence.seconds = experiment.config->GetDouble("checkpoint.seconds");

  SchedulerOptions scheduler;
  scheduler.threads = threads;
  scheduler.poll = [&] { progress.Update(counters); };
  ThreadPoolExecutor executor(scheduler);
  const GraphOutcome outcome =
      RunJobGraph(experiment, selected, folder, executor, counters, cadence, options.record);
  progress.Finish(counters);

  if (outcome.stopped) {
    std::fprintf(stderr,
                 "interrupted: %lld of %zu jobs finished; those started are checkpointed in %s\n"
                 "resume with: %s\n",
                 static_cast<long long>(counters.jobs_done.load()), n,
                 folder.jobs_dir().string().c_str(), resume_command.c_str());
    return kExitInterrupted;
  }
  const double wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (shard.sharded()) {
    // The shard's finished checkpoints are its results; the manifest says they are all there.
    WriteShardManifest(folder.dir(), {shard, HEADSTART_VERSION, static_cast<std::int64_t>(n),
                                      wall_seconds, threads});
    std::cerr << "shard " << shard.text() << ": " << n << " jobs finished in "
              << folder.dir().string() << "\nonce every shard has finished: headstart merge "
              << out_dir.string() << "\n";
    return kExitDone;
  }
  RunTiming run_timing;
  run_timing.created_utc = UtcNow("%Y-%m-%dT%H:%M:%SZ");
  run_timing.wall_seconds = wall_seconds;
  run_timing.threads = threads;
  const JobResultsView results(experiment.jobs.size(), [&](std::size_t i) {
    const JobSpec& job = experiment.jobs[i];
    auto saved = ReadJobCheckpoint(folder.checkpoint_path(job.id).string(), job.id);
    HEADSTART_DEMAND(saved && saved->finished, "job " + job.id + " has no finished checkpoint");
    return ResultsOf(std::move(*saved));
  });
  if (resumed_by_other_builds.empty()) {
    WriteResultsFile(results_path.string(), experiment, results, outcome.timing, run_timing);
  } else {
    ExperimentSpec recorded = experiment;
    recorded.provenance.build.emplace_back(kResumedByOtherBuilds, resumed_by_other_builds);
    WriteResultsFile(results_path.string(), recorded, results, outcome.timing, run_timing);
  }
  // results.h5 holds everything now: the checkpoints this run wrote go, and the folder with them
  // unless it holds something else (a user's file is never deleted).
  std::error_code error;
  for (const JobSpec& job : experiment.jobs) fs::remove(folder.checkpoint_path(job.id), error);
  fs::remove(folder.jobs_dir(), error);  // only when empty
  if (!options.quiet) std::cout << io::ReportText(results_path.string(), io::ReportFormat::kText);
  std::cerr << "results: " << results_path.string() << "\n";
  return kExitDone;
}

}  // namespace headstart::farm
