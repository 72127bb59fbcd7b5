#pragma once
// The teleop server: HTTP and WebSocket (Boost.Beast) on 127.0.0.1 only, one thread. GET / serves
// the teleop page (the replay viewer in live mode plus teleop_page.js); the page's WebSocket at /ws
// carries JSON messages to and from the TeleopSession. One client at a time: a second WebSocket is
// refused (HTTP 409) while one is connected; any number of plain page loads are served. A
// malformed HTTP request gets 400, a malformed message an error message (the session's), a frame
// that breaks the WebSocket protocol (or a message over 64 KiB) closes that connection; the server
// goes on serving in every case.

#include <functional>
#include <memory>
#include <string>

#include "teleop/session.hpp"

namespace headstart::teleop {

/// The page, with no data: the WebSocket brings it.
std::string TeleopPageHtml();

/// Throws InputError naming --port unless 0 (any free port) <= port <= 65535.
void ValidatePort(int port);

/// Whether a request's Host (`is_host`) or Origin header names this server on `port`: 127.0.0.1
/// or localhost, with the port, or without it (a Host may omit it; an Origin omits it when it is
/// the scheme's default, 80).
bool IsOwnAddress(const std::string& value, int port, bool is_host);

class TeleopServer {
 public:
  /// Binds 127.0.0.1:port (0: a free port the kernel picks). Throws InputError when the port cannot
  /// be bound (in use, or out of range).
  TeleopServer(TeleopSession& session, int port);
  ~TeleopServer();
  TeleopServer(const TeleopServer&) = delete;
  TeleopServer& operator=(const TeleopServer&) = delete;

  int port() const;
  std::string url() const;  // http://127.0.0.1:PORT/
  /// Serves until Stop() or, with `stop_on_signals`, SIGINT, SIGTERM or SIGHUP (unless ignored).
  /// `ready` is called once the signals are caught, before the first request is served: a caller
  /// prints the URL there, so that whoever reads it may signal at once.
  void Run(bool stop_on_signals, const std::function<void()>& ready = {});
  /// Ends Run (thread-safe); the episode in progress is dropped, recorded ones stay.
  void Stop();

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace headstart::teleop
