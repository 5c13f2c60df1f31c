#include <cmath>

#include <gtest/gtest.h>

#include <Eigen/Core>

#include "engine/core/constants.h"
#include "engine/integrate/adams.h"
#include "engine/integrate/adaptive.h"
#include "engine/integrate/embedded_rk78.h"
#include "engine/integrate/rk4.h"
#include "engine/core/kepler.h"

namespace orbitlab::integrate {
namespace {

using State = AdaptiveIntegrator::State;
constexpr double kMu = constants::kEarthMu_m3_s2;

void two_body(const State& y, State& dydt, double) {
  const double r3 = std::pow(std::sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2]), 3);
  dydt = {y[3], y[4], y[5], -kMu * y[0] / r3, -kMu * y[1] / r3, -kMu * y[2] / r3};
}

struct Orbit {
  State start;
  double period;
};

// e = 0.1 LEO-ish orbit: after exactly one period the exact solution is the start again.
Orbit eccentric_orbit() {
  kepler::Elements el;
  el.semi_major_axis_m = 7.5e6;
  el.eccentricity = 0.1;
  el.inclination_rad = 0.9;
  el.raan_rad = 0.3;
  el.arg_perigee_rad = 0.5;
  el.arg_latitude_rad = 0.5;
  const auto s = kepler::state_from_elements(el, kMu);
  return {{s.r_m.x(), s.r_m.y(), s.r_m.z(), s.v_m_s.x(), s.v_m_s.y(), s.v_m_s.z()},
          2 * constants::kPi * std::sqrt(std::pow(7.5e6, 3) / kMu)};
}

double position_error_after_one_period_rkf78(int steps) {
  const Orbit o = eccentric_orbit();
  const double h = o.period / steps;
  // A tolerance far above the error and max_step = h make every step exactly h: a fixed-step
  // RKF78, whose order we measure.
  AdaptiveIntegrator integrator(two_body, 0, o.start, {1e3, 1e3, h, h});
  while (integrator.time() < o.period) integrator.step(o.period);
  const State& y = integrator.state();
  return std::hypot(y[0] - o.start[0], y[1] - o.start[1], y[2] - o.start[2]);
}

double position_error_after_one_period_rk4(int steps) {
  using V6 = Eigen::Matrix<double, 6, 1>;
  const Orbit o = eccentric_orbit();
  V6 x = Eigen::Map<const V6>(o.start.data());
  const auto f = [](double t, const V6& y) {
    State in(y.data(), y.data() + 6), out(6);
    two_body(in, out, t);
    return V6(Eigen::Map<V6>(out.data()));
  };
  const V6 end = rk4_advance(f, 0.0, x, o.period, o.period / steps);
  return (end.head<3>() - x.head<3>()).norm();
}

// Halving the step divides the global error by 2^p: measured p must be the method's order
// within 0.5 (the asymptotic regime is reached at these step counts).
TEST(Integrators, MeasuredOrdersOfConvergence) {
  const double rkf78_order =
      std::log2(position_error_after_one_period_rkf78(40) / position_error_after_one_period_rkf78(80));
  EXPECT_NEAR(rkf78_order, 8.0, 0.5);
  const double rk4_order =
      std::log2(position_error_after_one_period_rk4(400) / position_error_after_one_period_rk4(800));
  EXPECT_NEAR(rk4_order, 4.0, 0.2);
  RecordProperty("rkf78_order", std::to_string(rkf78_order));
  RecordProperty("rk4_order", std::to_string(rk4_order));
}

// With rel_tol 1e-13 the adaptive method keeps ten revolutions of the e = 0.1 orbit within
// a centimetre (the error grows linearly along track: ~1e-13 relative per step).
TEST(Integrators, AdaptiveStepsMeetTheTolerance) {
  const Orbit o = eccentric_orbit();
  AdaptiveIntegrator integrator(two_body, 0, o.start, {1e-9, 1e-13, 10, 0});
  const double end = 10 * o.period;
  while (integrator.time() < end) integrator.step(end);
  const State& y = integrator.state();
  EXPECT_DOUBLE_EQ(integrator.time(), end);
  EXPECT_LT(std::hypot(y[0] - o.start[0], y[1] - o.start[1], y[2] - o.start[2]), 1e-2);
  RecordProperty("steps", std::to_string(integrator.accepted_steps()));
  RecordProperty("error_m", std::to_string(std::hypot(y[0] - o.start[0], y[1] - o.start[1], y[2] - o.start[2])));
  EXPECT_LT(integrator.accepted_steps(), 2000u);
  EXPECT_GT(integrator.accepted_steps(), 100u);
}

void oscillator(const State& y, State& dydt, double) { dydt = {y[1], -y[0]}; }

