#include "server/http_server.h"

#include <array>
#include <boost/asio/bind_executor.hpp>
#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <chrono>
#include <deque>
#include <future>
#include <iostream>
#include <map>
#include <optional>

#include "api/problem.h"
#include "storage/database.h"

namespace utcell::server {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = net::ip::tcp;

namespace {
// What the response cache holds at most: answers up to 4 MiB, 64 MiB in all.
constexpr std::size_t kMaxCachedBody = std::size_t{4} << 20;
constexpr std::size_t kMaxCacheBytes = std::size_t{64} << 20;
// The liveness probe's target, answered on the I/O thread.
constexpr std::string_view kLivenessTarget = "/healthz";
std::vector<std::unique_ptr<net::io_context>> MakeLoops(int count) {
  std::vector<std::unique_ptr<net::io_context>> loops;
  for (int i = 0; i < std::max(count, 1); ++i) {
    loops.push_back(std::make_unique<net::io_context>(1));
  }
  return loops;
}

std::vector<net::executor_work_guard<net::io_context::executor_type>>
WorkGuards(const std::vector<std::unique_ptr<net::io_context>>& loops) {
  std::vector<net::executor_work_guard<net::io_context::executor_type>> guards;
  for (const auto& loop : loops) guards.push_back(net::make_work_guard(*loop));
  return guards;
}
}  // namespace

bool ConstantTimeEquals(std::string_view a, std::string_view b) {
  // Compare over the longer length so the time depends only on the lengths.
  size_t n = std::max(a.size(), b.size());
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (size_t i = 0; i < n; ++i) {
    unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff |= x ^ y;
  }
  return diff == 0;
}

std::string_view ReasonPhrase(int status) {
  // Beast's table predates RFC 9110 (422 "Unprocessable Entity", 413
  // "Payload Too Large"); a problem's title uses RFC 9110's names, and the
  // status line must say the same thing.
  if (const std::string_view title = api::StatusTitle(status);
      title != "Error") {
    return title;
  }
  return http::obsolete_reason(static_cast<http::status>(status));
}

/// One connection. All its members are touched on its strand only; handler work
/// runs on the server's handler pool and posts its result back to the strand.
class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(tcp::socket&& socket, HttpServer& server)
      : stream_(std::move(socket)),
        server_(server),
        timer_(stream_.get_executor()) {}

  void Start() {
    net::dispatch(
        stream_.get_executor(),
        beast::bind_front_handler(&Session::DoRead, shared_from_this()));
  }

  /// Closes the connection from any thread.
  void Close() {
    net::post(stream_.get_executor(), [self = shared_from_this()] {
      self->closing_ = true;
      beast::error_code ec;
      self->timer_.cancel();
      self->stream_.socket().shutdown(tcp::socket::shutdown_both, ec);
      self->stream_.close();
    });
  }

  ~Session() { server_.Unregister(this); }

 private:
  struct Slot {
    bool ready = false;
    bool keep_alive = true;
    bool head = false;
    api::Response response;
    std::string method;
    std::string route = "unmatched";
    std::chrono::steady_clock::time_point started;
    /// Set when the answer comes from the server's cache, written as it is.
    std::shared_ptr<const CachedResponse> cached;
  };

  const Config& config() const { return server_.config(); }

  void DoRead() {
    if (closing_ || reading_) return;
    if (queue_.size() >= config().max_pipelined)
      return;  // resumed after a write
    reading_ = true;
    parser_.emplace();
    parser_->header_limit(
        static_cast<std::uint32_t>(config().max_header_bytes));
    parser_->body_limit(config().max_body_bytes);
    if (queue_.empty()) {
      stream_.expires_after(first_ ? config().header_timeout
                                   : config().idle_timeout);
    } else {
      // Read-ahead while responses are pending: a handler may run longer than
      // any read timeout, and a pending read's deadline cannot be moved later,
      // so it gets none now; ArmIdleTimer bounds it once the pending responses
      // are out.
      stream_.expires_never();
    }
    first_ = false;
    http::async_read_header(
        stream_, buffer_, *parser_,
        beast::bind_front_handler(&Session::OnHeader, shared_from_this()));
  }

