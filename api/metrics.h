#pragma once

#include <prometheus/counter.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <chrono>
#include <memory>
#include <string>

namespace utcell::api {

/// The server's Prometheus metrics: request counters and latency histograms by
/// route, job counters, and gauges the queue updates. Thread-safe
/// (prometheus-cpp's families are). Serialize() renders the text exposition
/// format for GET /metrics.
class Metrics {
 public:
  Metrics();

  /// Counts one request on `route` (the pattern, "unmatched" for 404s) with its
  /// status and latency.
  void ObserveRequest(const std::string& method, const std::string& route,
                      int status, std::chrono::duration<double> latency);
  void JobFinished(const std::string& mode, const std::string& state);
  void SetQueueDepth(double queued, double running);
  void ConnectionOpened();
  void ConnectionClosed();

  std::string Serialize() const;

 private:
  std::shared_ptr<prometheus::Registry> registry_;
  prometheus::Family<prometheus::Counter>& requests_;
  prometheus::Family<prometheus::Histogram>& latency_;
  prometheus::Family<prometheus::Counter>& jobs_;
  prometheus::Gauge& queued_;
  prometheus::Gauge& running_;
  prometheus::Gauge& connections_;
};

}  // namespace utcell::api
