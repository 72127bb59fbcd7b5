#include "farm/runner.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>

#include "core/error.hpp"
#include "farm/checkpoint.hpp"
#include "farm/jobs.hpp"
#include "farm/progress.hpp"
#include "farm/provenance.hpp"
#include "farm/replay_recorder.hpp"
#include "io/file_system.hpp"
#include "io/report.hpp"
#include "farm/results_file.hpp"
#include "farm/scheduler.hpp"

namespace headstart::farm {

namespace fs = std::filesystem;

std::atomic<bool>& StopRequested() {
  static std::atomic<bool> stop{false};
  return stop;
}

namespace {

bool RecordsEpisode(const std::vector<RecordSpec>& record, const JobSpec& job, std::int64_t episode) {
  for (const RecordSpec& spec : record) {
    if (spec.MatchesJob(job.id) && spec.Records(episode, job.episodes)) return true;
  }
  return false;
}

std::atomic<int> g_signals{0};  // lock-free, so safe to touch in a signal handler

void OnStopSignal(int) {
  if (g_signals.fetch_add(1) > 0) _exit(kExitInterrupted);  // second signal: stop at once
  StopRequested().store(true);
}

std::string UtcNow(const char* format) {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[64];
  std::strftime(text, sizeof text, format, &utc);
  return text;
}

void WriteTextAtomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    if (!out) throw InputError(tmp.string() + ": cannot write (disk full or not writable)");
  }
  io::SyncPath(tmp.string(), O_RDONLY, "file");
  std::error_code error;
  fs::rename(tmp, path, error);
  if (error) throw InputError(path.string() + ": cannot write: " + error.message());
  const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
  io::SyncPath(folder.string(), O_RDONLY | O_DIRECTORY, "directory");
}

// Seconds per unit of cost_estimate for each task, from timing the first episode of the task's
// first job that needs no other job's results.
std::map<std::string, double> MeasureCostRates(const ExperimentSpec& experiment) {
  std::map<std::string, double> rates;
  for (const JobSpec& job : experiment.jobs) {
    if (rates.count(job.task) || !job.depends_on.empty() || job.episodes == 0) continue;
    const auto start = std::chrono::steady_clock::now();
    MakeJob(job, experiment, {})->RunEpisode(0);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    rates[job.task] = seconds / (job.cost_estimate / static_cast<double>(job.episodes));
  }
  return rates;
}

void PrintDryRun(const ExperimentSpec& experiment, int threads) {
  const std::map<std::string, double> rates = MeasureCostRates(experiment);
  std::printf("%-52s %-9s %-10s %-10s %5s %9s %10s\n", "job", "task", "agent", "robot", "seed",
              "episodes", "estimate");
  double total = 0.0, longest = 0.0;
  for (const auto& job : experiment.jobs) {
    const auto rate = rates.find(job.task);
    const double seconds = rate == rates.end() ? NAN : rate->second * job.cost_estimate;
    if (std::isfinite(seconds)) {
      total += seconds;
      longest = std::max(longest, seconds);
    }
    std::printf("%-52s %-9s %-10s %-10s %5lld %9lld %10s\n", job.id.c_str(), job.task.c_str(),
                job.agent.c_str(), job.robot.c_str(), static_cast<long long>(job.seed_index),
                static_cast<long long>(job.episodes), ProgressReporter::FormatDuration(seconds).c_str());
  }
  // Work spread over the threads, but never shorter than the longest job.
  const double wall = std::max(total / threads, longest);
  std::printf("%zu jobs, %lld episodes, %d threads: about %s of work, %s wall time "
              "(from timing one episode per task on this machine)\n",
              experiment.jobs.size(), static_cast<long long>(experiment.total_episodes()), threads,
              ProgressReporter::FormatDuration(total).c_str(), ProgressReporter::FormatDuration(wall).c_str());
}

}  // namespace