  void OnHeader(beast::error_code ec, size_t) {
    timer_.cancel();
    if (ec) return OnReadError(ec);
    auto& header = parser_->get();
    if (auto length = parser_->content_length();
        length && *length > config().max_body_bytes) {
      reading_ = false;
      return Reject(413, "the request body of " + std::to_string(*length) +
                             " bytes exceeds the limit of " +
                             std::to_string(config().max_body_bytes) +
                             " bytes");
    }
    stream_.expires_after(config().body_timeout);
    auto expect = header[http::field::expect];
    if (beast::iequals(expect, "100-continue") && queue_.empty() && !writing_ &&
        !parser_->is_done()) {
      auto cont = std::make_shared<http::response<http::empty_body>>(
          http::status::continue_, header.version());
      writing_ = true;
      http::async_write(
          stream_, *cont,
          [self = shared_from_this(), cont](beast::error_code wec, size_t) {
            self->writing_ = false;
            if (wec) return self->OnReadError(wec);
            self->ReadBody();
          });
      return;
    }
    ReadBody();
  }

  void ReadBody() {
    http::async_read(
        stream_, buffer_, *parser_,
        beast::bind_front_handler(&Session::OnRead, shared_from_this()));
  }

  void OnReadError(beast::error_code ec) {
    reading_ = false;
    if (ec == http::error::end_of_stream || ec == net::error::eof ||
        ec == net::error::operation_aborted ||
        ec == net::error::connection_reset) {
      return CloseWhenDrained();
    }
    if (ec == beast::error::timeout) {
      // Nothing, or only part of a request, arrived in time. beast::tcp_stream
      // has already closed the socket, so there is no 408 to send: the
      // connection ends.
      return CloseWhenDrained();
    }
    if (ec == http::error::header_limit) {
      return Reject(431, "the request header exceeds " +
                             std::to_string(config().max_header_bytes) +
                             " bytes");
    }
    if (ec == http::error::body_limit) {
      return Reject(413, "the request body exceeds the limit of " +
                             std::to_string(config().max_body_bytes) +
                             " bytes");
    }
    if (ec == http::error::partial_message) return CloseWhenDrained();
    return Reject(400, "malformed HTTP request: " + ec.message());
  }

  /// Queues an error response and closes the connection after it.
  void Reject(int status, std::string detail) {
    auto slot = std::make_shared<Slot>();
    slot->ready = true;
    slot->keep_alive = false;
    slot->method = "-";
    slot->started = std::chrono::steady_clock::now();
    slot->response = api::ProblemResponse(status, std::move(detail));
    queue_.push_back(slot);
    closing_after_queue_ = true;
    DoWrite();
  }

  void OnRead(beast::error_code ec, size_t) {
    if (ec) return OnReadError(ec);
    reading_ = false;
    http::request<http::string_body> msg = parser_->release();
    auto slot = std::make_shared<Slot>();
    slot->started = std::chrono::steady_clock::now();
    slot->keep_alive = msg.keep_alive();
    slot->head = msg.method() == http::verb::head;
    slot->method = std::string(msg.method_string());

    if (ServeLiveness(msg, slot) || ServeFromCache(msg, slot)) {
      queue_.push_back(slot);
      DoWrite();
      return DoRead();
    }

    auto request = std::make_shared<api::Request>();
    request->method = slot->method;
    request->target = std::string(msg.target());
    for (const auto& field : msg) {
      request->headers.insert_or_assign(std::string(field.name_string()),
                                        std::string(field.value()));
    }
    request->body = std::move(msg.body());
    queue_.push_back(slot);

    bool target_ok =
        api::ParseTarget(request->target, request->path, request->query);
    auto self = shared_from_this();
    // The liveness probe (a trivial query on this thread's connection) is
    // answered here: it must not wait behind engine calls on the pool.
    if (target_ok && request->path == "/healthz" &&
        (slot->method == "GET" || slot->method == "HEAD")) {
      slot->response = Handle(*request, *slot);
      slot->ready = true;
      DoWrite();
    } else {
      const bool queued = server_.PostHandler([self, slot, request, target_ok] {
        api::Response response =
            target_ok ? self->Handle(*request, *slot)
                      : api::ProblemResponse(
                            400, "the request target is malformed: " +
                                     request->target);
        net::post(self->stream_.get_executor(),
                  [self, slot, response = std::move(response)]() mutable {
                    slot->response = std::move(response);
                    slot->ready = true;
                    self->DoWrite();
                  });
      });
      if (!queued) {
        // The server is shutting down and no handler will run any more: this
        // connection ends without an answer, as Shutdown's close would end
        // it. The queue stays as it is: a write in flight pops its own slot.
        return Shutdown();
      }
    }

    if (slot->keep_alive) {
      DoRead();
    } else {
      closing_after_queue_ = true;
    }
  }

