#include "farm/runner.hpp"

#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>

#include "core/error.hpp"
#include "farm/jobs.hpp"
#include "farm/progress.hpp"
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
  std::error_code error;
  fs::rename(tmp, path, error);
  if (error) throw InputError(path.string() + ": cannot write: " + error.message());
}

void PrintDryRun(const ExperimentSpec& experiment, int threads) {
  std::printf("%-48s %-10s %-12s %-10s %6s %9s\n", "job", "task", "agent", "robot", "seed", "episodes");
  double cost = 0;
  for (const auto& job : experiment.jobs) {
    std::printf("%-48s %-10s %-12s %-10s %6lld %9lld\n", job.id.c_str(), job.task.c_str(),
                job.agent.c_str(), job.robot.c_str(), static_cast<long long>(job.seed_index),
                static_cast<long long>(job.episodes));
    cost += job.cost_estimate;
  }
  std::printf("%zu jobs, %lld episodes, on %d threads\n", experiment.jobs.size(),
              static_cast<long long>(experiment.total_episodes()), threads);
  (void)cost;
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

int RunExperiment(const ExperimentSpec& experiment, const RunOptions& options) {
  const int threads = ResolveThreadCount(options.threads >= 0 ? options.threads : experiment.threads);
  if (options.dry_run) {
    PrintDryRun(experiment, threads);
    return kExitDone;
  }
  const fs::path out_dir = options.out_dir.empty() ? fs::path(DefaultOutDir(experiment.name))
                                                   : fs::path(options.out_dir);
  const fs::path results_path = out_dir / "results.h5";
  if (fs::exists(results_path) && !options.resume) {
    throw InputError(results_path.string() +
                     ": a finished run is already there; choose another --out (nothing was changed)");
  }
  std::error_code error;
  fs::create_directories(out_dir, error);
  if (error || !fs::is_directory(out_dir)) {
    throw InputError(out_dir.string() + ": cannot create the output folder: " +
                     (error ? error.message() : "not a directory"));
  }
  WriteTextAtomically(out_dir / "config.ini", experiment.config->ToIni());

  const std::size_t n = experiment.jobs.size();
  std::vector<WorkItem> items(n);
  std::map<std::string, std::size_t> index_of;
  for (std::size_t i = 0; i < n; ++i) index_of[experiment.jobs[i].id] = i;
  for (std::size_t i = 0; i < n; ++i) {
    items[i].cost = experiment.jobs[i].cost_estimate;
    for (const auto& dep : experiment.jobs[i].depends_on) items[i].dependencies.push_back(index_of.at(dep));
  }
  std::vector<JobResults> results(n);
  std::vector<JobTiming> timing(n);
  ProgressCounters counters;
  ProgressReporter progress(static_cast<std::int64_t>(n), experiment.total_episodes(), options.quiet);
  std::atomic<bool>& stop = StopRequested();
  const auto started = std::chrono::steady_clock::now();

  const auto run_job = [&](std::size_t i) {
    const JobSpec& spec = experiment.jobs[i];
    FinishedJobs dependencies;
    // Dependencies finished before this job started (the scheduler guarantees it), and their
    // slots are never written again, so reading them without a lock is safe.
    for (const std::size_t d : items[i].dependencies) dependencies[experiment.jobs[d].id] = &results[d];
    const auto job_start = std::chrono::steady_clock::now();
    std::unique_ptr<Job> job = MakeJob(spec, experiment, dependencies);
    JobResults& out = results[i];
    for (std::int64_t e = 0; e < spec.episodes; ++e) {
      if (stop.load()) return;
      out.episodes.push_back(job->RunEpisode(e));
      counters.episodes_done.fetch_add(1);
    }
    job->CollectResults(out);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - job_start).count();
    timing[i] = {wall, wall > 0 ? static_cast<double>(spec.episodes) / wall : 0.0};
    counters.jobs_done.fetch_add(1);
  };

  SchedulerOptions scheduler;
  scheduler.threads = threads;
  scheduler.poll = [&] { progress.Update(counters); };
  RunWorkItems(items, run_job, scheduler, stop);
  progress.Finish(counters);

  if (stop.load() && counters.jobs_done.load() < static_cast<std::int64_t>(n)) {
    std::fprintf(stderr, "interrupted: %lld of %zu jobs finished; no results.h5 was written\n",
                 static_cast<long long>(counters.jobs_done.load()), n);
    return kExitInterrupted;
  }
  RunTiming run_timing;
  run_timing.created_utc = UtcNow("%Y-%m-%dT%H:%M:%SZ");
  run_timing.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  run_timing.threads = threads;
  WriteResultsFile(results_path.string(), experiment, results, timing, run_timing);
  if (!options.quiet) {
    std::cout << io::ReportText(results_path.string(), io::ReportFormat::kText);
    std::cerr << "results: " << results_path.string() << "\n";
  }
  return kExitDone;
}

}  // namespace headstart::farm
