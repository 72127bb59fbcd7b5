// The teleop server on loopback with a Beast client: it listens on 127.0.0.1 only, serves the
// page, refuses a second driving client, answers malformed HTTP requests and WebSocket messages
// with errors, drops connections whose frames break the protocol, and goes on serving after each.
// Every client operation has a deadline.
#include "teleop/server.hpp"

#include <gtest/gtest.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "farm/experiment.hpp"
#include "io/config.hpp"

namespace headstart::teleop {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using nlohmann::json;

constexpr auto kDeadline = std::chrono::seconds(10);

TeleopWorld World() {
  const io::Config config = io::LoadConfig(
      farm::ExperimentSchema(), {std::string(HEADSTART_SOURCE_DIR) + "/tests/configs/teleop.ini"},
      {std::string("run.assets=") + HEADSTART_SOURCE_DIR + "/assets"});
  return TeleopWorldFromConfig(config);
}

class ServerTest : public ::testing::Test {
 protected:
  virtual Pacing pacing() const { return Pacing::kTurn; }
  void SetUp() override {
    TeleopSession::Options options;
    options.pacing = pacing();
    options.live_replay = false;  // small messages; the page's replay is the session test's
    session_ =
        std::make_unique<TeleopSession>(World(), options, [this](const io::DemoEpisode& demo) {
          demos_.push_back(demo);
          return ++recorded_;
        });
    server_ = std::make_unique<TeleopServer>(*session_, 0);
    thread_ = std::thread([this] { server_->Run(false); });
  }
  void TearDown() override {
    server_->Stop();
    thread_.join();
  }