  /// A GET or HEAD on a keep-alive HTTP/1.1 connection that stays open,
  /// without If-None-Match or a body: what an answer kept in memory may
  /// serve as it is.
  bool PlainKeepAliveRead(const http::request<http::string_body>& msg,
                          const Slot& slot) const {
    return msg.version() == 11 && slot.keep_alive && !closing_after_queue_ &&
           (msg.method() == http::verb::get ||
            msg.method() == http::verb::head) &&
           msg.count(http::field::if_none_match) == 0 && msg.body().empty();
  }

  /// GET or HEAD /healthz as a plain keep-alive read, authorised (the route
  /// is public) and its probe passed: the slot gets the route's answer as
  /// first given. A failing probe leaves the request to the route.
  bool ServeLiveness(const http::request<http::string_body>& msg,
                     const std::shared_ptr<Slot>& slot) {
    if (msg.target() != kLivenessTarget || !PlainKeepAliveRead(msg, *slot) ||
        !server_.Authorized(slot->method, kLivenessTarget,
                            msg[http::field::authorization]))
      return false;
    auto answer = server_.LivenessAnswer();
    if (!answer) return false;
    slot->route = answer->route;
    slot->response.status = answer->response.status;
    slot->cached = std::move(answer);
    slot->ready = true;
    return true;
  }

  /// A GET or HEAD whose answer the server has in memory, on a keep-alive
  /// HTTP/1.1 connection, without If-None-Match: the slot gets that answer.
  bool ServeFromCache(const http::request<http::string_body>& msg,
                      const std::shared_ptr<Slot>& slot) {
    if (!PlainKeepAliveRead(msg, *slot)) return false;
    auto cached = server_.FindCached(msg.target());
    if (!cached) return false;
    if (!server_.config().tokens.empty()) {
      std::string path;
      std::map<std::string, std::string> query;
      if (!api::ParseTarget(msg.target(), path, query) ||
          !server_.Authorized(slot->method, path,
                              msg[http::field::authorization])) {
        return false;
      }
    }
    slot->route = cached->route;
    slot->response.status = cached->response.status;
    slot->cached = std::move(cached);
    slot->ready = true;
    return true;
  }

  /// Authorisation and dispatch; a 200 GET answer with an ETag (a stored
  /// result) is kept for the next requests of the same target.
  api::Response Handle(api::Request& request, Slot& slot) {
    if (!server_.Authorized(request)) {
      api::Response response = api::ProblemResponse(
          401,
          "this request needs a valid 'Authorization: Bearer TOKEN' header",
          request.path);
      response.With("WWW-Authenticate", "Bearer realm=\"utcell\"");
      return response;
    }
    const std::uint64_t generation = storage::CommittedWrites();
    api::Response response = server_.router().Dispatch(request, &slot.route);
    if (request.method == "GET" && request.path == kLivenessTarget &&
        request.query.empty() && response.status == 200) {
      server_.StoreLivenessAnswer(std::make_shared<CachedResponse>(
          CachedResponse{.head = CachedHead(response),
                         .response = response,
                         .route = slot.route,
                         .generation = generation}));
    }
    if (request.method == "GET" && response.status == 200 && !response.stream &&
        !response.Header("ETag").empty() &&
        response.body.size() <= kMaxCachedBody) {
      auto cached = std::make_shared<CachedResponse>();
      cached->head = CachedHead(response);
      cached->response = response;
      cached->route = slot.route;
      cached->generation = generation;
      server_.StoreCached(request.target, std::move(cached));
    }
    return response;
  }

  /// The status line and headers MakeMessage gives `r` on a keep-alive
  /// HTTP/1.1 connection.
  static std::string CachedHead(const api::Response& r) {
    http::response<http::empty_body> res;
    res.version(11);
    res.result(static_cast<unsigned>(r.status));
    res.reason(ReasonPhrase(r.status));
    res.set(http::field::server, "utcell");
    res.set(http::field::content_type, r.content_type);
    for (const auto& [name, value] : r.headers) res.insert(name, value);
    res.keep_alive(true);
    res.content_length(r.body.size());
    std::string head;
    AppendHead(res, &head);
    return head;
  }

