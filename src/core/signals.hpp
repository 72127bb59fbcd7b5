#pragma once
// Signals the process was started with ignored (nohup ignores SIGHUP): a stop handler leaves such
// a signal as the user asked.

#include <signal.h>

namespace headstart {

/// True when `number` is ignored (SIG_IGN) right now.
inline bool SignalIgnored(int number) {
  struct sigaction current {};
  return sigaction(number, nullptr, &current) == 0 && current.sa_handler == SIG_IGN;
}

}  // namespace headstart
