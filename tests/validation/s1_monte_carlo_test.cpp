// Validation of seed 001 (Shcherbakov), section 2.4: Monte Carlo of passive flight with errors
// in the inspector's initial conditions, and the separate sensitivities of figs 2.17-2.19.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "engine/core/constants.h"
#include "engine/relative/monte_carlo.h"
#include "engine/scenario/inspection_scenario.h"
#include "tests/support/seed001_orbits.h"

namespace orbitlab::relative {
namespace {

using Eigen::Vector3d;
constexpr double kDay = 86400;

const orbit::ForceModel& j2() {
  static const orbit::ForceModel forces{orbit::ForceModelSettings{}};
  return forces;
}

TargetOrbit at_critical_argument() {
  TargetOrbit o = testing::s1_circular_500km(0);
  o.arg_latitude_rad = critical_arguments_of_latitude(o.inclination_rad)[0];
  return o;
}

RelativeState nominal(const TargetOrbit& o, double x0) {
  const Vector3d rho(x0, 0, 0);
  return {rho, energy_matched_velocity(target_polar(o, j2().mu()), rho, 0, j2().mu())};
}

double t_star_days(const TrialOffset& offset, double cap_days = 70) {
  const TargetOrbit o = at_critical_argument();
  return run_trial(j2(), o, nominal(o, 5000), offset, {}, cap_days * kDay).t_star_s / kDay;
}

// Section 2.4 (figs 2.17-2.19): t* is far more sensitive to errors in x0 and y0' than to errors
// in theta_0. At theta_0*_1 with rho0 = (5 km, 0, 0): 10 m in x0 leaves t* = 0.085 days,
// 0.033 m/s in y0' 0.059 days, while 0.5 deg in theta_0 leaves 14.7 days (nominal: > 70).
TEST(S1Section24, SensitivityToPositionAndVelocityErrorsFarExceedsThatToTheta0) {
  TrialOffset dx, dy_dot, dtheta;
  dx.state[0] = 10;
  dy_dot.state[4] = 0.033;
  dtheta.theta0_rad = 0.5 * constants::kDegToRad;
  const double by_x = t_star_days(dx), by_y_dot = t_star_days(dy_dot), by_theta = t_star_days(dtheta);
  RecordProperty("t_star_days", std::to_string(by_x) + " " + std::to_string(by_y_dot) + " " + std::to_string(by_theta));
  EXPECT_GT(by_theta, 20 * by_x);
  EXPECT_GT(by_theta, 20 * by_y_dot);
  EXPECT_GE(t_star_days({}), 70.0);
}

struct Sink : scenario::SampleSink {
  std::vector<std::vector<double>> rows;
  void on_columns(const std::vector<scenario::ColumnInfo>&) override {}
  void on_sample(double, std::span<const double> v) override { rows.emplace_back(v.begin(), v.end()); }
};
struct NoStop : scenario::RunControl {
  bool stop_requested() const override { return false; }
  void on_progress(double) override {}
};

using In = scenario::InspectionScenarioInput;

In mc(double x0_m, int runs, std::uint64_t seed, In::Flight::Integrator integrator = In::Flight::Integrator::kRk4) {
  In in;
  in.flight.integrator = integrator;
  in.target.critical_argument = 1;
  in.start.position_m = {x0_m, 0, 0};
  in.seed = seed;
  In::MonteCarlo::Cycle position;
  position.sigma_position_m = {10, 10, 0};
  auto& monte_carlo = in.mode.emplace<In::MonteCarlo>();
  monte_carlo.cycles = {position};
  monte_carlo.runs = runs;
  return in;
}

std::vector<std::vector<double>> trials(const scenario::InspectionScenarioInput& in) {
  Sink sink;
  NoStop control;
  scenario::run_inspection_scenario(in, {30 * kDay, 0}, sink, control);
  return sink.rows;
}

double median_t_star(const std::vector<std::vector<double>>& rows) {
  std::vector<double> t;
  for (const auto& r : rows) t.push_back(r[0]);
  return statistics(t, std::vector<bool>(t.size(), true)).p50;
}

// Reproducible from the job's seed: the same seed gives the same trials, a trial does not depend
// on how many are run, another seed gives other trials.
TEST(S1Section24, MonteCarloIsReproducibleFromItsSeed) {
  const auto a = trials(mc(100, 40, 11));
  EXPECT_EQ(trials(mc(100, 40, 11)), a);
  const auto longer = trials(mc(100, 80, 11));
  EXPECT_EQ(std::vector<std::vector<double>>(longer.begin(), longer.begin() + 40), a);
  EXPECT_NE(trials(mc(100, 40, 12)), a);
}

// Figs 2.20-2.25: the a = 0.2 km ellipse (x0 = 100 m) is far more sensitive to the same 10 m
// position errors than the a = 10 km one; and the statistics converge: the median of 4000
// trials lies within 3 of its standard errors of the median of 1000 (estimated from the
// quartiles). Measured medians: 0.0048 and 0.139 days; 95 % of t* below 0.04 and 1.3 days (the
// thesis: 95 % within one day).
TEST(S1Section24, SmallEllipsesAreMoreSensitiveAndTheStatisticsConverge) {
  const auto small = trials(mc(100, 1000, 5));
  const auto large = trials(mc(5000, 1000, 5));
  const double m_small = median_t_star(small), m_large = median_t_star(large);
  RecordProperty("median_days", std::to_string(m_small) + " " + std::to_string(m_large));
  EXPECT_LT(m_small, 0.1 * m_large);

  const auto more = trials(mc(100, 4000, 6));
  std::vector<double> t;
  for (const auto& r : small) t.push_back(r[0]);
  const Statistics s = statistics(t, std::vector<bool>(t.size(), true));
  // Standard error of the median for 1000 trials, from the interquartile range.
  const double standard_error = 1.253 * (s.p75 - s.p25) / 1.349 / std::sqrt(1000.0);
  EXPECT_NEAR(median_t_star(more), m_small, 3 * standard_error);
}

// Issue 17: the trials on RKF7(8) and on Adams-Bashforth-Moulton 8 at 60 s (dense output, t* by
// bisection) against the seeds' RK4 at 10 s, trial by trial, for both ellipses: every t* within
// 2 s + 0.1 % (RK4 interpolates linearly over its 10 s step), the same verdicts, the same
// medians to 0.1 %.
TEST(S1Section24, DenseOutputTrialsGiveTheSeedsRk4TStar) {
  for (const auto integrator : {In::Flight::Integrator::kRkf78, In::Flight::Integrator::kAdams8}) {
    const char* name = integrator == In::Flight::Integrator::kRkf78 ? "rkf78" : "adams8";
    for (double x0 : {100.0, 5000.0}) {
      const auto rk4 = trials(mc(x0, 200, 7)), dense = trials(mc(x0, 200, 7, integrator));
      ASSERT_EQ(rk4.size(), dense.size());
      double worst = 0;
      for (std::size_t i = 0; i < rk4.size(); ++i) {
        const double a = rk4[i][0] * kDay, b = dense[i][0] * kDay;
        EXPECT_NEAR(b, a, 2 + 1e-3 * a) << name << ", x0 " << x0 << ", trial " << i;
        EXPECT_EQ(rk4[i][1], dense[i][1]) << "reached, " << name << ", x0 " << x0 << ", trial " << i;
        worst = std::max(worst, std::abs(a - b));
      }
      RecordProperty(std::string("worst_t_star_difference_s_") + name + "_x0_" + std::to_string(static_cast<int>(x0)),
                     std::to_string(worst));
      EXPECT_NEAR(median_t_star(dense), median_t_star(rk4), 1e-3 * median_t_star(rk4)) << name << ", x0 " << x0;
    }
  }
}

}  // namespace
}  // namespace orbitlab::relative