// y'' = -y from (1, 0): y = cos t. Dense output anywhere inside a step and the zeros of y
// (t = pi/2 + k pi) to the integrator's tolerance.
TEST(Integrators, DenseOutputAndEventTimesAreAccurate) {
  AdaptiveIntegrator integrator(oscillator, 0, {1.0, 0.0}, {1e-13, 1e-13, 0.1, 0});
  std::vector<double> zeros;
  double worst_dense = 0;
  while (integrator.time() < 20) {
    integrator.step(20);
    const double mid = 0.5 * (integrator.previous_time() + integrator.time());
    worst_dense = std::max(worst_dense, std::abs(integrator.dense(mid)[0] - std::cos(mid)));
    const auto event = locate_sign_change(
        integrator, [](double, const State& y) { return y[0]; }, 1e-12);
    if (event) zeros.push_back(event->t);
  }
  EXPECT_LT(worst_dense, 1e-11);
  ASSERT_EQ(zeros.size(), 6u);  // pi/2 ... 11 pi/2 < 20
  for (std::size_t k = 0; k < zeros.size(); ++k) {
    EXPECT_NEAR(zeros[k], constants::kPi / 2 + k * constants::kPi, 1e-10);
  }
}

// An orbital event: a circular inclined orbit starting at the ascending node crosses the
// equator (descending node) at exactly half a period.
TEST(Integrators, LocatesTheDescendingNode) {
  kepler::Elements el;
  el.semi_major_axis_m = 6.9e6;
  el.inclination_rad = 1.1;
  const auto s = kepler::state_from_elements(el, kMu);
  const State start{s.r_m.x(), s.r_m.y(), s.r_m.z(), s.v_m_s.x(), s.v_m_s.y(), s.v_m_s.z()};
  const double period = 2 * constants::kPi * std::sqrt(std::pow(6.9e6, 3) / kMu);
  AdaptiveIntegrator integrator(two_body, 0, start, {1e-9, 1e-13, 10, 0});
  std::optional<Event> node;
  while (!node && integrator.time() < period) {
    integrator.step(period);
    if (integrator.previous_time() > 1.0) {
      node = locate_sign_change(integrator, [](double, const State& y) { return y[2]; }, 1e-9);
    }
  }
  ASSERT_TRUE(node.has_value());
  EXPECT_NEAR(node->t, period / 2, 1e-6);
}

using V6 = Eigen::Matrix<double, 6, 1>;

V6 two_body_v6(double, const V6& y) {
  const double r = y.head<3>().norm();
  V6 d;
  d << y.tail<3>(), -kMu / (r * r * r) * y.head<3>();
  return d;
}

// The fixed-size RKF7(8) is the same method as odeint's (Fehlberg's tableau): with every step
// forced to h the two agree to rounding (1e-9 m after one revolution of ~7000 km), and its
// measured order is 8.
TEST(EmbeddedRk78, IsFehlbergsMethodOfOrderEight) {
  const Orbit o = eccentric_orbit();
  const auto error_with = [&](int steps) {
    const double h = o.period / steps;
    EmbeddedRk78<6, V6 (*)(double, const V6&)> integrator(two_body_v6, 0, Eigen::Map<const V6>(o.start.data()),
                                                          {1e3, 1e3, h, h});
    while (integrator.time() < o.period) integrator.step(o.period);
    EXPECT_DOUBLE_EQ(integrator.time(), o.period);
    return (integrator.state().head<3>() - Eigen::Map<const V6>(o.start.data()).head<3>()).norm();
  };
  EXPECT_NEAR(error_with(40), position_error_after_one_period_rkf78(40), 1e-6 + 1e-6 * error_with(40));
  const double order = std::log2(error_with(40) / error_with(80));
  EXPECT_NEAR(order, 8.0, 0.5);
}

// Adaptive: ten revolutions of the e = 0.1 orbit at rel. tolerance 1e-13 return to the start
// within 1 cm (as AdaptiveIntegrator does), and the step grows past 10 s.
TEST(EmbeddedRk78, AdaptiveStepsMeetTheTolerance) {
  const Orbit o = eccentric_orbit();
  const V6 start = Eigen::Map<const V6>(o.start.data());
  EmbeddedRk78<6, V6 (*)(double, const V6&)> integrator(two_body_v6, 0, start, {1e-9, 1e-13, 10, 0});
  const double end = 10 * o.period;
  while (integrator.time() < end) integrator.step(end);
  EXPECT_DOUBLE_EQ(integrator.time(), end);
  EXPECT_LT((integrator.state().head<3>() - start.head<3>()).norm(), 1e-2);
  EXPECT_GT(integrator.accepted_steps(), 100u);
  EXPECT_LT(integrator.accepted_steps(), 2000u);
  // The kept end derivative is the derivative of the kept state.
  EXPECT_EQ(integrator.derivative(), two_body_v6(end, integrator.state()));
  EXPECT_THROW(integrator.step(end), std::invalid_argument);
}

