#include "teleop/server.hpp"

#include <signal.h>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <csignal>
#include <deque>
#include <iostream>

#include "core/error.hpp"
#include "core/signals.hpp"

namespace headstart::teleop {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

namespace {

constexpr std::size_t kMaxRequestBody = 16 * 1024;  // the page sends no bodies
constexpr std::size_t kMaxMessage = 64 * 1024;      // a key message is a few dozen bytes
constexpr auto kRequestTimeout = std::chrono::seconds(30);
constexpr std::size_t kMaxQueued = 64;  // updates waiting for a client that does not read them

}  // namespace

class TeleopServer::Impl {
 public:
  class WsClient;

  Impl(TeleopSession& session, int port) : session_(session), acceptor_(ioc_), timer_(ioc_) {
    ValidatePort(port);
    const tcp::endpoint endpoint(asio::ip::make_address("127.0.0.1"),
                                 static_cast<unsigned short>(port));
    beast::error_code ec;
    acceptor_.open(endpoint.protocol(), ec);
    if (!ec) acceptor_.set_option(asio::socket_base::reuse_address(true), ec);
    if (!ec) acceptor_.bind(endpoint, ec);
    if (!ec) acceptor_.listen(asio::socket_base::max_listen_connections, ec);
    if (ec) {
      throw InputError("--port " + std::to_string(port) + ": cannot listen on 127.0.0.1:" +
                       std::to_string(port) + " (" + ec.message() + ")");
    }
    page_ = TeleopPageHtml();
  }

  int port() const { return acceptor_.local_endpoint().port(); }

  void Run(bool stop_on_signals, const std::function<void()>& ready) {
    std::optional<asio::signal_set> signals;
    if (stop_on_signals) {
      signals.emplace(ioc_, SIGINT, SIGTERM);
      // A closed terminal stops it the same way, unless SIGHUP is ignored (nohup).
      if (!SignalIgnored(SIGHUP)) signals->add(SIGHUP);
      signals->async_wait([this](const beast::error_code& ec, int) {
        if (!ec) ioc_.stop();
      });
    }
    // One hangup often arrives twice (the shell forwards it, the kernel sends its own): once the
    // set is gone (Asio then restores SIG_DFL), a second one must not kill the process before it
    // has cleaned up. Blocked while the set goes and SIGHUP becomes ignored, so none slips in.
    struct IgnoreHangupsAfter {
      std::optional<asio::signal_set>& signals;
      ~IgnoreHangupsAfter() {
        if (!signals) return;
        sigset_t hangup, before;
        sigemptyset(&hangup);
        sigaddset(&hangup, SIGHUP);
        pthread_sigmask(SIG_BLOCK, &hangup, &before);
        signals.reset();
        std::signal(SIGHUP, SIG_IGN);
        pthread_sigmask(SIG_SETMASK, &before, nullptr);
      }
    } ignore_hangups_after{signals};
    if (ready) ready();  // the signals are caught from here on
    Accept();
    if (session_.pacing() == Pacing::kRealtime) ScheduleTick(std::chrono::steady_clock::now());
    // A handler that throws (a bug, not bad input: that gets error messages) is reported and the
    // server goes on serving, as Asio's run loop allows.
    for (;;) {
      try {
        ioc_.run();
        return;
      } catch (const std::exception& e) {
        std::cerr << "headstart teleop: internal error (serving on): " << e.what() << "\n";
      }
    }
  }

  void Stop() {
    asio::post(ioc_, [this] { ioc_.stop(); });
  }

  void Accept() {
    acceptor_.async_accept([this](const beast::error_code& ec, tcp::socket socket) {
      if (ec == asio::error::operation_aborted) return;
      if (!ec) {
        accept_failing_ = false;
        ServeHttp(std::make_shared<beast::tcp_stream>(std::move(socket)));
        Accept();
        return;
      }
      // Out of file descriptors (or another accept error): the pending connection stays in the
      // kernel's queue, so accepting again at once would spin. Wait until connections close.
      if (!accept_failing_) {
        std::cerr << "headstart teleop: cannot accept connections (" << ec.message()
                  << "); retrying every 0.1 s\n";
      }
      accept_failing_ = true;
      accept_retry_.expires_after(std::chrono::milliseconds(100));
      accept_retry_.async_wait([this](const beast::error_code& wait) {
        if (!wait) Accept();
      });
    });
  }