  /// Appends what Beast's serializer writes of `msg` before its body.
  template <typename Body>
  static void AppendHead(http::response<Body>& msg, std::string* out) {
    http::response_serializer<Body> sr(msg);
    sr.split(true);
    beast::error_code ec;
    while (!sr.is_header_done()) {
      sr.next(ec, [&](beast::error_code&, const auto& buffers) {
        for (const auto b : beast::buffers_range_ref(buffers)) {
          out->append(static_cast<const char*>(b.data()), b.size());
        }
        sr.consume(beast::buffer_bytes(buffers));
      });
    }
  }

  void ObserveMetrics(const Slot& slot) {
    server_.metrics().ObserveRequest(
        slot.method, slot.route, slot.response.status,
        std::chrono::steady_clock::now() - slot.started);
  }

  http::response<http::string_body> MakeMessage(Slot& slot) {
    const api::Response& r = slot.response;
    http::response<http::string_body> res;
    res.version(11);
    res.result(static_cast<unsigned>(r.status));
    res.reason(ReasonPhrase(r.status));
    res.set(http::field::server, "utcell");
    res.set(http::field::content_type, r.content_type);
    for (const auto& [name, value] : r.headers) res.insert(name, value);
    res.keep_alive(slot.keep_alive && !closing_after_queue_is_for(slot));
    if (slot.head) {
      res.content_length(r.body.size());
    } else {
      res.body() = std::move(slot.response.body);
      res.prepare_payload();
    }
    return res;
  }

  bool closing_after_queue_is_for(const Slot& slot) const {
    return closing_after_queue_ && queue_.size() == 1 &&
           queue_.front().get() == &slot;
  }

  void DoWrite() {
    if (writing_ || queue_.empty() || !queue_.front()->ready || closing_)
      return;
    writing_ = true;
    auto slot = queue_.front();
    if (slot->cached && closing_after_queue_is_for(*slot)) {
      // The connection closes after this answer (the client has gone quiet,
      // say): its head must say so, as MakeMessage's does.
      slot->response = slot->cached->response;
      slot->cached.reset();
    }
    if (slot->cached) {
      const CachedResponse& c = *slot->cached;
      const std::array<net::const_buffer, 2> buffers = {
          net::buffer(c.head),
          slot->head ? net::const_buffer() : net::buffer(c.response.body)};
      if (!reading_) stream_.expires_after(config().body_timeout);
      net::async_write(
          stream_, buffers,
          [self = shared_from_this(), slot](beast::error_code ec, size_t) {
            self->ObserveMetrics(*slot);
            self->OnWrite(ec, true);
          });
      return;
    }
    if (slot->response.stream && !slot->head) return StartStream(slot);
    // The head is serialised into a buffer the connection keeps, and goes out
    // with the body in one write.
    http::response<http::string_body> msg = MakeMessage(*slot);
    const bool keep_alive = msg.keep_alive();
    head_.clear();
    AppendHead(msg, &head_);
    slot->response.body = std::move(msg.body());
    const std::array<net::const_buffer, 2> buffers = {
        net::buffer(head_),
        slot->head ? net::const_buffer() : net::buffer(slot->response.body)};
    if (!reading_) stream_.expires_after(config().body_timeout);
    net::async_write(stream_, buffers,
                     [self = shared_from_this(), slot, keep_alive](
                         beast::error_code ec, size_t) {
                       self->ObserveMetrics(*slot);
                       self->OnWrite(ec, keep_alive);
                     });
  }

  void OnWrite(beast::error_code ec, bool keep_alive) {
    writing_ = false;
    queue_.pop_front();
    if (ec || !keep_alive) return Shutdown();
    if (queue_.empty() && closing_after_queue_) return Shutdown();
    if (queue_.empty() && reading_) ArmIdleTimer();
    DoWrite();
    DoRead();
  }