// Quintic Hermite between two exact states of the orbit: within 1e-4 m and 3e-6 m/s inside
// 60 s steps of the e = 0.1, 7500 km orbit (r (w h)^6 / 46080 = 1.4e-5 m at the mean rate,
// measured 3.1e-5 m nearer perigee; the velocity, the quintic's derivative, ~6/h of it), exact
// at both ends, and exact for any quintic.
TEST(HermiteQuintic, InterpolatesAnOrbitBetweenSteps) {
  const Orbit o = eccentric_orbit();
  const V6 start = Eigen::Map<const V6>(o.start.data());
  const auto exact_at = [&](double t) {
    return t == 0 ? start : rk4_advance(two_body_v6, 0.0, start, t, 0.05);
  };
  const double t0 = 1000, h = 60;
  const V6 y0 = exact_at(t0), y1 = exact_at(t0 + h);
  const HermiteQuintic segment{t0, h, y0.head<3>(), y0.tail<3>(), two_body_v6(t0, y0).tail<3>(),
                               y1.head<3>(), y1.tail<3>(), two_body_v6(t0 + h, y1).tail<3>()};
  for (double f : {0.0, 0.1, 0.37, 0.5, 0.81, 1.0}) {
    Eigen::Vector3d r, v;
    segment.at(t0 + f * h, r, v);
    const V6 exact = exact_at(t0 + f * h);
    EXPECT_LT((r - exact.head<3>()).norm(), 1e-4) << f;
    EXPECT_LT((v - exact.tail<3>()).norm(), 3e-6) << f;
  }
  // p(t) = t^5 in every component: the interpolant is exact.
  const auto p = [](double t) { return Eigen::Vector3d::Constant(std::pow(t, 5)); };
  const auto dp = [](double t) { return Eigen::Vector3d::Constant(5 * std::pow(t, 4)); };
  const auto d2p = [](double t) { return Eigen::Vector3d::Constant(20 * std::pow(t, 3)); };
  const HermiteQuintic quintic{1.0, 2.0, p(1), dp(1), d2p(1), p(3), dp(3), d2p(3)};
  Eigen::Vector3d r, v;
  quintic.at(2.3, r, v);
  EXPECT_NEAR(r.x(), std::pow(2.3, 5), 1e-11);
  EXPECT_NEAR(v.x(), 5 * std::pow(2.3, 4), 1e-11);
}

// Adams-Bashforth-Moulton 8: the weights are the textbook's (Hairer-Norsett-Wanner Table
// III.1.1: AB8 starts 434241/120960; AM8 36799/120960, 139849/120960, ... 1375/120960), the steps land on the grid, and
// one revolution of the e = 0.1 orbit converges at order 8 (fixed steps of period/200 and /400).
TEST(AdamsBashforthMoulton8, IsOfOrderEight) {
  EXPECT_NEAR(adams::kPredictor[0], 434241.0 / 120960, 1e-14);
  EXPECT_NEAR(adams::kPredictor[7], -36799.0 / 120960, 1e-14);
  EXPECT_NEAR(adams::kCorrector[0], 36799.0 / 120960, 1e-14);
  EXPECT_NEAR(adams::kCorrector[1], 139849.0 / 120960, 1e-14);
  EXPECT_NEAR(adams::kCorrector[7], 1375.0 / 120960, 1e-14);
  double predictor_sum = 0, corrector_sum = 0;
  for (int j = 0; j < adams::kSteps; ++j) predictor_sum += adams::kPredictor[j], corrector_sum += adams::kCorrector[j];
  EXPECT_NEAR(predictor_sum, 1.0, 1e-13);  // consistency: exact for y' = constant
  EXPECT_NEAR(corrector_sum, 1.0, 1e-13);

  const Orbit o = eccentric_orbit();
  const V6 start = Eigen::Map<const V6>(o.start.data());
  const auto error_with = [&](int steps) {
    AdamsBashforthMoulton8<6, V6 (*)(double, const V6&)> integrator(two_body_v6, 0, start, o.period / steps);
    for (int k = 0; k < steps; ++k) integrator.step();
    EXPECT_NEAR(integrator.time(), o.period, 1e-9 * o.period);
    EXPECT_EQ(integrator.steps(), static_cast<std::size_t>(steps));
    return (integrator.state().head<3>() - start.head<3>()).norm();
  };
  const double coarse = error_with(200), fine = error_with(400);
  EXPECT_LT(coarse, 1e-2);  // 32 s steps around a 7500 km orbit
  EXPECT_NEAR(std::log2(coarse / fine), 8.0, 0.6);
}

}  // namespace
}  // namespace orbitlab::integrate
