#pragma once
// Progress on stderr: jobs done, episodes per second and ETA of this process's episodes, a learning
// signal per task (each task kind says which), diverged episodes and failed jobs. One refreshing
// line on a terminal, plain lines with a UTC timestamp every `period` seconds otherwise (logs of
// overnight runs stay readable).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <map>
#include <mutex>
#include <string>

#include "farm/job.hpp"
#include "tasks/episode.hpp"

namespace headstart::farm {

/// The current UTC time in strftime's `format` (e.g. "%Y-%m-%dT%H:%M:%SZ").
std::string UtcNow(const char* format);

struct ProgressCounters {
  std::atomic<std::int64_t> jobs_done{0};
  std::atomic<std::int64_t> episodes_done{0};     // including those of an earlier process
  std::atomic<std::int64_t> episodes_resumed{0};  // done by an earlier process (--resume)
  std::atomic<std::int64_t> diverged_episodes{0};
  std::atomic<std::int64_t> jobs_failed{0};

  /// Counts the episode's divergence and feeds its task's learning signal (thread-safe).
  void RecordEpisode(const JobSpec& job, const tasks::EpisodeRecord& record);
  /// "task: signal value" for every task that has seen episodes, e.g. "dribble: learners' goal rate
  /// 0.42".
  std::string SignalText() const;

  static constexpr std::size_t kSignalWindow = 200;  // episodes per task in the signal's mean

 private:
  struct Window {
    std::string name;
    std::deque<double> values;
    double sum = 0.0;
  };
  mutable std::mutex mutex_;
  std::map<std::string, Window> signals_;
};

class ProgressReporter {
 public:
  ProgressReporter(std::int64_t total_jobs, std::int64_t total_episodes, bool quiet,
                   std::FILE* out = stderr, double line_period_s = 10.0);
  /// Prints if it is time to; cheap to call often.
  void Update(const ProgressCounters& counters);
  /// Prints the final line.
  void Finish(const ProgressCounters& counters);

  static std::string FormatDuration(double seconds);
  /// The progress line (without timestamp) after `elapsed_s` seconds of this process.
  std::string Line(const ProgressCounters& counters, double elapsed_s) const;

 private:
  std::string Line(const ProgressCounters& counters) const;
  std::int64_t total_jobs_, total_episodes_;
  bool quiet_, terminal_;
  std::FILE* out_;
  double line_period_s_;
  std::chrono::steady_clock::time_point start_, last_print_;
};

}  // namespace headstart::farm