  // Real time: one decision per decision period of wall-clock time while a client drives.
  void ScheduleTick(std::chrono::steady_clock::time_point at) {
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(session_.decision_period_s()));
    next_tick_ = at + period;
    timer_.expires_at(next_tick_);
    timer_.async_wait([this](const beast::error_code& ec) {
      if (ec) return;
      if (client_) Send(session_.Tick());
      // A decision that took longer than a period does not make the next ones hurry.
      ScheduleTick(
          std::max(next_tick_, std::chrono::steady_clock::now() - std::chrono::milliseconds(1)));
    });
  }

  void Send(const std::vector<nlohmann::json>& messages);

  // One HTTP connection: requests until it closes, or its upgrade to the WebSocket.
  // The connection's buffer is kept from request to request: a client may send several at once
  // (pipelining), and what was read past one request belongs to the next.
  void ServeHttp(std::shared_ptr<beast::tcp_stream> stream,
                 std::shared_ptr<beast::flat_buffer> buffer = nullptr) {
    if (!buffer) buffer = std::make_shared<beast::flat_buffer>();
    auto parser = std::make_shared<http::request_parser<http::string_body>>();
    parser->header_limit(8 * 1024);
    parser->body_limit(kMaxRequestBody);
    stream->expires_after(kRequestTimeout);
    http::async_read(*stream, *buffer, *parser,
                     [this, stream, buffer, parser](const beast::error_code& ec, std::size_t) {
                       if (ec == http::error::end_of_stream || ec == beast::error::timeout ||
                           ec == asio::error::connection_reset || ec == asio::error::eof) {
                         beast::error_code ignored;
                         stream->socket().shutdown(tcp::socket::shutdown_send, ignored);
                         return;
                       }
                       if (ec) {
                         Respond(stream, buffer, http::status::bad_request, "text/plain",
                                 "malformed HTTP request: " + ec.message() + "\n", false, 11);
                         return;
                       }
                       http::request<http::string_body> request = parser->release();
                       HandleRequest(stream, buffer, std::move(request));
                     });
  }

  void HandleRequest(const std::shared_ptr<beast::tcp_stream>& stream,
                     const std::shared_ptr<beast::flat_buffer>& buffer,
                     http::request<http::string_body> request);

  // A HEAD request gets the headers of the GET answer (its Content-Length too) and no body.
  void Respond(const std::shared_ptr<beast::tcp_stream>& stream,
               const std::shared_ptr<beast::flat_buffer>& buffer, http::status status,
               const std::string& type, std::string body, bool keep_alive, unsigned version,
               bool head = false) {
    auto response = std::make_shared<http::response<http::string_body>>(status, version);
    response->set(http::field::server, "headstart teleop");
    response->set(http::field::content_type, type);
    response->set(http::field::cache_control, "no-store");
    if (status == http::status::method_not_allowed) response->set(http::field::allow, "GET, HEAD");
    response->keep_alive(keep_alive);
    const std::size_t length = body.size();
    if (!head) response->body() = std::move(body);
    response->prepare_payload();
    if (head) response->content_length(length);
    stream->expires_after(kRequestTimeout);
    http::async_write(
        *stream, *response,
        [this, stream, buffer, response, keep_alive](const beast::error_code& ec, std::size_t) {
          if (ec) return;
          if (keep_alive) {
            ServeHttp(stream, buffer);
          } else {
            beast::error_code ignored;
            stream->socket().shutdown(tcp::socket::shutdown_send, ignored);
          }
        });
  }

