#pragma once
// Test support: the real utcell-server binary in a child process, and a small
// HTTP/1.1 client over loopback. Header-only so every integration test
// executable can use it.

#include <fcntl.h>
#include <signal.h>
#include <sys/select.h>
#include <sys/wait.h>
#include <unistd.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/raw_exchange.h"

namespace utcell::testing {

/// A fresh directory under the system temp dir, removed at destruction.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() /
            ("utcell-test-" + std::to_string(::getpid()) + "-" +
             std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// utcell-server started with --port 0 on 127.0.0.1; waits for its "listening
/// on" line.
class ServerProcess {
 public:
  ServerProcess(const std::filesystem::path& db,
                std::vector<std::string> extra = {}) {
    int out[2];
    if (pipe(out) != 0) throw std::runtime_error("pipe");
    log_ = db.string() + ".log";
    pid_ = fork();
    if (pid_ == 0) {
      dup2(out[1], STDOUT_FILENO);
      int err = ::open(log_.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (err >= 0) dup2(err, STDERR_FILENO);
      close(out[0]);
      std::vector<std::string> args = {
          UTCELL_SERVER_BINARY, "--bind", "127.0.0.1", "--port", "0", "--db",
          db.string()};
      args.insert(args.end(), extra.begin(), extra.end());
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    close(out[1]);
    // Read the first line, with a deadline (the server prints it once it
    // listens).
    std::string line;
    auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    char c;
    while (std::chrono::steady_clock::now() < deadline) {
      fd_set set;
      FD_ZERO(&set);
      FD_SET(out[0], &set);
      timeval tv{0, 100000};
      if (select(out[0] + 1, &set, nullptr, nullptr, &tv) <= 0) continue;
      if (read(out[0], &c, 1) != 1) break;
      if (c == '\n') break;
      line += c;
    }
    stdout_fd_ = out[0];
    const std::string prefix = "listening on http://127.0.0.1:";
    if (line.rfind(prefix, 0) != 0) {
      Kill();
      throw std::runtime_error("server did not start; first line: '" + line +
                               "'; log: " + Log());
    }
    port_ = static_cast<unsigned short>(std::stoi(line.substr(prefix.size())));
  }
  ~ServerProcess() {
    if (pid_ > 0) Kill();
    if (stdout_fd_ >= 0) close(stdout_fd_);
  }

  unsigned short port() const { return port_; }
  pid_t pid() const { return pid_; }

  /// SIGTERM and wait; returns the exit status (as from waitpid), -1 on
  /// timeout.
  int Terminate(std::chrono::seconds timeout = std::chrono::seconds(30)) {
    ::kill(pid_, SIGTERM);
    return Wait(timeout);
  }
  /// SIGKILL and reap.
  void Kill() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    Wait(std::chrono::seconds(10));
  }
  int Wait(std::chrono::seconds timeout) {
    auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      pid_t r = waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        pid_ = -1;
        return status;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return -1;
  }
  std::string Log() const {
    std::ifstream in(log_);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }

 private:
  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  unsigned short port_ = 0;
  std::string log_;
};

struct HttpResult {
  int status = 0;
  std::string body;
  std::map<std::string, std::string> headers;  // lower-case names
  nlohmann::json Json() const { return nlohmann::json::parse(body); }
  std::string Header(const std::string& name) const {
    auto it = headers.find(name);
    return it == headers.end() ? "" : it->second;
  }
};

/// A keep-alive HTTP/1.1 client on one loopback connection, with a per-call
/// deadline.
class HttpClient {
 public:
  explicit HttpClient(unsigned short port)
      : port_(port), stream_(std::make_unique<boost::beast::tcp_stream>(ioc_)) {
    Connect();
  }

  HttpResult Request(const std::string& method, const std::string& target,
                     const std::string& body = {},
                     const std::string& content_type = "application/json",
                     std::map<std::string, std::string> headers = {}) {
    namespace http = boost::beast::http;
    http::request<http::string_body> req;
    req.method_string(method);
    req.target(target);
    req.version(11);
    req.set(http::field::host, "127.0.0.1");
    if (!body.empty() || method == "POST") {
      req.set(http::field::content_type, content_type);
      req.body() = body;
      req.prepare_payload();
    }
    for (auto& [k, v] : headers) req.set(k, v);
    std::optional<http::response_parser<http::string_body>> parser;
    auto exchange = [&] {
      parser.emplace();
      parser->body_limit(1u << 30);
      stream_->expires_after(std::chrono::seconds(60));
      http::write(*stream_, req);
      http::read(*stream_, buffer_, *parser);
    };
    try {
      exchange();
    } catch (const boost::system::system_error&) {
      // The server may have closed an idle keep-alive connection (its header
      // timeout): like a browser, send the request once more on a new
      // connection.
      Reconnect();
      exchange();
    }
    auto res = parser->release();
    HttpResult out;
    out.status = static_cast<int>(res.result_int());
    out.body = std::move(res.body());
    for (auto& f : res) {
      std::string name(f.name_string());
      for (auto& ch : name) ch = static_cast<char>(std::tolower(ch));
      out.headers[name] = std::string(f.value());
    }
    if (!res.keep_alive()) Reconnect();
    return out;
  }
  HttpResult Get(const std::string& target) { return Request("GET", target); }
  HttpResult Post(const std::string& target, const nlohmann::json& body) {
    return Request("POST", target, body.dump());
  }
  /// Raw bytes on a new connection; returns what the server sent until it
  /// closed or the deadline passed.
  std::string Raw(const std::string& bytes, std::chrono::milliseconds deadline =
                                                std::chrono::seconds(10)) {
    return SendRaw(port_, bytes, deadline).response;
  }

 private:
  boost::asio::ip::tcp::endpoint Endpoint() const {
    return {boost::asio::ip::make_address("127.0.0.1"), port_};
  }
  void Connect() { stream_->connect(Endpoint()); }
  void Reconnect() {
    boost::beast::error_code ec;
    stream_->socket().close(ec);
    stream_ = std::make_unique<boost::beast::tcp_stream>(ioc_);
    buffer_.clear();
    Connect();
  }

  unsigned short port_;
  boost::asio::io_context ioc_;
  std::unique_ptr<boost::beast::tcp_stream> stream_;
  boost::beast::flat_buffer buffer_;
};

/// Polls GET /api/v1/jobs/{id} until `done(job)` or the deadline; returns the
/// last job.
template <typename Pred>
nlohmann::json WaitForJob(
    HttpClient& client, const std::string& id, Pred done,
    std::chrono::seconds deadline = std::chrono::seconds(60)) {
  auto end = std::chrono::steady_clock::now() + deadline;
  nlohmann::json job;
  while (std::chrono::steady_clock::now() < end) {
    job = client.Get("/api/v1/jobs/" + id).Json();
    if (done(job)) return job;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return job;
}

inline bool IsTerminal(const nlohmann::json& job) {
  std::string s = job.value("state", "");
  return s == "completed" || s == "failed" || s == "cancelled";
}

}  // namespace utcell::testing
