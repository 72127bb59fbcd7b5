#pragma once
// Progress on stderr: jobs done, episodes per second, ETA. One refreshing line on a terminal,
// plain lines every `period` seconds otherwise (logs of overnight runs stay readable).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

namespace headstart::farm {

struct ProgressCounters {
  std::atomic<std::int64_t> jobs_done{0};
  std::atomic<std::int64_t> episodes_done{0};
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

 private:
  std::string Line(const ProgressCounters& counters) const;
  std::int64_t total_jobs_, total_episodes_;
  bool quiet_, terminal_;
  std::FILE* out_;
  double line_period_s_;
  std::chrono::steady_clock::time_point start_, last_print_;
};

}  // namespace headstart::farm