  /// Bounds a read-ahead that was started without a deadline: once nothing is
  /// pending, the connection must send its next request header within the idle
  /// timeout.
  void ArmIdleTimer() {
    // A write that completed just before Close ran still lands here: a timer
    // armed after Close's cancel would keep the session for the idle timeout.
    if (closing_) return;
    timer_.expires_after(config().idle_timeout);
    timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
      if (ec || !self->reading_ || !self->queue_.empty()) return;
      self->Shutdown();
    });
  }

  // --- streamed responses (Server-Sent Events): chunked, polled every 100 ms
  // -------
  void StartStream(std::shared_ptr<Slot> slot) {
    // A stream is the last response on its connection: nothing after it is
    // read.
    closing_after_queue_ = true;
    stream_res_.emplace();
    auto& res = *stream_res_;
    res.version(11);
    res.result(static_cast<unsigned>(slot->response.status));
    res.reason(ReasonPhrase(slot->response.status));
    res.set(http::field::server, "utcell");
    res.set(http::field::content_type, slot->response.content_type);
    res.set(http::field::cache_control, "no-cache");
    for (const auto& [name, value] : slot->response.headers)
      res.insert(name, value);
    res.keep_alive(false);
    res.chunked(true);
    stream_sr_.emplace(res);
    stream_slot_ = slot;
    stream_.expires_never();
    http::async_write_header(
        stream_, *stream_sr_,
        [self = shared_from_this()](beast::error_code ec, size_t) {
          if (ec) return self->EndStream(ec);
          self->ObserveMetrics(*self->stream_slot_);
          self->pending_ = std::move(self->stream_slot_->response.body);
          self->last_data_ = std::chrono::steady_clock::now();
          self->PumpStream();
        });
  }

  void PumpStream() {
    if (closing_ || server_.shutting_down()) return EndStream({});
    bool ended = false;
    if (pending_.empty()) {
      auto state = stream_slot_->response.stream->Poll(pending_);
      ended = state == api::StreamSource::State::kEnd;
    }
    auto now = std::chrono::steady_clock::now();
    if (pending_.empty() && !ended &&
        now - last_data_ >= config().sse_heartbeat) {
      pending_ = ": heartbeat\n\n";
    }
    if (!pending_.empty()) {
      last_data_ = now;
      auto data = std::make_shared<std::string>(std::move(pending_));
      pending_.clear();
      stream_.expires_after(config().body_timeout);
      net::async_write(stream_, http::make_chunk(net::buffer(*data)),
                       [self = shared_from_this(), data, ended](
                           beast::error_code ec, size_t) {
                         if (ec) return self->EndStream(ec);
                         if (ended) return self->FinishStream();
                         // More may be ready at once (a file streamed in
                         // pieces): poll again now; an idle poll waits.
                         self->PumpStream();
                       });
      return;
    }
    if (ended) return FinishStream();
    ScheduleStream();
  }

  void ScheduleStream() {
    timer_.expires_after(std::chrono::milliseconds(100));
    timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
      if (ec) return self->EndStream(ec);
      self->PumpStream();
    });
  }

  void FinishStream() {
    net::async_write(stream_, http::make_chunk_last(),
                     [self = shared_from_this()](beast::error_code ec, size_t) {
                       self->EndStream(ec);
                     });
  }

  void EndStream(beast::error_code) {
    writing_ = false;
    stream_slot_.reset();
    queue_.clear();
    Shutdown();
  }

  void CloseWhenDrained() {
    closing_after_queue_ = true;
    if (queue_.empty()) Shutdown();
  }

  void Shutdown() {
    if (closing_) return;
    closing_ = true;
    beast::error_code ec;
    timer_.cancel();
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    stream_.close();
  }

  beast::tcp_stream stream_;
  HttpServer& server_;
  net::steady_timer timer_;
  beast::flat_buffer buffer_;
  std::string head_;  // the head of the response being written
  std::optional<http::request_parser<http::string_body>> parser_;
  std::deque<std::shared_ptr<Slot>> queue_;
  bool reading_ = false;
  bool writing_ = false;
  bool closing_ = false;
  bool closing_after_queue_ = false;
  bool first_ = true;
  // Streaming state.
  std::optional<http::response<http::empty_body>> stream_res_;
  std::optional<http::response_serializer<http::empty_body>> stream_sr_;
  std::shared_ptr<Slot> stream_slot_;
  std::string pending_;
  std::chrono::steady_clock::time_point last_data_;
};

