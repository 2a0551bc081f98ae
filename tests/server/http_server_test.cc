#include "server/http_server.h"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/time.h>

#include <array>
#include <atomic>
#include <boost/asio/connect.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <functional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "api/problem.h"
#include "storage/database.h"
#include "tests/support/raw_exchange.h"

namespace utcell::server {
namespace {

TEST(ConstantTimeEquals, ComparesWholeStrings) {
  EXPECT_TRUE(ConstantTimeEquals("secret-token", "secret-token"));
  EXPECT_FALSE(ConstantTimeEquals("secret-token", "secret-tokem"));
  EXPECT_FALSE(ConstantTimeEquals("secret", "secret-token"));
  EXPECT_FALSE(ConstantTimeEquals("", "x"));
  EXPECT_TRUE(ConstantTimeEquals("", ""));
}

// Routes /slow (answers after `slow`) and /fast.
void AddTestRoutes(api::Router& router, std::chrono::milliseconds slow) {
  router.Add("GET", "/slow", {.summary = "s", .responses = {{200, "ok"}}},
             [slow](api::Request&) {
               std::this_thread::sleep_for(slow);
               return api::Response::Json(200, {{"slow", true}});
             });
  router.Add("GET", "/fast", {.summary = "s", .responses = {{200, "ok"}}},
             [](api::Request&) {
               return api::Response::Json(200, {{"fast", true}});
             });
  router.Add("GET", "/invalid", {.summary = "s", .responses = {{422, "no"}}},
             [](api::Request&) -> api::Response {
               throw api::ApiError::Unprocessable("/query/x", "is wrong");
             });
}

// Sends `bytes` on a new loopback connection and reads until the server
// closes it.
std::string Exchange(unsigned short port, const std::string& bytes) {
  return utcell::testing::SendRaw(port, bytes).response;
}

// An in-process server with a router of its own, to look at the front end
// alone.
class FrontEnd : public ::testing::Test {
 protected:
  void SetUp() override {
    AddTestRoutes(router_, std::chrono::milliseconds(300));
    config_.port = 0;
    config_.max_pipelined = 4;
    // Shorter than the slow handler: a read-ahead must not cut its response
    // off.
    config_.header_timeout = std::chrono::milliseconds(100);
    config_.idle_timeout = std::chrono::milliseconds(1000);
    server_ = std::make_unique<HttpServer>(config_, router_, metrics_,
                                           liveness_probe_);
    port_ = server_->Listen().port();
    server_->Start();
  }
  void TearDown() override { server_->Shutdown(); }

  std::string Exchange(const std::string& bytes) {
    return server::Exchange(port_, bytes);
  }

