#include "server/util/metrics.h"

#include <gtest/gtest.h>

namespace orbitlab::server {
namespace {

TEST(Metrics, RendersCountersGaugesAndCumulativeHistograms) {
  Metrics m;
  m.describe("requests_total", Metrics::Type::kCounter, "Requests.");
  m.increment("requests_total", {{"route", "/v1/jobs"}, {"code", "201"}});
  m.increment("requests_total", {{"route", "/v1/jobs"}, {"code", "201"}});
  m.describe_histogram("latency_seconds", "Latency.", {0.1, 1});
  m.observe("latency_seconds", {}, 0.05);
  m.observe("latency_seconds", {}, 0.5);
  m.observe("latency_seconds", {}, 5);
  int refreshed = 0;
  m.on_render([&](Metrics& self) { self.set("depth", {}, ++refreshed); });
  const std::string text = m.render();
  EXPECT_NE(text.find("# TYPE requests_total counter"), std::string::npos);
  EXPECT_NE(text.find(R"(requests_total{route="/v1/jobs",code="201"} 2)"), std::string::npos) << text;
  EXPECT_NE(text.find(R"(latency_seconds_bucket{le="0.1"} 1)"), std::string::npos) << text;
  EXPECT_NE(text.find(R"(latency_seconds_bucket{le="1"} 2)"), std::string::npos) << text;
  EXPECT_NE(text.find(R"(latency_seconds_bucket{le="+Inf"} 3)"), std::string::npos) << text;
  EXPECT_NE(text.find("latency_seconds_count 3"), std::string::npos) << text;
  EXPECT_NE(text.find("depth 1"), std::string::npos) << text;
}

}  // namespace
}  // namespace orbitlab::server