HttpServer::HttpServer(const Config& config, const api::Router& router,
                       api::Metrics& metrics,
                       std::function<void()> liveness_probe)
    : config_(config),
      router_(router),
      metrics_(metrics),
      liveness_probe_(std::move(liveness_probe)),
      iocs_(MakeLoops(config.io_threads)),
      work_(WorkGuards(iocs_)),
      acceptor_(net::make_strand(*iocs_.front())),
      handler_pool_(static_cast<size_t>(config.handler_threads)) {
  for (const api::Route& route : router.routes()) {
    if (route.doc.public_route &&
        route.pattern.find('{') == std::string::npos) {
      public_paths_.insert(route.pattern);
    }
  }
}

HttpServer::~HttpServer() { Shutdown(); }

tcp::endpoint HttpServer::Listen() {
  beast::error_code ec;
  std::string bind = config_.bind == "localhost" ? "127.0.0.1" : config_.bind;
  auto address = net::ip::make_address(bind, ec);
  if (ec)
    throw std::runtime_error("invalid --bind address '" + config_.bind + "'");
  tcp::endpoint endpoint(address, config_.port);
  acceptor_.open(endpoint.protocol(), ec);
  if (!ec) acceptor_.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) acceptor_.bind(endpoint, ec);
  if (!ec) acceptor_.listen(net::socket_base::max_listen_connections, ec);
  if (ec) {
    throw std::runtime_error("cannot listen on " + bind + ":" +
                             std::to_string(config_.port) + ": " +
                             ec.message());
  }
  return acceptor_.local_endpoint();
}

void HttpServer::Start() {
  DoAccept();
  for (const auto& ioc : iocs_) {
    threads_.emplace_back([ioc = ioc.get()] { ioc->run(); });
  }
}

void HttpServer::DoAccept() {
  net::io_context& loop = *iocs_[next_loop_];
  next_loop_ = (next_loop_ + 1) % iocs_.size();
  acceptor_.async_accept(loop, [this](beast::error_code ec,
                                      tcp::socket socket) {
    if (ec) {
      if (ec == net::error::operation_aborted || !acceptor_.is_open()) return;
      // Out of descriptors and the like: keep accepting.
      return DoAccept();
    }
    if (open_sessions_.load() >= config_.max_connections) {
      // Too many connections: answer 503 and close, without a session.
      auto res = std::make_shared<std::string>(
          "HTTP/1.1 503 Service Unavailable\r\nRetry-After: 1\r\nConnection: "
          "close\r\nContent-Length: 0\r\n\r\n");
      auto sock = std::make_shared<tcp::socket>(std::move(socket));
      net::async_write(*sock, net::buffer(*res),
                       [sock, res](beast::error_code, size_t) {
                         beast::error_code ignored;
                         sock->shutdown(tcp::socket::shutdown_both, ignored);
                       });
      return DoAccept();
    }
    auto session = std::make_shared<Session>(std::move(socket), *this);
    Register(session);
    session->Start();
    DoAccept();
  });
}

void HttpServer::Register(const std::shared_ptr<Session>& session) {
  std::lock_guard lock(sessions_mutex_);
  sessions_.insert(session);
  ++open_sessions_;
  metrics_.ConnectionOpened();
  // Accepted while Shutdown was collecting the sessions to close (it sets
  // the flag before it takes this lock): close this one too.
  if (shutting_down_) session->Close();
}

void HttpServer::Unregister(Session*) {
  --open_sessions_;
  metrics_.ConnectionClosed();
  std::lock_guard lock(sessions_mutex_);
  for (auto it = sessions_.begin(); it != sessions_.end();) {
    it = it->expired() ? sessions_.erase(it) : std::next(it);
  }
}

std::future<void> HttpServer::StopAccepting() {
  auto acceptor_closed = std::make_shared<std::promise<void>>();
  std::future<void> closed = acceptor_closed->get_future();
  net::post(acceptor_.get_executor(), [this, acceptor_closed] {
    beast::error_code ec;
    acceptor_.close(ec);
    acceptor_closed->set_value();
  });
  return closed;
}