  TeleopSession& session_;
  asio::io_context ioc_;
  tcp::acceptor acceptor_;
  asio::steady_timer timer_;
  asio::steady_timer accept_retry_{ioc_};
  bool accept_failing_ = false;  // reported once until an accept succeeds again
  std::chrono::steady_clock::time_point next_tick_;
  std::string page_;
  std::shared_ptr<WsClient> client_;  // the one driving client
};

// The driving client's WebSocket: reads messages, hands them to the session, writes the replies
// in order (one write at a time, as Beast requires).
class TeleopServer::Impl::WsClient : public std::enable_shared_from_this<WsClient> {
 public:
  WsClient(Impl& server, beast::tcp_stream&& stream) : server_(server), ws_(std::move(stream)) {}

  void Start(http::request<http::string_body> request) {
    beast::get_lowest_layer(ws_).expires_never();
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.read_message_max(kMaxMessage);
    ws_.async_accept(request, [self = shared_from_this()](const beast::error_code& ec) {
      if (ec) return self->Gone();
      self->Queue(self->server_.session_.Hello().dump(-1, ' ', false,
                                                      nlohmann::json::error_handler_t::replace));
      self->Read();
    });
  }

  void Queue(std::string text) {
    if (closed_) return;
    if (outbox_.size() >= kMaxQueued) {
      // A client that stopped reading: its updates would pile up (each holds the whole episode).
      std::cerr << "headstart teleop: the page reads no updates; its connection is closed\n";
      beast::error_code ignored;
      beast::get_lowest_layer(ws_).socket().close(ignored);
      return Gone();
    }
    outbox_.push_back(std::make_shared<std::string>(std::move(text)));
    if (outbox_.size() == 1) Write();
  }