void InstallStopSignals() {
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

std::string DefaultOutDir(const std::string& name) {
  return (fs::path("runs") / (name + "-" + UtcNow("%Y%m%dT%H%M%SZ"))).string();
}

namespace {

// Refuses to resume with a config whose results-affecting keys differ from the run's.
void CheckResumeConfig(const fs::path& out_dir, const io::Config& config) {
  const fs::path stored = out_dir / "config.ini";
  if (!fs::exists(stored)) {
    throw InputError(out_dir.string() + ": no config.ini, so there is no run to resume here");
  }
  const io::Config previous = io::LoadConfig(ExperimentSchema(), {stored.string()}, {});
  std::vector<std::string> differing;
  for (const std::string& key : config.Differences(previous)) {
    if (AffectsResults(key)) differing.push_back(key);
  }
  if (!differing.empty()) {
    std::string list;
    for (const auto& key : differing) {
      list += "\n  " + key;
      if (key.rfind("sweep.", 0) != 0) list += ": run has " + previous.GetText(key) + ", now " + config.GetText(key);
    }
    throw InputError(stored.string() + ": the config differs from the run's in " +
                     std::to_string(differing.size()) + " key(s); resume with the same config or start a new --out:" + list);
  }
}

void RemoveStaleTemporaries(const fs::path& jobs_dir) {
  std::error_code error;
  if (!fs::is_directory(jobs_dir, error)) return;
  for (const auto& entry : fs::directory_iterator(jobs_dir, error)) {
    if (entry.path().filename().string().find(".tmp-") != std::string::npos) fs::remove(entry.path(), error);
  }
}

}  // namespace

int RunExperiment(const ExperimentSpec& experiment, const RunOptions& options) {
  const int threads = ResolveThreadCount(options.threads >= 0 ? options.threads : experiment.threads);
  if (options.dry_run) {
    PrintDryRun(experiment, threads);
    return kExitDone;
  }
  const fs::path out_dir = options.out_dir.empty() ? fs::path(DefaultOutDir(experiment.name))
                                                   : fs::path(options.out_dir);
  const fs::path results_path = out_dir / "results.h5";
  const fs::path jobs_dir = out_dir / "jobs";
  if (options.resume) {
    CheckResumeConfig(out_dir, *experiment.config);
    CheckResumeBuild(out_dir.string(), experiment, options.force);
    if (fs::exists(results_path)) {
      if (!options.quiet) std::cout << io::ReportText(results_path.string(), io::ReportFormat::kText);
      std::cerr << "headstart: " << results_path.string() << " is already complete; nothing to resume\n";
      return kExitDone;
    }
  } else if (fs::exists(results_path)) {
    throw InputError(results_path.string() +
                     ": a finished run is already there; choose another --out (nothing was changed)");
  } else if (fs::exists(jobs_dir) && !fs::is_empty(jobs_dir)) {
    throw InputError(jobs_dir.string() + ": an unfinished run is there; add --resume to continue it "
                     "or choose another --out (nothing was changed)");
  }
  std::error_code error;
  fs::create_directories(jobs_dir, error);
  if (error || !fs::is_directory(jobs_dir)) {
    throw InputError(out_dir.string() + ": cannot create the output folder: " +
                     (error ? error.message() : "not a directory"));
  }
  if (!options.resume) WriteTextAtomically(out_dir / "config.ini", experiment.config->ToIni());
  if (!options.resume) WriteRunProvenance(out_dir.string(), experiment);
  RemoveStaleTemporaries(jobs_dir);

  const std::size_t n = experiment.jobs.size();
  std::vector<WorkItem> items(n);
  std::map<std::string, std::size_t> index_of;
  for (std::size_t i = 0; i < n; ++i) index_of[experiment.jobs[i].id] = i;
  for (std::size_t i = 0; i < n; ++i) {
    items[i].cost = experiment.jobs[i].cost_estimate;
    for (const auto& dep : experiment.jobs[i].depends_on) items[i].dependencies.push_back(index_of.at(dep));
  }
  const auto checkpoint_path = [&](std::size_t i) {
    return (jobs_dir / (experiment.jobs[i].id + ".h5")).string();
  };
  std::vector<JobResults> results(n);
  std::vector<JobTiming> timing(n);
  std::vector<std::optional<JobCheckpoint>> resumed(n);
  ProgressCounters counters;
  if (options.resume) {
    for (std::size_t i = 0; i < n; ++i) {
      resumed[i] = ReadJobCheckpoint(checkpoint_path(i), experiment.jobs[i].id);
      if (!resumed[i]) continue;
      counters.episodes_done.fetch_add(static_cast<std::int64_t>(resumed[i]->episodes.size()));
      counters.episodes_resumed.fetch_add(static_cast<std::int64_t>(resumed[i]->episodes.size()));
      if (resumed[i]->finished) counters.jobs_done.fetch_add(1);
    }
  }
  ProgressReporter progress(static_cast<std::int64_t>(n), experiment.total_episodes(), options.quiet);
  std::atomic<bool>& stop = StopRequested();
  const auto started = std::chrono::steady_clock::now();
  const std::int64_t checkpoint_episodes = experiment.config->GetInt("checkpoint.episodes");
  const double checkpoint_seconds = experiment.config->GetDouble("checkpoint.seconds");

  // After a job fails (a full disk, a bad expert file) the others stop at their next episode
  // without writing more: the run exits with the first error.
  std::atomic<bool> failed{false};
  const auto run_job_unguarded = [&](std::size_t i) {
    const JobSpec& spec = experiment.jobs[i];
    JobResults& out = results[i];
    JobCheckpoint checkpoint;
    checkpoint.job_id = spec.id;
    if (resumed[i]) checkpoint = std::move(*resumed[i]);
    const auto finish_timing = [&] {
      timing[i] = {checkpoint.wall_seconds,
                   checkpoint.wall_seconds > 0 ? static_cast<double>(spec.episodes) / checkpoint.wall_seconds : 0.0};
    };
    if (checkpoint.finished) {
      out = std::move(checkpoint.results);
      out.episodes = std::move(checkpoint.episodes);
      finish_timing();
      return;
    }
    FinishedJobs dependencies;
    // Dependencies finished before this job started (the scheduler guarantees it), and their
    // slots are never written again, so reading them without a lock is safe.
    for (const std::size_t d : items[i].dependencies) dependencies[experiment.jobs[d].id] = &results[d];
    auto session_start = std::chrono::steady_clock::now();
    std::unique_ptr<Job> job = MakeJob(spec, experiment, dependencies);
    if (!checkpoint.episodes.empty()) job->LoadState(checkpoint.state);
    const auto save = [&] {
      const auto now = std::chrono::steady_clock::now();
      checkpoint.wall_seconds += std::chrono::duration<double>(now - session_start).count();
      session_start = now;
      checkpoint.state = {};
      job->SaveState(checkpoint.state);
      WriteJobCheckpoint(checkpoint_path(i), checkpoint);
    };
    auto last_save = std::chrono::steady_clock::now();
    std::int64_t since_save = 0;
    for (auto e = static_cast<std::int64_t>(checkpoint.episodes.size()); e < spec.episodes; ++e) {
      if (failed.load()) return;
      if (stop.load()) {
        if (since_save > 0) save();
        return;
      }
      if (RecordsEpisode(options.record, spec, e)) {
        // Recording only observes the world: the row is the one an unrecorded run gives.
        ReplayRecorder recorder;
        {
          const sim::ScopedWorldObserver recording(&recorder);
          checkpoint.episodes.push_back(job->RunEpisode(e));
        }
        io::Replay replay = recorder.Take();
        DescribeReplay(replay, out_dir.filename().string(), spec, checkpoint.episodes.back());
        fs::create_directories(out_dir / "replays");
        io::WriteReplayH5(ReplayPath(out_dir.string(), spec.id, e, "h5"), replay);
      } else {
        checkpoint.episodes.push_back(job->RunEpisode(e));
      }
      counters.RecordEpisode(spec, checkpoint.episodes.back());
      counters.episodes_done.fetch_add(1);
      ++since_save;
      const double since_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - last_save).count();
      if (e + 1 < spec.episodes && (since_save >= checkpoint_episodes || since_seconds >= checkpoint_seconds)) {
        save();
        since_save = 0;
        last_save = std::chrono::steady_clock::now();
      }
    }
    job->CollectResults(checkpoint.results);
    checkpoint.finished = true;
    save();
    out = checkpoint.results;
    out.episodes = checkpoint.episodes;
    finish_timing();
    counters.jobs_done.fetch_add(1);
  };
  const auto run_job = [&](std::size_t i) {
    try {
      run_job_unguarded(i);
    } catch (...) {
      counters.jobs_failed.fetch_add(1);
      failed.store(true);
      throw;
    }
  };

  SchedulerOptions scheduler;
  scheduler.threads = threads;
  scheduler.poll = [&] { progress.Update(counters); };
  RunWorkItems(items, run_job, scheduler, stop);
  progress.Finish(counters);

  if (stop.load() && counters.jobs_done.load() < static_cast<std::int64_t>(n)) {
    std::fprintf(stderr,
                 "interrupted: %lld of %zu jobs finished, the others checkpointed in %s\n"
                 "resume with: %s\n",
                 static_cast<long long>(counters.jobs_done.load()), n, jobs_dir.string().c_str(),
                 ((options.resume_hint.empty() ? std::string("headstart run CONFIG...") : options.resume_hint) +
                  " --resume --out " + out_dir.string()).c_str());
    return kExitInterrupted;
  }
  RunTiming run_timing;
  run_timing.created_utc = UtcNow("%Y-%m-%dT%H:%M:%SZ");
  run_timing.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  run_timing.threads = threads;
  WriteResultsFile(results_path.string(), experiment, results, timing, run_timing);
  // results.h5 holds everything now; the checkpoints are no longer needed.
  fs::remove_all(jobs_dir, error);
  if (!options.quiet) std::cout << io::ReportText(results_path.string(), io::ReportFormat::kText);
  std::cerr << "results: " << results_path.string() << "\n";
  return kExitDone;
}

}  // namespace headstart::farm
