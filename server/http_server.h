#pragma once

#include <atomic>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/thread_pool.hpp>
#include <cstdint>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <shared_mutex>
#include <string>
#include <string_view>
#include <thread>
#include <unordered_map>
#include <vector>

#include "api/metrics.h"
#include "api/router.h"
#include "server/config.h"

namespace utcell::server {

class Session;

/// A GET answer kept in memory, ready to be written as it is: the status line
/// and headers of the keep-alive HTTP/1.1 response (for GET and HEAD alike)
/// and its body. Valid while storage::CommittedWrites() is `generation`.
struct CachedResponse {
  std::string head;
  api::Response response;  ///< the answer itself (its body is what is sent)
  std::string route;       ///< the route's label, for the metrics
  std::uint64_t generation = 0;
};

/// The HTTP/1.1 front end: an Asio acceptor and sessions on `io_threads`
/// threads, request handlers on a separate pool of `handler_threads` (so a slow
/// engine call does not stall other connections' I/O). Per connection:
/// keep-alive, up to `max_pipelined` requests read ahead and answered in order,
/// a header limit (431), a body limit (413, decided from Content-Length before
/// the body is read, with 100-continue honoured), header/body/idle timeouts,
/// bearer-token checks, and streamed (SSE) responses.
class HttpServer {
 public:
  /// `liveness_probe`, when given, is GET /healthz's check (it throws when
  /// the database does not answer): with it, a plain keep-alive GET or HEAD
  /// of /healthz is answered on the I/O thread by running the check and
  /// writing the bytes of the first 200 answer the route gave, without
  /// building the request for the router or serialising the response again.
  HttpServer(const Config& config, const api::Router& router,
             api::Metrics& metrics, std::function<void()> liveness_probe = {});
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// Binds and listens; throws std::runtime_error naming the address on
  /// failure. Returns the bound endpoint (the real port when config.port is 0).
  boost::asio::ip::tcp::endpoint Listen();
  /// Starts the I/O threads; returns at once.
  void Start();
  /// Stops accepting new connections; open connections keep being served.
  /// The acceptor closes on its strand: the future is ready once it has.
  /// Without the I/O threads of Start it closes only when Shutdown stops the
  /// loop.
  std::future<void> StopAccepting();
  /// Closes every connection and joins all threads. Idempotent.
  void Shutdown();

  // Used by sessions.
  const Config& config() const { return config_; }
  const api::Router& router() const { return router_; }
  api::Metrics& metrics() { return metrics_; }
  /// Queues a request handler on the handler pool. False, and nothing
  /// queued, once Shutdown has closed the pool: a handler posted after the
  /// pool's threads have left would never run, and the session it holds
  /// would stay alive and registered until Shutdown gave up waiting on it.
  bool PostHandler(std::function<void()> handler);
  void Register(const std::shared_ptr<Session>& session);
  void Unregister(Session* session);
  bool shutting_down() const { return shutting_down_; }
  /// Checks a request's bearer token; true when it may proceed.
  bool Authorized(const api::Request& request) const;
  bool Authorized(std::string_view method, std::string_view path,
                  std::string_view authorization) const;

  /// The cached answer to GET `target`, or null when there is none or it is
  /// out of date (a write has committed since it was made).
  std::shared_ptr<const CachedResponse> FindCached(
      std::string_view target) const;
  /// Keeps `response` for GET `target` when it is small enough and the cache
  /// has room (what is out of date goes first).
  void StoreCached(std::string_view target,
                   std::shared_ptr<const CachedResponse> response);

  /// The liveness answer when GET /healthz may take the short path: the
  /// probe passed (run here, on the calling thread) and the route has
  /// answered 200 once before. Null otherwise: the request then goes to the
  /// route, which answers and reports a failure as it always has.
  std::shared_ptr<const CachedResponse> LivenessAnswer() const;
  /// Keeps the route's first 200 answer to GET /healthz for LivenessAnswer.
  void StoreLivenessAnswer(std::shared_ptr<const CachedResponse> answer);

 private:
  void DoAccept();

  Config config_;
  const api::Router& router_;
  /// The paths of the routes answered without a token under --auth-reads
  /// (RouteDoc::public_route: /healthz, the viewer's files, so that the page
  /// loads and asks for the token).
  std::set<std::string, std::less<>> public_paths_;
  api::Metrics& metrics_;
  std::function<void()> liveness_probe_;
  // Set once, by the first 200 answer of the route; read by every I/O thread.
  std::atomic<std::shared_ptr<const CachedResponse>> liveness_answer_;
  // What a Session's destructor touches (Unregister) is declared before iocs_,
  // so it outlives them: destroying an io_context destroys the handlers still
  // queued in it, and with them possibly the last reference to a session.
  std::mutex sessions_mutex_;
  std::set<std::weak_ptr<Session>, std::owner_less<std::weak_ptr<Session>>>
      sessions_;
  std::atomic<size_t> open_sessions_{0};
  std::atomic<bool> shutting_down_{false};
  bool shut_down_ = false;
  // One event loop per I/O thread, as nginx has one per worker: a connection
  // stays on the loop that accepted it (round robin), and no loop wakes
  // another one's thread.
  std::vector<std::unique_ptr<boost::asio::io_context>> iocs_;
  // Keeps the I/O threads in run() while nothing is pending (all connections
  // idle-closed, the acceptor closed by StopAccepting): otherwise run()
  // returns, and what Shutdown posts to close a session would never run.
  std::vector<
      boost::asio::executor_work_guard<boost::asio::io_context::executor_type>>
      work_;
  std::size_t next_loop_ = 0;  // the acceptor's strand only
  boost::asio::ip::tcp::acceptor acceptor_;
  boost::asio::thread_pool handler_pool_;
  // Shared by PostHandler, exclusive while Shutdown closes the pool: every
  // handler queued before the close is run by handler_pool_.join().
  std::shared_mutex handlers_mutex_;
  bool handlers_closed_ = false;
  std::vector<std::thread> threads_;
  // GET answers that carry an ETag (stored results), by request target. The
  // I/O threads answer from it without a hop to the handler pool.
  mutable std::shared_mutex cache_mutex_;
  struct TargetHash {
    using is_transparent = void;
    std::size_t operator()(std::string_view s) const {
      return std::hash<std::string_view>{}(s);
    }
  };
  std::unordered_map<std::string, std::shared_ptr<const CachedResponse>,
                     TargetHash, std::equal_to<>>
      cache_;
  std::size_t cache_bytes_ = 0;
};

/// Constant-time comparison of two byte strings (for tokens): the time does not
/// depend on where they differ.
bool ConstantTimeEquals(std::string_view a, std::string_view b);

/// The reason phrase of a response's status line: RFC 9110's name, the same
/// as the title of a problem with that status (api::StatusTitle, e.g. 422
/// "Unprocessable Content"); Beast's phrase for the statuses that table does
/// not name (200 "OK", 304 "Not Modified"). Never throws.
std::string_view ReasonPhrase(int status);

}  // namespace utcell::server