 private:
  void Read() {
    ws_.async_read(buffer_, [self = shared_from_this()](const beast::error_code& ec, std::size_t) {
      if (ec) return self->Gone();  // closed, or a frame that breaks the protocol (Beast closes)
      std::vector<nlohmann::json> replies;
      if (!self->ws_.got_text()) {
        replies.push_back(
            {{"type", "error"}, {"message", "binary frames are not understood: send JSON text"}});
      } else {
        const std::string text = beast::buffers_to_string(self->buffer_.data());
        try {
          replies = self->server_.session_.Handle(text);
        } catch (const std::exception& e) {
          // The session refuses bad input with messages; anything else is its bug, reported to
          // the client and on stderr rather than taking the server down.
          std::cerr << "headstart teleop: internal error handling a message: " << e.what() << "\n";
          replies.push_back(
              {{"type", "error"}, {"message", std::string("internal error: ") + e.what()}});
        }
      }
      self->buffer_.consume(self->buffer_.size());
      for (const nlohmann::json& reply : replies)
        self->Queue(reply.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
      self->Read();
    });
  }

  void Write() {
    ws_.text(true);
    ws_.async_write(asio::buffer(*outbox_.front()),
                    [self = shared_from_this()](const beast::error_code& ec, std::size_t) {
                      if (ec) return self->Gone();
                      self->outbox_.pop_front();
                      if (!self->outbox_.empty()) self->Write();
                    });
  }

  void Gone() {
    if (closed_) return;
    closed_ = true;
    outbox_.clear();
    if (server_.client_.get() == this) {
      server_.client_.reset();
      server_.session_.Disconnected();
    }
  }

  Impl& server_;
  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  std::deque<std::shared_ptr<std::string>> outbox_;
  bool closed_ = false;
};

void TeleopServer::Impl::Send(const std::vector<nlohmann::json>& messages) {
  if (!client_) return;
  for (const nlohmann::json& m : messages)
    client_->Queue(m.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
}

void TeleopServer::Impl::HandleRequest(const std::shared_ptr<beast::tcp_stream>& stream,
                                       const std::shared_ptr<beast::flat_buffer>& buffer,
                                       http::request<http::string_body> request) {
  const unsigned version = request.version();
  const bool keep_alive = request.keep_alive();
  const std::string target(request.target());
  // Loopback binding keeps other machines out, not other web pages: a page open in the same
  // browser could reach 127.0.0.1 (directly, or by DNS rebinding a name of its own to it) and
  // drive the robot, recording its demonstrations. Only this server's own names are served.
  const std::string here = ":" + std::to_string(port());
  const std::string host(request[http::field::host]);
  if (!IsOwnAddress(host, port(), true)) {
    return Respond(stream, buffer, http::status::forbidden, "text/plain",
                   "Host '" + host.substr(0, 100) + "' is not this server (open http://127.0.0.1" +
                       here + "/)\n",
                   false, version);
  }
  const auto origin = request.find(http::field::origin);
  if (origin != request.end() && !IsOwnAddress(std::string(origin->value()), port(), false)) {
    return Respond(stream, buffer, http::status::forbidden, "text/plain",
                   "requests from pages of other origins are refused (only the teleop page at "
                   "http://127.0.0.1" +
                       here + "/ may drive the robot)\n",
                   false, version);
  }
  if (websocket::is_upgrade(request)) {
    if (target != "/ws") {
      return Respond(stream, buffer, http::status::not_found, "text/plain",
                     "no WebSocket at " + target + " (the teleop page's is /ws)\n", false, version);
    }
    if (client_) {
      return Respond(stream, buffer, http::status::conflict, "text/plain",
                     "another page is driving the robot: one client at a time (close it, or "
                     "reload this page once it is closed)\n",
                     false, version);
    }
    // Bytes the client sent after its upgrade request belong to the WebSocket: none are expected
    // before the handshake's answer, so the buffer is dropped.
    (void)buffer;
    client_ = std::make_shared<WsClient>(*this, std::move(*stream));
    client_->Start(std::move(request));
    return;
  }
  if (request.method() != http::verb::get && request.method() != http::verb::head) {
    return Respond(stream, buffer, http::status::method_not_allowed, "text/plain",
                   "only GET is served here\n", keep_alive, version);
  }
  const bool head = request.method() == http::verb::head;
  // The path without its query: the page takes no parameters, but a bookmark may carry some.
  const std::string path = target.substr(0, target.find('?'));
  if (path == "/" || path == "/index.html") {
    return Respond(stream, buffer, http::status::ok, "text/html; charset=utf-8", page_, keep_alive,
                   version, head);
  }
  if (path == "/favicon.ico")  // browsers ask; the page has none
    return Respond(stream, buffer, http::status::no_content, "text/plain", "", keep_alive, version);
  Respond(stream, buffer, http::status::not_found, "text/plain",
          "not found: " + target.substr(0, 200) + " (the teleop page is at /)\n", keep_alive,
          version);
}

void ValidatePort(int port) {
  if (port < 0 || port > 65535)
    throw InputError("--port " + std::to_string(port) + ": allowed 0 (any free port) .. 65535");
}

bool IsOwnAddress(const std::string& value, int port, bool is_host) {
  const std::string with_port = ":" + std::to_string(port);
  for (const char* name : {"127.0.0.1", "localhost"}) {
    if (is_host) {
      if (value == name || value == name + with_port) return true;
    } else if (value == std::string("http://") + name + with_port ||
               (port == 80 && value == std::string("http://") + name)) {
      return true;  // browsers leave the scheme's default port out of Origin
    }
  }
  return false;
}

TeleopServer::TeleopServer(TeleopSession& session, int port)
    : impl_(std::make_unique<Impl>(session, port)) {}
TeleopServer::~TeleopServer() = default;
int TeleopServer::port() const { return impl_->port(); }
std::string TeleopServer::url() const { return "http://127.0.0.1:" + std::to_string(port()) + "/"; }
void TeleopServer::Run(bool stop_on_signals, const std::function<void()>& ready) {
  impl_->Run(stop_on_signals, ready);
}
void TeleopServer::Stop() { impl_->Stop(); }

}  // namespace headstart::teleop
