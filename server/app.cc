#include "server/app.h"

#include <filesystem>

#include "api/meta_routes.h"
#include "api/routes.h"
#include "server/jobs/job_modes.h"

namespace utcell::server {

namespace {
std::string PrepareDatabasePath(const std::string& path) {
  // The default lives under ./var/, which a fresh checkout does not have yet.
  std::filesystem::path p(path);
  if (path != ":memory:" && p.has_parent_path()) {
    std::error_code ec;
    std::filesystem::create_directories(p.parent_path(), ec);
    if (ec) {
      throw std::runtime_error("cannot create the directory of --db " + path +
                               ": " + ec.message());
    }
  }
  return path;
}
}  // namespace

App::App(const Config& config)
    : config_(config),
      databases_(PrepareDatabasePath(config.db_path),
                 {.max_db_bytes = config.max_db_bytes}),
      runner_(databases_, events_, metrics_, config.workers) {
  context_.limits.max_body_bytes = config.max_body_bytes;
  context_.limits.max_queued_jobs = config.max_queued_jobs;
  context_.limits.max_db_bytes = config.max_db_bytes;
  context_.limits.max_job_memory_bytes = config.max_job_memory_bytes;
  context_.metrics = &metrics_;
  context_.events = &events_;
  context_.database = [this]() -> storage::Database& {
    return databases_.ThisThread();
  };
  context_.wake_workers = [this] { runner_.Wake(); };
  context_.sse_heartbeat = config.sse_heartbeat;
  context_.diagnostics = config.diagnostics;

  // Each mode once: its decoder and estimate for POST /jobs, its pipeline
  // for the runner.
  for (jobs::JobMode& mode :
       jobs::BuiltInJobModes({.compression = storage::ParseSampleCompression(
                                  config.scan_compression),
       .max_db_bytes = config.max_db_bytes})) {
    context_.job_modes[mode.name] = mode.submission;
    runner_.Register(mode.name, std::move(mode.pipeline),
                     mode.submission.resumable);
  }

  router_ = api::BuildRouter(context_);
  recovery_summary_ = runner_.Recover();
}

App::~App() { Stop(); }

boost::asio::ip::tcp::endpoint App::Start() {
  http_ = std::make_unique<HttpServer>(
      config_, *router_, metrics_, [this] { api::ProbeLiveness(context_); });
  auto endpoint = http_->Listen();
  runner_.Start();
  http_->Start();
  return endpoint;
}

void App::Stop() {
  if (stopped_) return;
  stopped_ = true;
  if (http_) http_->StopAccepting();
  runner_.Stop();
  if (http_) http_->Shutdown();
}

std::string EndpointUrl(const boost::asio::ip::tcp::endpoint& endpoint) {
  auto address = endpoint.address();
  std::string host =
      address.is_v6() ? "[" + address.to_string() + "]" : address.to_string();
  return "http://" + host + ":" + std::to_string(endpoint.port());
}

}  // namespace utcell::server
