#pragma once

#include <boost/asio/ip/tcp.hpp>
#include <memory>
#include <string>

#include "api/context.h"
#include "api/job_events.h"
#include "api/metrics.h"
#include "api/router.h"
#include "server/config.h"
#include "server/database_provider.h"
#include "server/http_server.h"
#include "server/job_runner.h"

namespace utcell::server {

/// The whole server, wired: database, job runner and its pipelines, API
/// context, router and HTTP front end. main() and the in-process tests use it
/// the same way.
class App {
 public:
  /// Opens (and migrates) the database and recovers interrupted jobs. Throws
  /// storage::Error or std::runtime_error with a message for the operator.
  explicit App(const Config& config);
  ~App();

  /// Listens and starts the workers and I/O threads; returns the bound
  /// endpoint.
  boost::asio::ip::tcp::endpoint Start();
  /// Graceful stop: no new connections, running jobs checkpoint, connections
  /// close.
  void Stop();

  const std::string& recovery_summary() const { return recovery_summary_; }
  api::ApiContext& context() { return context_; }
  const api::Router& router() const { return *router_; }

 private:
  Config config_;
  api::Metrics metrics_;
  api::JobEvents events_;
  DatabaseProvider databases_;
  JobRunner runner_;
  api::ApiContext context_;
  std::unique_ptr<api::Router> router_;
  std::unique_ptr<HttpServer> http_;
  std::string recovery_summary_;
  bool stopped_ = false;
};

/// "http://127.0.0.1:8080" or "http://[::1]:8080".
std::string EndpointUrl(const boost::asio::ip::tcp::endpoint& endpoint);

}  // namespace utcell::server
