#include "app/unchecked_read.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>

#include "app/errors.hpp"
#include "core/error.hpp"
#include "farm/runner.hpp"
#include "io/h5.hpp"

namespace headstart::app {

namespace {

// The signals of a crash (a parser's bad read, an abort, ...): any other is not the file's fault.
constexpr std::array<int, 5> kCrashSignals = {SIGSEGV, SIGBUS, SIGABRT, SIGFPE, SIGILL};

}  // namespace

int ReadPossiblyUncheckedHdf5(const std::string& path, const std::function<int()>& read) {
  if (!io::IsUncheckedHdf5(path)) return read();
  // Nothing buffered may be printed twice (once by each process).
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
  const pid_t child = ::fork();
  if (child < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (child == 0) {
    // A crash must end the child by its signal, which is how the parent tells it from an exit:
    // a sanitizer's handler (the asan-ubsan build) would turn it into exit code 1.
    for (const int crash : kCrashSignals) std::signal(crash, SIG_DFL);
    int code = farm::kExitInternal;
    try {
      code = read();
    } catch (...) {
      code = ReportCurrentException();  // as main() would
    }
    code = WithOutputWritten(code);
    std::cerr.flush();
    std::fflush(nullptr);
    ::_exit(code);
  }
  int status = 0;
  while (::waitpid(child, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  const int signal = WTERMSIG(status);
  // A reader closing the pipe (report | head), or a stop signal: not the file's fault.
  if (std::find(kCrashSignals.begin(), kCrashSignals.end(), signal) == kCrashSignals.end())
    return 128 + signal;
  throw InputError(path + ": reading it crashed libhdf5 (signal " + std::to_string(signal) +
                   "): it has no checksum block to be checked by first (written by another tool, "
                   "or its block stripped), and its HDF5 metadata is damaged");
}

}  // namespace headstart::app
