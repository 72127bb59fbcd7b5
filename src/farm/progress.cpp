#include "farm/progress.hpp"

#include <unistd.h>

#include <cmath>
#include <sstream>

namespace headstart::farm {

ProgressReporter::ProgressReporter(std::int64_t total_jobs, std::int64_t total_episodes, bool quiet,
                                   std::FILE* out, double line_period_s)
    : total_jobs_(total_jobs),
      total_episodes_(total_episodes),
      quiet_(quiet),
      terminal_(isatty(fileno(out)) != 0),
      out_(out),
      line_period_s_(line_period_s),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {}

std::string ProgressReporter::FormatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--";
  const auto total = static_cast<long long>(std::llround(seconds));
  std::ostringstream text;
  if (total >= 3600) text << total / 3600 << "h" << (total % 3600) / 60 << "m";
  else if (total >= 60) text << total / 60 << "m" << total % 60 << "s";
  else text << total << "s";
  return text.str();
}

std::string ProgressReporter::Line(const ProgressCounters& counters) const {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const auto episodes = counters.episodes_done.load();
  const double rate = elapsed > 0 ? static_cast<double>(episodes) / elapsed : 0.0;
  const double eta = rate > 0 ? static_cast<double>(total_episodes_ - episodes) / rate : NAN;
  std::ostringstream line;
  line.setf(std::ios::fixed);
  line.precision(1);
  line << "jobs " << counters.jobs_done.load() << "/" << total_jobs_ << "  episodes " << episodes
       << "/" << total_episodes_ << "  " << rate << " episodes/s  elapsed "
       << FormatDuration(elapsed) << "  eta " << FormatDuration(eta);
  return line.str();
}

void ProgressReporter::Update(const ProgressCounters& counters) {
  if (quiet_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_print_).count();
  if (terminal_) {
    if (since < 0.2) return;
    std::fprintf(out_, "\r\033[K%s", Line(counters).c_str());
  } else {
    if (since < line_period_s_) return;
    std::fprintf(out_, "%s\n", Line(counters).c_str());
  }
  std::fflush(out_);
  last_print_ = now;
}

void ProgressReporter::Finish(const ProgressCounters& counters) {
  if (quiet_) return;
  std::fprintf(out_, terminal_ ? "\r\033[K%s\n" : "%s\n", Line(counters).c_str());
  std::fflush(out_);
}

}  // namespace headstart::farm
