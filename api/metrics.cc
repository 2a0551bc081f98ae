#include "api/metrics.h"

#include <prometheus/text_serializer.h>

namespace utcell::api {

Metrics::Metrics()
    : registry_(std::make_shared<prometheus::Registry>()),
      requests_(prometheus::BuildCounter()
                    .Name("utcell_http_requests_total")
                    .Help("HTTP requests by method, route pattern and status")
                    .Register(*registry_)),
      latency_(
          prometheus::BuildHistogram()
              .Name("utcell_http_request_duration_seconds")
              .Help("Time from a complete request to its response, by route")
              .Register(*registry_)),
      jobs_(prometheus::BuildCounter()
                .Name("utcell_jobs_finished_total")
                .Help("Jobs that reached a terminal state, by mode and state")
                .Register(*registry_)),
      queued_(prometheus::BuildGauge()
                  .Name("utcell_jobs_queued")
                  .Help("Jobs waiting in the queue")
                  .Register(*registry_)
                  .Add({})),
      running_(prometheus::BuildGauge()
                   .Name("utcell_jobs_running")
                   .Help("Jobs being worked on")
                   .Register(*registry_)
                   .Add({})),
      connections_(prometheus::BuildGauge()
                       .Name("utcell_http_connections")
                       .Help("Open HTTP connections")
                       .Register(*registry_)
                       .Add({})) {}

void Metrics::ObserveRequest(const std::string& method,
                             const std::string& route, int status,
                             std::chrono::duration<double> latency) {
  requests_
      .Add({{"method", method},
            {"route", route},
            {"status", std::to_string(status)}})
      .Increment();
  // Buckets from 50 µs to 10 s: a cached image is served in well under a
  // millisecond, a synchronous engine call may take seconds.
  static const prometheus::Histogram::BucketBoundaries kBuckets = {
      0.00005, 0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01,
      0.025,   0.05,   0.1,     0.25,   0.5,   1.0,    2.5,   10.0};
  latency_.Add({{"route", route}}, kBuckets).Observe(latency.count());
}

void Metrics::JobFinished(const std::string& mode, const std::string& state) {
  jobs_.Add({{"mode", mode}, {"state", state}}).Increment();
}

void Metrics::SetQueueDepth(double queued, double running) {
  queued_.Set(queued);
  running_.Set(running);
}

void Metrics::ConnectionOpened() { connections_.Increment(); }
void Metrics::ConnectionClosed() { connections_.Decrement(); }

std::string Metrics::Serialize() const {
  prometheus::TextSerializer serializer;
  return serializer.Serialize(registry_->Collect());
}

}  // namespace utcell::api
