#pragma once
// Error types shared by every library. InputError is the user's fault (exit code 2), anything else
// that escapes to main is an internal error (exit code 1).

#include <sstream>
#include <stdexcept>
#include <string>

namespace headstart {

/// Bad input: config, command line, asset or file. The message names the file, the key (or
/// element) and what is allowed; main prints it and exits with code 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A broken invariant or a failed system call that is not the user's fault (exit code 1).
class InternalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace internal {
[[noreturn]] inline void DemandFailed(const char* condition, const char* file, int line,
                                      const std::string& message) {
  std::ostringstream out;
  out << "internal error: " << condition << " failed at " << file << ":" << line;
  if (!message.empty()) out << ": " << message;
  throw InternalError(out.str());
}
}  // namespace internal

}  // namespace headstart

/// Always-on invariant check (also in release builds): throws InternalError with context.
#define HEADSTART_DEMAND(condition, message)                                          \
  do {                                                                                \
    if (!(condition)) {                                                               \
      ::headstart::internal::DemandFailed(#condition, __FILE__, __LINE__, (message)); \
    }                                                                                 \
  } while (false)
