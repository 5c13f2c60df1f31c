#include "engine/scenario/attitude_analysis.h"

#include <algorithm>
#include <map>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace orbitlab::scenario {
namespace {

using ::testing::Contains;
using ::testing::Field;

struct NullSink : SampleSink {
  std::size_t columns = 99, samples = 0;
  void on_columns(const std::vector<ColumnInfo>& c) override { columns = c.size(); }
  void on_sample(double, std::span<const double>) override { ++samples; }
};
struct Progress : RunControl {
  double last = 0;
  bool stop_requested() const override { return false; }
  void on_progress(double f) override { last = f; }
};

double metric(const RunOutcome& out, const std::string& name) {
  for (const auto& m : out.summary)
    if (m.name == name) return m.value;
  throw std::out_of_range(name);
}

// Defaults are S0's: law 17 gives its section-5 design (stability degree 3.25e-4 1/s with
// omega_0 of the 425 km orbit), the Jacobian matches the closed form, and no samples are produced.
TEST(AttitudeAnalysis, Law17DefaultsReproduceSection5) {
  AttitudeAnalysisInput in;
  in.law = attitude::ControlLaw::kLaw17;
  NullSink sink;
  Progress progress;
  const RunOutcome out = run_attitude_analysis(in, sink, progress);
  EXPECT_NEAR(metric(out, "triple_root_alpha"), 9.73e-4, 0.005e-4);
  EXPECT_NEAR(metric(out, "stability_degree"), 3.25e-4, 0.005e-4);
  EXPECT_LT(metric(out, "jacobian_vs_closed_form_q2"), 1e-6);
  EXPECT_LT(metric(out, "subsystem_coupling"), 1e-12);
  EXPECT_EQ(sink.columns, 0u);
  EXPECT_EQ(sink.samples, 0u);
  EXPECT_DOUBLE_EQ(progress.last, 1.0);
}

// The gains by axis and the roots by number are series (the dashboard's tables); the search's
// verdict is a flag.
TEST(AttitudeAnalysis, GainsAndRootsAreSeriesAndConvergenceAFlag) {
  AttitudeAnalysisInput in;
  in.law = attitude::ControlLaw::kLaw19;
  in.k_omega = {300, 300, 700};
  in.k_h = {-0.1, 0.05, -0.05};
  in.k_a = {0.055, 0.1, 0.9};
  NullSink sink;
  Progress progress;
  const RunOutcome out = run_attitude_analysis(in, sink, progress);
  std::map<std::string, std::vector<int>> series;
  for (const auto& m : out.summary) {
    if (m.index) series[m.series].push_back(*m.index);
  }
  for (const char* gain : {"k_omega", "k_h", "k_a"}) EXPECT_EQ(series[gain], (std::vector<int>{1, 2, 3})) << gain;
  ASSERT_FALSE(series["q1_root_re"].empty());
  EXPECT_EQ(series["q1_root_re"], series["q1_root_im"]);
  EXPECT_EQ(series["q1_root_re"].front(), 1);
  EXPECT_EQ(series["q2_root_re"], series["q2_root_im"]);

  AttitudeAnalysisInput search;
  search.analysis = AttitudeAnalysisInput::Analysis::kPassiveSearch;
  search.orbit = OrbitScenarioInput{};
  search.orbit->perigee_altitude_km = 425;
  search.orbit->apogee_altitude_km = 425;
  const RunOutcome found = run_attitude_analysis(search, sink, progress);
  const auto converged = std::find_if(found.summary.begin(), found.summary.end(), [](const SummaryMetric& m) { return m.name == "converged"; });
  ASSERT_NE(converged, found.summary.end());
  EXPECT_EQ(converged->kind, SummaryMetric::Kind::kFlag);
  const auto history = std::count_if(found.summary.begin(), found.summary.end(), [](const SummaryMetric& m) { return m.series == "phi_iteration"; });
  EXPECT_GT(history, 0);
}

TEST(AttitudeAnalysis, KeepGivenGainsSkipsTheSynthesis) {
  AttitudeAnalysisInput in;
  in.law = attitude::ControlLaw::kLaw19;
  in.k_omega = {300, 300, 700};
  in.k_h = {-0.1, 0.05, -0.05};
  in.k_a = {0.055, 0.1, 0.9};
  in.keep_given_gains = true;
  NullSink sink;
  Progress progress;
  const RunOutcome out = run_attitude_analysis(in, sink, progress);
  EXPECT_DOUBLE_EQ(metric(out, "k_omega3"), 700);
  EXPECT_GT(metric(out, "stability_degree"), 0);  // still stable, no longer a triple root
}

TEST(AttitudeAnalysis, RejectsBadInputWithPaths) {
  const auto path_is = [](const std::string& p) { return Field(&FieldError::path, p); };
  AttitudeAnalysisInput in;
  EXPECT_THAT(validate_attitude_analysis(in), Contains(path_is("attitude_analysis.law")));
  in.law = attitude::ControlLaw::kLaw17;
  in.inertia_kg_m2 = {10900, 11100, 2600};  // I1 > I3: (7) is not the stable equilibrium
  EXPECT_THAT(validate_attitude_analysis(in), Contains(path_is("attitude_analysis.inertia_kg_m2")));
  in.inertia_kg_m2 = {1, 1, 5};  // not a rigid body
  EXPECT_THAT(validate_attitude_analysis(in), Contains(path_is("attitude_analysis.inertia_kg_m2")));
  in.inertia_kg_m2.clear();
  in.k_h = {1, 2};
  EXPECT_THAT(validate_attitude_analysis(in), Contains(path_is("attitude_analysis.k_h")));
  in.k_h.clear();
  in.alpha = 1e-3;  // law 17's alpha is not free
  EXPECT_THAT(validate_attitude_analysis(in), Contains(path_is("attitude_analysis.alpha")));
  in.alpha.reset();
  in.orbit_rate_rad_s = -1;
  EXPECT_THAT(validate_attitude_analysis(in), Contains(path_is("attitude_analysis.orbit_rate_rad_s")));

  AttitudeAnalysisInput search;
  search.analysis = AttitudeAnalysisInput::Analysis::kPassiveSearch;
  EXPECT_THAT(validate_attitude_analysis(search), Contains(path_is("attitude_analysis.orbit")));
  search.orbit = OrbitScenarioInput{};
  search.orbit->perigee_altitude_km = 400;  // apogee missing
  EXPECT_THAT(validate_attitude_analysis(search), Contains(path_is("attitude_analysis.orbit.apogee_altitude_km")));
  search.orbit->apogee_altitude_km = 450;
  AttitudeAnalysisInput averaging = search;
  averaging.analysis = AttitudeAnalysisInput::Analysis::kA0Averaging;
  averaging.search_partials = attitude::PassiveSearchSettings::Partials::kExact;
  EXPECT_THAT(validate_attitude_analysis(averaging), Contains(path_is("attitude_analysis.search_partials")));
  search.averaging_span_s = 10;
  EXPECT_THAT(validate_attitude_analysis(search), Contains(path_is("attitude_analysis.averaging_span_s")));
}

}  // namespace
}  // namespace orbitlab::scenario
