#include "farm/progress.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <cmath>
#include <ctime>
#include <sstream>

#include "farm/task_kinds.hpp"

namespace headstart::farm {

std::string UtcNow(const char* format) {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[64];
  std::strftime(text, sizeof text, format, &utc);
  return text;
}

void ProgressCounters::RecordEpisode(const JobSpec& job, const tasks::EpisodeRecord& record) {
  for (const auto& [name, value] : record.measurements) {
    if (name == "diverged_count" && value > 0) diverged_episodes.fetch_add(1);
  }
  const TaskKind* kind = FindTaskKind(job.task);
  if (!kind || !kind->progress_signal.value) return;
  const double value = kind->progress_signal.value(job, record);
  if (!std::isfinite(value)) return;
  const std::lock_guard<std::mutex> lock(mutex_);
  Window& window = signals_[job.task];
  window.name = kind->progress_signal.name;
  window.values.push_back(value);
  window.sum += value;
  if (window.values.size() > kSignalWindow) {
    window.sum -= window.values.front();
    window.values.pop_front();
  }
}

std::string ProgressCounters::SignalText() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  std::ostringstream text;
  text.setf(std::ios::fixed);
  text.precision(2);
  for (const auto& [task, window] : signals_) {
    if (window.values.empty()) continue;
    text << (text.tellp() > 0 ? "  " : "") << task << ": " << window.name << " "
         << window.sum / static_cast<double>(window.values.size());
  }
  return text.str();
}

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
  if (seconds > 0 && seconds < 0.95) {  // a short job is not "0s"
    std::ostringstream text;
    text.precision(1);
    text << std::fixed << seconds << "s";
    return seconds < 0.05 ? "<0.1s" : text.str();
  }
  const auto total = static_cast<long long>(std::llround(seconds));
  std::ostringstream text;
  if (total >= 3600)
    text << total / 3600 << "h" << (total % 3600) / 60 << "m";
  else if (total >= 60)
    text << total / 60 << "m" << total % 60 << "s";
  else
    text << total << "s";
  return text.str();
}

std::string ProgressReporter::Line(const ProgressCounters& counters, double elapsed) const {
  const auto episodes = counters.episodes_done.load();
  // Only this process's episodes give its speed: resumed ones took no time here.
  const auto here = episodes - counters.episodes_resumed.load();
  const double rate = elapsed > 0 ? static_cast<double>(here) / elapsed : 0.0;
  const double eta = rate > 0 ? static_cast<double>(total_episodes_ - episodes) / rate : NAN;
  std::ostringstream line;
  line.setf(std::ios::fixed);
  line.precision(1);
  line << "jobs " << counters.jobs_done.load() << "/" << total_jobs_ << "  episodes " << episodes
       << "/" << total_episodes_ << "  " << rate << " episodes/s  elapsed "
       << FormatDuration(elapsed) << "  eta " << FormatDuration(eta);
  const std::string signals = counters.SignalText();
  if (!signals.empty()) line << "  " << signals;
  line << "  diverged " << counters.diverged_episodes.load() << "  failed "
       << counters.jobs_failed.load();
  return line.str();
}

std::string ProgressReporter::Line(const ProgressCounters& counters) const {
  return Line(counters,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count());
}

namespace {

// A refreshing line longer than the terminal would wrap and stop refreshing in place.
std::string FitTerminal(std::string line, std::FILE* out) {
  winsize size{};
  if (ioctl(fileno(out), TIOCGWINSZ, &size) == 0 && size.ws_col > 10 &&
      line.size() >= size.ws_col) {
    line.resize(size.ws_col - 1);
  }
  return line;
}

}  // namespace

void ProgressReporter::Update(const ProgressCounters& counters) {
  if (quiet_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_print_).count();
  if (terminal_) {
    if (since < 0.2) return;
    std::fprintf(out_, "\r\033[K%s", FitTerminal(Line(counters), out_).c_str());
  } else {
    if (since < line_period_s_) return;
    std::fprintf(out_, "%s %s\n", UtcNow("%Y-%m-%dT%H:%M:%SZ").c_str(), Line(counters).c_str());
  }
  std::fflush(out_);
  last_print_ = now;
}

void ProgressReporter::Finish(const ProgressCounters& counters) {
  if (quiet_) return;
  if (terminal_)
    std::fprintf(out_, "\r\033[K%s\n", Line(counters).c_str());
  else
    std::fprintf(out_, "%s %s\n", UtcNow("%Y-%m-%dT%H:%M:%SZ").c_str(), Line(counters).c_str());
  std::fflush(out_);
}

}  // namespace headstart::farm