  beast::tcp_stream Connect() {
    beast::tcp_stream stream(ioc_);
    stream.expires_after(kDeadline);
    stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"),
                                 static_cast<unsigned short>(server_->port())));
    return stream;
  }

  // Sends raw bytes and reads the HTTP response.
  http::response<http::string_body> Raw(const std::string& bytes) {
    beast::tcp_stream stream = Connect();
    asio::write(stream.socket(), asio::buffer(bytes));
    beast::flat_buffer buffer;
    http::response<http::string_body> response;
    http::read(stream, buffer, response);
    return response;
  }

  http::response<http::string_body> Get(const std::string& target) {
    return Raw("GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  }

  using Ws = websocket::stream<beast::tcp_stream>;
  std::unique_ptr<Ws> Open() {
    auto ws = std::make_unique<Ws>(Connect());
    ws->handshake("127.0.0.1", "/ws");
    return ws;
  }
  json Receive(Ws& ws) {
    beast::get_lowest_layer(ws).expires_after(kDeadline);
    beast::flat_buffer buffer;
    ws.read(buffer);
    return json::parse(beast::buffers_to_string(buffer.data()));
  }
  json SendText(Ws& ws, const std::string& text) {
    beast::get_lowest_layer(ws).expires_after(kDeadline);
    ws.text(true);
    ws.write(asio::buffer(text));
    return Receive(ws);
  }
  // Waits (bounded) until the server has closed this connection.
  static bool Closed(Ws& ws) {
    beast::get_lowest_layer(ws).expires_after(kDeadline);
    beast::flat_buffer buffer;
    beast::error_code ec;
    for (int i = 0; i < 100 && !ec; ++i) ws.read(buffer, ec);
    return ec && ec != beast::error::timeout;
  }

  asio::io_context ioc_;
  std::int64_t recorded_ = 0;
  std::vector<io::DemoEpisode> demos_;
  std::unique_ptr<TeleopSession> session_;
  std::unique_ptr<TeleopServer> server_;
  std::thread thread_;
};

TEST_F(ServerTest, ListensOnLoopbackOnly) {
  // The kernel's table of listening TCP sockets: this port's is bound to 127.0.0.1 (0100007F).
  std::ifstream table("/proc/net/tcp");
  ASSERT_TRUE(table.good());
  std::string line;
  std::getline(table, line);  // header
  int found = 0;
  char port_hex[8];
  std::snprintf(port_hex, sizeof port_hex, "%04X", server_->port());
  while (std::getline(table, line)) {
    std::istringstream fields(line);
    std::string slot, local, remote, state;
    fields >> slot >> local >> remote >> state;
    if (state != "0A" || local.substr(local.find(':') + 1) != port_hex) continue;
    ++found;
    EXPECT_EQ(local.substr(0, local.find(':')), "0100007F") << line;
  }
  EXPECT_EQ(found, 1);
  EXPECT_EQ(server_->url(), "http://127.0.0.1:" + std::to_string(server_->port()) + "/");
}

TEST_F(ServerTest, ServesThePageAndAnswersBadRequestsWithErrors) {
  const auto page = Get("/");
  EXPECT_EQ(page.result(), http::status::ok);
  EXPECT_NE(page.body().find("headstartStartViewer"), std::string::npos);
  EXPECT_NE(page.body().find("headstartTeleop"), std::string::npos);
  EXPECT_EQ(Get("/etc/passwd").result(), http::status::not_found);
  EXPECT_EQ(Raw("GARBAGE\r\n\r\n").result(), http::status::bad_request);
  EXPECT_EQ(Raw("GET / HTTP/9\r\n\r\n").result(), http::status::bad_request);
  EXPECT_EQ(Raw("GET / HTTP/1.1\r\nX: " + std::string(20000, 'a') + "\r\n\r\n").result(),
            http::status::bad_request);
  EXPECT_EQ(Raw("POST / HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 3\r\n\r\nabc").result(),
            http::status::method_not_allowed);
  EXPECT_EQ(Raw("POST / HTTP/1.1\r\nContent-Length: 999999\r\n\r\n").result(),
            http::status::bad_request);  // over the body limit
  // Bytes that are no HTTP at all, then a closed connection: the server goes on.
  {
    beast::tcp_stream stream = Connect();
    asio::write(stream.socket(), asio::buffer(std::string("\x00\xff\x16\x03\x01", 5)));
  }
  EXPECT_EQ(Get("/").result(), http::status::ok);
}

TEST_F(ServerTest, HeadPipelinedRequestsAndQueriesAreAnsweredAsHttpSays) {
  const auto page = Get("/");
  // HEAD: the GET's headers, its length included, and no body.
  {
    beast::tcp_stream stream = Connect();
    asio::write(stream.socket(),
                asio::buffer(std::string("HEAD / HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")));
    beast::flat_buffer buffer;
    http::response_parser<http::empty_body> parser;
    parser.skip(true);  // a response to HEAD has no body whatever its Content-Length says
    http::read(stream, buffer, parser);
    EXPECT_EQ(parser.get().result(), http::status::ok);
    EXPECT_EQ(parser.get()[http::field::content_length], std::to_string(page.body().size()));
  }
  // Three requests in one write: three answers, in order.
  {
    beast::tcp_stream stream = Connect();
    std::string three;
    for (const char* target : {"/favicon.ico", "/nope", "/?v=2"})
      three += std::string("GET ") + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
    asio::write(stream.socket(), asio::buffer(three));
    beast::flat_buffer buffer;
    for (const http::status expected :
         {http::status::no_content, http::status::not_found, http::status::ok}) {
      http::response<http::string_body> response;
      http::read(stream, buffer, response);
      EXPECT_EQ(response.result(), expected);
    }
  }
  const auto post = Raw("POST / HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 0\r\n\r\n");
  EXPECT_EQ(post.result(), http::status::method_not_allowed);
  EXPECT_EQ(post[http::field::allow], "GET, HEAD");
}

TEST_F(ServerTest, OnlyItsOwnPageMayDriveTheRobot) {
  // Another site's page in the same browser (its Origin), or one that rebound its own name to
  // 127.0.0.1 (its Host), is refused; the page's own names are served.
  const std::string port = std::to_string(server_->port());
  const std::string upgrade =
      "GET /ws HTTP/1.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
      "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n";
  const auto evil_origin =
      Raw(upgrade + "Host: 127.0.0.1:" + port + "\r\nOrigin: http://evil.example\r\n\r\n");
  EXPECT_EQ(evil_origin.result(), http::status::forbidden);
  EXPECT_NE(evil_origin.body().find("other origins"), std::string::npos) << evil_origin.body();
  EXPECT_EQ(Raw(upgrade + "Host: evil.example:" + port + "\r\n\r\n").result(),
            http::status::forbidden);
  EXPECT_EQ(Raw("GET / HTTP/1.1\r\nHost: evil.example:" + port + "\r\n\r\n").result(),
            http::status::forbidden);
  EXPECT_EQ(Raw("GET / HTTP/1.1\r\nHost: localhost:" + port +
                "\r\nOrigin: http://localhost:" + port + "\r\n\r\n")
                .result(),
            http::status::ok);
  // The page's own origin may open the WebSocket.
  Ws ws(Connect());
  ws.set_option(websocket::stream_base::decorator([&](websocket::request_type& request) {
    request.set(http::field::origin, "http://127.0.0.1:" + port);
  }));
  ws.handshake("127.0.0.1:" + port, "/ws");
  EXPECT_EQ(Receive(ws)["type"], "hello");
}

// A browser's Origin leaves out the scheme's default port: on port 80 the page's own socket was
// refused (403) and the page could not connect.
TEST(IsOwnAddress, HostsMayOmitThePortOriginsOnlyTheDefaultOne) {
  EXPECT_TRUE(IsOwnAddress("127.0.0.1:8765", 8765, true));
  EXPECT_TRUE(IsOwnAddress("localhost", 8765, true));
  EXPECT_FALSE(IsOwnAddress("evil.example:8765", 8765, true));
  EXPECT_TRUE(IsOwnAddress("http://127.0.0.1:8765", 8765, false));
  EXPECT_FALSE(IsOwnAddress("http://127.0.0.1", 8765, false));
  EXPECT_TRUE(IsOwnAddress("http://127.0.0.1", 80, false));
  EXPECT_TRUE(IsOwnAddress("http://localhost", 80, false));
  EXPECT_TRUE(IsOwnAddress("http://127.0.0.1:80", 80, false));
  EXPECT_FALSE(IsOwnAddress("http://evil.example", 80, false));
}

TEST_F(ServerTest, OneDrivingClientAtATime) {
  auto first = Open();
  EXPECT_EQ(Receive(*first)["type"], "hello");
  Ws second(Connect());
  websocket::response_type response;
  beast::error_code ec;
  second.handshake(response, "127.0.0.1", "/ws", ec);
  EXPECT_EQ(ec, websocket::error::upgrade_declined) << ec.message();
  // The refusal as HTTP says why.
  const auto refused =
      Raw("GET /ws HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
          "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n");
  EXPECT_EQ(refused.result(), http::status::conflict);
  EXPECT_NE(refused.body().find("one client at a time"), std::string::npos);
  // The page itself is still served to anyone, and the first client still drives.
  EXPECT_EQ(Get("/").result(), http::status::ok);
  EXPECT_EQ(SendText(*first, R"({"type":"key","key":"w"})")["decision"], 1);
  first->close(websocket::close_code::normal);
  // Once it is gone, another client may drive: the episode the first one left is started over.
  auto third = Open();
  const json hello = Receive(*third);
  EXPECT_EQ(hello["type"], "hello");
  EXPECT_EQ(hello["state"]["decision"], 0);
}

TEST_F(ServerTest, MalformedMessagesGetErrorsAndBrokenFramesCloseOnlyThatConnection) {
  {
    auto ws = Open();
    Receive(*ws);
    EXPECT_EQ(SendText(*ws, "garbage")["type"], "error");
    EXPECT_EQ(SendText(*ws, R"({"type":"key","key":"w","down":"maybe"})")["type"], "error");
    EXPECT_EQ(SendText(*ws, R"({"type":"fly"})")["type"], "error");
    beast::get_lowest_layer(*ws).expires_after(kDeadline);
    ws->binary(true);
    ws->write(asio::buffer(std::string("\x01\x02\x03", 3)));
    const json binary = Receive(*ws);
    EXPECT_EQ(binary["type"], "error");
    EXPECT_NE(binary["message"].get<std::string>().find("binary"), std::string::npos);
    EXPECT_EQ(SendText(*ws, R"({"type":"key","key":"s"})")["decision"], 1);  // still driving
    // A message over the 64 KiB limit: the server closes this connection.
    ws->text(true);
    beast::error_code ec;
    ws->write(asio::buffer(std::string(100 * 1024, ' ')), ec);
    EXPECT_TRUE(Closed(*ws));
  }
  {
    // Not a WebSocket frame (reserved bits and opcode set, a whole header's worth of bytes).
    auto ws = Open();
    Receive(*ws);
    asio::write(beast::get_lowest_layer(*ws).socket(),
                asio::buffer(std::string(32, '\xff') + " garbage"));
    EXPECT_TRUE(Closed(*ws));
  }
  {
    // Invalid UTF-8 in a text frame.
    auto ws = Open();
    Receive(*ws);
    ws->text(true);
    beast::error_code ec;
    ws->write(asio::buffer(std::string("\xc3\x28\xff", 3)), ec);
    EXPECT_TRUE(Closed(*ws));
  }
  // After all that, a fresh client drives the episode from its start (the dropped clients'
  // decisions are not part of its demonstration).
  auto ws = Open();
  const json hello = Receive(*ws);
  EXPECT_EQ(hello["state"]["decision"], 0);
  EXPECT_EQ(SendText(*ws, R"({"type":"key","key":"w"})")["decision"], 1);
  EXPECT_EQ(Get("/").result(), http::status::ok);
}

class RealTimeServerTest : public ServerTest {
 protected:
  Pacing pacing() const override { return Pacing::kRealtime; }
};

TEST_F(RealTimeServerTest, TheWorldRunsOnTheClockWithTheHeldKey) {
  auto ws = Open();
  EXPECT_EQ(Receive(*ws)["pacing"], "realtime");
  beast::get_lowest_layer(*ws).expires_after(kDeadline);
  ws->text(true);
  ws->write(asio::buffer(std::string(R"({"type":"key","key":"r","down":true})")));
  // Decisions come every 0.5 s of wall-clock time by themselves: 2 s make the episode.
  std::vector<json> states;
  json end;
  for (int i = 0; i < 10 && end.is_null(); ++i) {
    const json m = Receive(*ws);
    if (m["type"] == "state") states.push_back(m);
    if (m["type"] == "episode_end") end = m;
    if (states.size() == 2) {  // let go: the next decisions stop
      ws->write(asio::buffer(std::string(R"({"type":"key","key":"r","down":false})")));
    }
  }
  ASSERT_FALSE(end.is_null());
  EXPECT_EQ(end["decisions"], 4);
  EXPECT_EQ(recorded_, 1);
  ASSERT_EQ(states.size(), 3u);  // decisions 1 to 3; the fourth ends the episode
  EXPECT_EQ(states[0]["decision"], 1);
  EXPECT_EQ(states[1]["decision"], 2);
  EXPECT_EQ(states[1]["held"], "walk_fast");
  // While held the key acts (a tick may come before the key arrives: stop), released it stops.
  ASSERT_EQ(demos_.size(), 1u);
  const std::vector<std::int64_t>& actions = demos_[0].action;
  EXPECT_EQ(actions[1], 1);
  EXPECT_EQ(actions[3], 4);
  EXPECT_EQ(demos_[0].pacing, "realtime");
}

}  // namespace
}  // namespace headstart::teleop