void HttpServer::Shutdown() {
  if (shut_down_) return;
  shut_down_ = true;
  shutting_down_ = true;
  // Close the acceptor on its strand and wait until that has run: an accept
  // completed before it has then registered its session (and Register closed
  // it), so the wait for the sessions below cannot end before that session
  // exists and leave it open. Without I/O threads (Start not called) the
  // close runs when the loop is stopped below.
  std::future<void> closed = StopAccepting();
  if (!threads_.empty()) closed.wait_for(std::chrono::seconds(2));
  // Take the sessions out under the lock, close them outside it: the last
  // reference to a session may be ours, and its destructor takes the lock
  // (Unregister).
  std::vector<std::shared_ptr<Session>> open;
  {
    std::lock_guard lock(sessions_mutex_);
    for (const auto& weak : sessions_) {
      if (auto s = weak.lock()) open.push_back(std::move(s));
    }
  }
  for (const auto& s : open) s->Close();
  open.clear();
  {
    std::unique_lock lock(handlers_mutex_);
    handlers_closed_ = true;
  }
  handler_pool_.join();
  // Sessions close on their strands; give them a moment, then stop the loop.
  auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (open_sessions_.load() > 0 &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  work_.clear();
  for (const auto& ioc : iocs_) ioc->stop();
  for (auto& t : threads_) {
    if (t.joinable()) t.join();
  }
}

bool HttpServer::PostHandler(std::function<void()> handler) {
  std::shared_lock lock(handlers_mutex_);
  if (handlers_closed_) return false;
  net::post(handler_pool_, std::move(handler));
  return true;
}

std::shared_ptr<const CachedResponse> HttpServer::FindCached(
    std::string_view target) const {
  std::shared_ptr<const CachedResponse> found;
  {
    std::shared_lock lock(cache_mutex_);
    auto it = cache_.find(target);
    if (it == cache_.end()) return nullptr;
    found = it->second;
  }
  if (found->generation != storage::CommittedWrites()) return nullptr;
  return found;
}

void HttpServer::StoreCached(std::string_view target,
                             std::shared_ptr<const CachedResponse> response) {
  const std::size_t size =
      target.size() + response->head.size() + response->response.body.size();
  if (size > kMaxCachedBody + 64 * 1024) return;
  std::unique_lock lock(cache_mutex_);
  const std::uint64_t now = storage::CommittedWrites();
  if (response->generation != now) return;  // out of date already
  auto erase = [&](auto it) {
    cache_bytes_ -= it->first.size() + it->second->head.size() +
                    it->second->response.body.size();
    return cache_.erase(it);
  };
  if (auto it = cache_.find(target); it != cache_.end()) erase(it);
  if (cache_bytes_ + size > kMaxCacheBytes) {
    for (auto it = cache_.begin(); it != cache_.end();) {
      it = it->second->generation != now ? erase(it) : std::next(it);
    }
  }
  if (cache_bytes_ + size > kMaxCacheBytes) {
    cache_.clear();
    cache_bytes_ = 0;
  }
  cache_bytes_ += size;
  cache_.emplace(std::string(target), std::move(response));
}

std::shared_ptr<const CachedResponse> HttpServer::LivenessAnswer() const {
  if (!liveness_probe_) return nullptr;
  std::shared_ptr<const CachedResponse> answer =
      liveness_answer_.load(std::memory_order_acquire);
  if (!answer) return nullptr;
  try {
    liveness_probe_();
  } catch (...) {
    return nullptr;  // the route runs the probe again and answers the failure
  }
  return answer;
}

void HttpServer::StoreLivenessAnswer(
    std::shared_ptr<const CachedResponse> answer) {
  if (!liveness_probe_ || liveness_answer_.load(std::memory_order_acquire))
    return;
  liveness_answer_.store(std::move(answer), std::memory_order_release);
}

bool HttpServer::Authorized(const api::Request& request) const {
  return Authorized(request.method, request.path,
                    request.Header("Authorization"));
}

bool HttpServer::Authorized(std::string_view method, std::string_view path,
                            std::string_view auth) const {
  if (config_.tokens.empty()) return true;
  bool read = method == "GET" || method == "HEAD";
  if (read && (!config_.auth_reads ||
               public_paths_.find(path) != public_paths_.end())) {
    return true;
  }
  constexpr std::string_view kBearer = "Bearer ";
  if (auth.size() <= kBearer.size() ||
      !beast::iequals(auth.substr(0, kBearer.size()), kBearer)) {
    return false;
  }
  std::string_view token = auth.substr(kBearer.size());
  bool ok = false;
  for (const auto& t : config_.tokens) ok |= ConstantTimeEquals(token, t);
  return ok;
}

}  // namespace utcell::server