  Config config_;
  api::Router router_;
  api::Metrics metrics_;
  std::function<void()> liveness_probe_;  // none: every /healthz is routed
  std::unique_ptr<HttpServer> server_;
  unsigned short port_ = 0;
};

TEST_F(FrontEnd, PipelinedResponsesKeepRequestOrderBehindASlowHandler) {
  std::string req =
      "GET /slow HTTP/1.1\r\nHost: x\r\n\r\n"
      "GET /fast HTTP/1.1\r\nHost: x\r\n\r\n"
      "GET /fast HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n";
  std::string out = Exchange(req);
  size_t slow = out.find("{\"slow\":true}");
  size_t fast = out.find("{\"fast\":true}");
  ASSERT_NE(slow, std::string::npos) << out;
  ASSERT_NE(fast, std::string::npos);
  EXPECT_LT(slow, fast);
  EXPECT_NE(out.find("{\"fast\":true}", fast + 1), std::string::npos);
}

TEST_F(FrontEnd, MoreThanThePipelineLimitIsStillServedInOrder) {
  std::string req;
  for (int i = 0; i < 12; ++i) req += "GET /fast HTTP/1.1\r\nHost: x\r\n\r\n";
  req += "GET /slow HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n";
  std::string out = Exchange(req);
  size_t count = 0;
  for (size_t p = out.find("HTTP/1.1 200"); p != std::string::npos;
       p = out.find("HTTP/1.1 200", p + 1)) {
    ++count;
  }
  EXPECT_EQ(count, 13u);
  EXPECT_GT(out.rfind("{\"slow\":true}"), out.rfind("{\"fast\":true}"));
}

TEST_F(FrontEnd, AHandlerSlowerThanTheHeaderTimeoutStillAnswersOnKeepAlive) {
  auto start = std::chrono::steady_clock::now();
  std::string out = Exchange("GET /slow HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_NE(out.find("{\"slow\":true}"), std::string::npos) << out;
  // Then the idle connection is closed by the server's idle timeout.
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

TEST_F(FrontEnd, MetricsCountRequestsByRoute) {
  Exchange("GET /fast HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  Exchange("GET /missing HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  std::string text = metrics_.Serialize();
  EXPECT_NE(text.find(R"(route="/fast",status="200"} 1)"), std::string::npos)
      << text;
  EXPECT_NE(text.find(R"(route="unmatched",status="404"} 1)"),
            std::string::npos);
}

TEST_F(FrontEnd, Expect100ContinueIsHonoured) {
  std::string out = Exchange(
      "GET /fast HTTP/1.1\r\nHost: x\r\nExpect: "
      "100-continue\r\nContent-Length: 2\r\n"
      "Connection: close\r\n\r\n{}");
  EXPECT_NE(out.find("HTTP/1.1 100 Continue"), std::string::npos) << out;
  EXPECT_NE(out.find("HTTP/1.1 200"), std::string::npos);
}

// The status line's reason and the problem's title are one name, RFC 9110's
// (Beast alone would say "Unprocessable Entity" and "Payload Too Large").
TEST_F(FrontEnd, TheStatusLineNamesTheStatusAsTheProblemTitleDoes) {
  std::string out =
      Exchange("GET /invalid HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(out.rfind("HTTP/1.1 422 Unprocessable Content\r\n", 0), 0u) << out;
  EXPECT_NE(out.find(R"("title":"Unprocessable Content")"), std::string::npos)
      << out;
  out = Exchange(
      "POST /fast HTTP/1.1\r\nHost: x\r\nContent-Length: 999999999999\r\n"
      "Connection: close\r\n\r\n");
  EXPECT_EQ(out.rfind("HTTP/1.1 413 Content Too Large\r\n", 0), 0u) << out;
  EXPECT_NE(out.find(R"("title":"Content Too Large")"), std::string::npos)
      << out;
  out = Exchange("GET /fast HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(out.rfind("HTTP/1.1 200 OK\r\n", 0), 0u) << out;
}

// A front end with a stored result: GET /stored answers with an ETag (as
// the artifact routes do) and counts how often its handler runs.
class CachingFrontEnd : public FrontEnd {
 protected:
  void SetUp() override {
    router_.Add("GET", "/stored", {.summary = "s", .responses = {{200, "ok"}}},
                [this](api::Request&) {
                  const int n = ++calls_;
                  api::Response r = api::Response::Bytes(
                      200, "image/png", "stored " + std::to_string(n));
                  r.With("ETag", "\"e" + std::to_string(n) + "\"")
                      .With("Cache-Control", "private, max-age=3600");
                  return r;
                });
    FrontEnd::SetUp();
  }

  // One request on the keep-alive connection `stream`; the answer's status
  // line, headers (in order) and body as text.
  static std::string Ask(boost::beast::tcp_stream& stream,
                         boost::beast::http::verb verb, const char* target,
                         const char* token = nullptr) {
    namespace http = boost::beast::http;
    http::request<http::empty_body> req(verb, target, 11);
    req.set(http::field::host, "x");
    if (token != nullptr)
      req.set(http::field::authorization, std::string("Bearer ") + token);
    return Send(stream, req);
  }
  // Ask's GET with If-None-Match: `etag`.
  static std::string AskIfNoneMatch(boost::beast::tcp_stream& stream,
                                    const char* target, const char* etag) {
    namespace http = boost::beast::http;
    http::request<http::empty_body> req(http::verb::get, target, 11);
    req.set(http::field::host, "x");
    req.set(http::field::if_none_match, etag);
    return Send(stream, req);
  }
  static std::string Send(
      boost::beast::tcp_stream& stream,
      const boost::beast::http::request<boost::beast::http::empty_body>& req) {
    namespace http = boost::beast::http;
    http::write(stream, req);
    boost::beast::flat_buffer buffer;
    http::response_parser<http::string_body> parser;
    parser.skip(req.method() == http::verb::head);
    http::read(stream, buffer, parser);
    const auto& res = parser.get();
    std::string text = std::to_string(res.result_int()) + " " +
                       std::string(res.reason()) + "\n";
    for (const auto& f : res) {
      text +=
          std::string(f.name_string()) + ": " + std::string(f.value()) + "\n";
    }
    return text + "\n" + res.body();
  }

  boost::beast::tcp_stream Connect() {
    boost::beast::tcp_stream stream(ioc_);
    stream.connect({boost::asio::ip::make_address("127.0.0.1"), port_});
    stream.expires_after(std::chrono::seconds(10));
    return stream;
  }

  // Expects the metrics to count `gets` GET and one HEAD 200 answers of
  // `route`, once they have counted the HEAD (a request is counted once its
  // answer is written, after the client may have read it; at most 5 s).
  void ExpectGetsAndAHeadCounted(const std::string& route, int gets) {
    const std::string head =
        R"(method="HEAD",route=")" + route + R"(",status="200"} 1)";
    const std::string get = R"(method="GET",route=")" + route +
                            R"(",status="200"} )" + std::to_string(gets);
    std::string metrics;
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::seconds(5);
    do {
      metrics = metrics_.Serialize();
      if (metrics.find(head) != std::string::npos &&
          metrics.find(get) != std::string::npos)
        break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    } while (std::chrono::steady_clock::now() < deadline);
    EXPECT_NE(metrics.find(get), std::string::npos) << metrics;
    EXPECT_NE(metrics.find(head), std::string::npos) << metrics;
  }

  boost::asio::io_context ioc_;
  std::atomic<int> calls_{0};
};

TEST_F(CachingFrontEnd, AStoredResultIsAnsweredAgainFromMemoryAsItWas) {
  auto stream = Connect();
  const std::string first =
      Ask(stream, boost::beast::http::verb::get, "/stored");
  EXPECT_EQ(first.rfind("200 OK\n", 0), 0u) << first;
  EXPECT_NE(first.find("ETag: \"e1\"\n"), std::string::npos) << first;
  EXPECT_NE(first.find("\n\nstored 1"), std::string::npos) << first;
  EXPECT_EQ(Ask(stream, boost::beast::http::verb::get, "/stored"), first);
  // HEAD: the same status line and headers, no body.
  EXPECT_EQ(Ask(stream, boost::beast::http::verb::head, "/stored"),
            first.substr(0, first.find("\n\n") + 2));
  EXPECT_EQ(calls_, 1);
  // A conditional request goes to the handler (which decides on 304).
  AskIfNoneMatch(stream, "/stored", "\"e1\"");
  EXPECT_EQ(calls_, 2);
  ExpectGetsAndAHeadCounted("/stored", 3);
}

TEST_F(CachingFrontEnd, ACommittedWriteSendsTheNextRequestToTheHandler) {
  auto stream = Connect();
  Ask(stream, boost::beast::http::verb::get, "/stored");
  Ask(stream, boost::beast::http::verb::get, "/stored");
  EXPECT_EQ(calls_, 1);
  storage::Database db(":memory:");
  db.Execute("CREATE TABLE t (x INTEGER)");  // a write outside a transaction
  EXPECT_NE(
      Ask(stream, boost::beast::http::verb::get, "/stored").find("stored 2"),
      std::string::npos);
  EXPECT_EQ(calls_, 2);
  {
    storage::Transaction tx(db);
    db.Execute("INSERT INTO t VALUES (1)");
    // Not committed yet: the answer stands.
    Ask(stream, boost::beast::http::verb::get, "/stored");
    EXPECT_EQ(calls_, 2);
    tx.Commit();
  }
  Ask(stream, boost::beast::http::verb::get, "/stored");
  EXPECT_EQ(calls_, 3);
  // Reads leave it.
  db.QueryInt64("SELECT count(*) FROM t");
  Ask(stream, boost::beast::http::verb::get, "/stored");
  EXPECT_EQ(calls_, 3);
}

class TokenCachingFrontEnd : public CachingFrontEnd {
 protected:
  void SetUp() override {
    config_.tokens = {"secret"};
    config_.auth_reads = true;
    CachingFrontEnd::SetUp();
  }
};

TEST_F(TokenCachingFrontEnd, AnAnswerInMemoryStillNeedsTheToken) {
  auto stream = Connect();
  EXPECT_EQ(Ask(stream, boost::beast::http::verb::get, "/stored", "secret")
                .rfind("200 OK", 0),
            0u);
  const std::string refused =
      Ask(stream, boost::beast::http::verb::get, "/stored");
  EXPECT_EQ(refused.rfind("401 Unauthorized", 0), 0u) << refused;
  EXPECT_EQ(Ask(stream, boost::beast::http::verb::get, "/stored", "wrong")
                .rfind("401", 0),
            0u);
  EXPECT_EQ(Ask(stream, boost::beast::http::verb::get, "/stored", "secret")
                .rfind("200 OK", 0),
            0u);
  EXPECT_EQ(calls_, 1);
}

// A /healthz route and the server's liveness probe, both failing while
// `down_` is set; they count their calls.
class LivenessFrontEnd : public CachingFrontEnd {
 protected:
  void SetUp() override {
    router_.Add("GET", "/healthz",
                {.summary = "s", .responses = {{200, "ok"}, {503, "down"}}},
                [this](api::Request&) {
                  ++calls_;
                  if (down_) return api::ProblemResponse(503, "database down");
                  return api::Response::Json(200, {{"status", "ok"}});
                });
    liveness_probe_ = [this] {
      ++probes_;
      if (down_) throw std::runtime_error("database down");
    };
    CachingFrontEnd::SetUp();
  }

  std::atomic<bool> down_{false};
  std::atomic<int> probes_{0};
};

TEST_F(LivenessFrontEnd, TheProbeAnswersWithTheRoutesFirstAnswerAsItWas) {
  auto stream = Connect();
  const std::string first =
      Ask(stream, boost::beast::http::verb::get, "/healthz");
  EXPECT_EQ(first.rfind("200 OK\n", 0), 0u) << first;
  EXPECT_NE(first.find("\n\n{\"status\":\"ok\"}"), std::string::npos) << first;
  EXPECT_EQ(calls_, 1);
  EXPECT_EQ(probes_, 0);
  // Then on the I/O thread: the probe runs, the route does not, and the
  // answer is the route's, byte for byte (HEAD: its head).
  EXPECT_EQ(Ask(stream, boost::beast::http::verb::get, "/healthz"), first);
  EXPECT_EQ(Ask(stream, boost::beast::http::verb::head, "/healthz"),
            first.substr(0, first.find("\n\n") + 2));
  EXPECT_EQ(calls_, 1);
  EXPECT_EQ(probes_, 2);
  ExpectGetsAndAHeadCounted("/healthz", 2);
}

TEST_F(LivenessFrontEnd, AFailingProbeLeavesTheAnswerToTheRoute) {
  auto stream = Connect();
  Ask(stream, boost::beast::http::verb::get, "/healthz");
  down_ = true;
  const std::string down =
      Ask(stream, boost::beast::http::verb::get, "/healthz");
  EXPECT_EQ(down.rfind("503 Service Unavailable\n", 0), 0u) << down;
  EXPECT_NE(down.find("database down"), std::string::npos) << down;
  EXPECT_EQ(calls_, 2);
  EXPECT_EQ(probes_, 1);
  // A 503 is not kept: back up, the probe answers again as the route first
  // did.
  down_ = false;
  EXPECT_EQ(Ask(stream, boost::beast::http::verb::get, "/healthz")
                .rfind("200 OK\n", 0),
            0u);
  EXPECT_EQ(calls_, 2);
  EXPECT_EQ(probes_, 2);
}

TEST_F(LivenessFrontEnd, AFirstAnswerThatFailedIsNotKept) {
  down_ = true;
  auto stream = Connect();
  EXPECT_EQ(
      Ask(stream, boost::beast::http::verb::get, "/healthz").rfind("503", 0),
      0u);
  down_ = false;
  Ask(stream, boost::beast::http::verb::get, "/healthz");
  EXPECT_EQ(calls_, 2);  // the route, until it has answered 200 once
  EXPECT_EQ(probes_, 0);
  Ask(stream, boost::beast::http::verb::get, "/healthz");
  EXPECT_EQ(calls_, 2);
  EXPECT_EQ(probes_, 1);
}

TEST_F(LivenessFrontEnd, OtherRequestsOfTheTargetGoToTheRoute) {
  auto stream = Connect();
  Ask(stream, boost::beast::http::verb::get, "/healthz");
  EXPECT_EQ(calls_, 1);
  // A query string, a conditional request, HTTP/1.0 and a closing
  // connection are the route's to answer.
  // The router's refusal: GET /healthz takes no parameter.
  const std::string refused =
      Ask(stream, boost::beast::http::verb::get, "/healthz?verbose=1");
  EXPECT_EQ(refused.rfind("422", 0), 0u) << refused;
  EXPECT_NE(refused.find("verbose"), std::string::npos) << refused;
  AskIfNoneMatch(stream, "/healthz", "\"x\"");
  EXPECT_EQ(calls_, 2);
  EXPECT_NE(Exchange("GET /healthz HTTP/1.0\r\nHost: x\r\n\r\n")
                .find("{\"status\":\"ok\"}"),
            std::string::npos);
  EXPECT_NE(Exchange("GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: "
                     "close\r\n\r\n")
                .find("Connection: close"),
            std::string::npos);
  EXPECT_EQ(calls_, 4);
  EXPECT_EQ(probes_, 0);
}

TEST(ReasonPhrase, IsTheProblemTitleOrElseBeastsPhrase) {
  for (int status : {400, 404, 409, 413, 415, 422, 503, 507}) {
    EXPECT_EQ(ReasonPhrase(status), api::StatusTitle(status)) << status;
  }
  EXPECT_EQ(ReasonPhrase(422), "Unprocessable Content");
  EXPECT_EQ(ReasonPhrase(200), "OK");
  EXPECT_EQ(ReasonPhrase(304), "Not Modified");
}

// After StopAccepting's future is ready, a new connection is refused while
// one opened before keeps being answered.
TEST_F(FrontEnd, StopAcceptingRefusesNewConnectionsAndServesOpenOnes) {
  boost::asio::io_context ioc;
  boost::asio::ip::tcp::socket open(ioc);
  open.connect({boost::asio::ip::make_address("127.0.0.1"), port_});
  const std::string request = "GET /fast HTTP/1.1\r\nHost: x\r\n\r\n";
  // Writes the request and reads until its answer's body is in (or the
  // connection ends).
  const auto ask = [&] {
    boost::asio::write(open, boost::asio::buffer(request));
    std::string in;
    char buf[4096];
    boost::beast::error_code ec;
    while (in.find("{\"fast\":true}") == std::string::npos && !ec) {
      in.append(buf, open.read_some(boost::asio::buffer(buf), ec));
    }
    return in;
  };
  // Answered once: the session is registered before the acceptor closes.
  ASSERT_NE(ask().find("HTTP/1.1 200"), std::string::npos);

  EXPECT_EQ(server_->StopAccepting().wait_for(std::chrono::seconds(10)),
            std::future_status::ready);
  boost::asio::ip::tcp::socket late(ioc);
  boost::beast::error_code ec;
  late.connect({boost::asio::ip::make_address("127.0.0.1"), port_}, ec);
  EXPECT_TRUE(ec) << "a connection was accepted after StopAccepting";

  EXPECT_NE(ask().find("HTTP/1.1 200"), std::string::npos);
}

// A connection that closes itself just as the server shuts down, 40 times:
// every session must be destroyed and unregistered. The race this guards
// (a session's close posted after the I/O threads had left run(), then the
// session released inside ~io_context after the session table was gone)
// crashed the pipelined test above about once in a hundred runs on a loaded
// machine; these rounds did not hit it against that code in 800 tries, so the
// fix rests on the core dump's stack and the member order (http_server.h).
TEST(HttpServerShutdown, RightAfterAConnectionClosesItselfIsClean) {
  api::Router router;
  AddTestRoutes(router, std::chrono::milliseconds(20));
  api::Metrics metrics;
  Config config;
  config.port = 0;
  config.max_pipelined = 4;
  config.header_timeout = std::chrono::milliseconds(10);
  const std::string request =
      "GET /slow HTTP/1.1\r\nHost: x\r\n\r\n"
      "GET /fast HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n";
  for (int round = 0; round < 40; ++round) {
    auto server = std::make_unique<HttpServer>(config, router, metrics);
    const unsigned short port = server->Listen().port();
    server->Start();
    const std::string out = Exchange(port, request);
    ASSERT_NE(out.find("{\"fast\":true}"), std::string::npos) << out;
    server->Shutdown();
    server.reset();
  }
  // Every session was destroyed, and unregistered itself.
  const std::string text = metrics.Serialize();
  EXPECT_NE(text.find("\nutcell_http_connections 0\n"), std::string::npos)
      << text;
}

// Keeps one keep-alive connection busy with requests, each written as soon
// as the first bytes of the last one's answer are in, until the server closes
// the connection (or `max_requests` are sent). Counts those reads in
// `answered`. Blocking socket calls have no Beast timeout, so the socket gets
// kernel send/receive timeouts of 10 s: a connection the server forgets to
// close ends the client instead of hanging the test.
void KeepRequesting(unsigned short port, int max_requests,
                    std::atomic<int>& answered) {
  boost::asio::io_context ioc;
  boost::asio::ip::tcp::socket s(ioc);
  boost::beast::error_code ec;
  s.connect({boost::asio::ip::make_address("127.0.0.1"), port}, ec);
  if (ec) return;  // the server closed its acceptor first
  const timeval limit{.tv_sec = 10, .tv_usec = 0};
  ::setsockopt(s.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &limit,
               sizeof limit);
  ::setsockopt(s.native_handle(), SOL_SOCKET, SO_SNDTIMEO, &limit,
               sizeof limit);
  const std::string request = "GET /fast HTTP/1.1\r\nHost: x\r\n\r\n";
  char buf[4096];
  for (int sent = 0; sent < max_requests; ++sent) {
    boost::asio::write(s, boost::asio::buffer(request), ec);
    if (ec) break;
    s.read_some(boost::asio::buffer(buf), ec);
    if (ec) break;
    ++answered;
  }
}

// Requests that arrive while the server shuts down, 25 rounds of three busy
// keep-alive clients. Two defects made Shutdown return after its 2 s wait
// with a connection still counted open, and this test failed on each of them
// in every run (5 of 5, the other one fixed): a write that completed just
// before a session's close armed its idle timer after the close had cancelled
// it (the timer then held the session for the idle timeout); and a request
// read just after Shutdown had joined the handler pool was posted to the
// stopped pool, whose queued handler held the session. Now every session is
// gone by the time Shutdown returns.
TEST(HttpServerShutdown, RequestsArrivingDuringShutdownLeaveNoSessionOpen) {
  api::Router router;
  AddTestRoutes(router, std::chrono::milliseconds(1));  // /fast is used
  Config config;
  config.port = 0;
  config.handler_threads = 1;
  constexpr int kClients = 3;
  for (int round = 0; round < 25; ++round) {
    api::Metrics metrics;
    auto server = std::make_unique<HttpServer>(config, router, metrics);
    const unsigned short port = server->Listen().port();
    server->Start();
    std::vector<std::thread> clients;
    std::array<std::atomic<int>, kClients> answered{};
    for (int c = 0; c < kClients; ++c) {
      clients.emplace_back(
          [&, c] { KeepRequesting(port, 20000, answered[c]); });
    }
    // Every client has had an answer (at most 10 s on a loaded machine),
    // then a few more milliseconds, varied by round, before the shutdown.
    const auto give_up =
        std::chrono::steady_clock::now() + std::chrono::seconds(10);
    const auto all_answered = [&] {
      for (const auto& a : answered)
        if (a.load() == 0) return false;
      return true;
    };
    while (!all_answered() && std::chrono::steady_clock::now() < give_up) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1 + round % 7));
    server->Shutdown();
    for (auto& t : clients) t.join();
    EXPECT_TRUE(all_answered()) << "round " << round;
    const std::string text = metrics.Serialize();
    ASSERT_NE(text.find("\nutcell_http_connections 0\n"), std::string::npos)
        << "round " << round << "\n"
        << text;
    server.reset();
  }
}

}  // namespace
}  // namespace utcell::server
