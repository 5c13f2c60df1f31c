#pragma once
// Metrics: counters, gauges and histograms rendered in the Prometheus text exposition format.
// Thread-safe; series are created on first use. Kept small on purpose: Debian 12 ships no
// Prometheus client library for C++, and the text format is a few lines.

#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace orbitlab::server {

using Labels = std::vector<std::pair<std::string, std::string>>;

// Buckets (s) for request latencies of both transports; the long tail covers streams (SSE,
// WatchJob), which are observed once, when they end.
inline const std::vector<double> kRequestLatencyBuckets = {
    0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 60, 600};

class Metrics {
 public:
  enum class Type { kCounter, kGauge, kHistogram };
  void describe(const std::string& name, Type type, const std::string& help);
  void increment(const std::string& name, const Labels& labels = {}, double by = 1.0);
  void set(const std::string& name, const Labels& labels, double value);
  // Histogram with the buckets given at describe_histogram (default: latency buckets).
  void observe(const std::string& name, const Labels& labels, double value);
  void describe_histogram(const std::string& name, const std::string& help,
                          std::vector<double> upper_bounds);
  // Called at render time to refresh gauges that are cheaper to read than to track.
  void on_render(std::function<void(Metrics&)> refresh);
  std::string render();

 private:
  struct Histogram {
    std::vector<double> counts;  // per bucket, cumulative at render
    double sum = 0;
    double count = 0;
  };
  struct Family {
    Type type = Type::kCounter;
    std::string help;
    std::vector<double> bounds;
    std::map<std::string, double> values;        // label text -> value
    std::map<std::string, Histogram> histograms;  // label text -> histogram
  };
  Family& family(const std::string& name, Type type);
  std::mutex mutex_;
  std::map<std::string, Family> families_;
  std::vector<std::function<void(Metrics&)>> refreshers_;
};

}  // namespace orbitlab::server
