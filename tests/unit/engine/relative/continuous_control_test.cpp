#include "engine/relative/continuous_control.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "engine/relative/inspection.h"

namespace orbitlab::relative {
namespace {

constexpr double kMu = kS1EarthMu_m3_s2;
const double kR = kS1EarthRadius_m + 400e3;
const double kN = std::sqrt(kMu / (kR * kR * kR));

Eigen::Vector4d matched_start(double x0) {
  const Eigen::Vector3d v = energy_matched_velocity({kR, 0, 0, kN}, {x0, 0, 0}, 0, kMu);
  return {x0, 0, v.x(), v.y()};
}

// The tables' settings: K = 1e-4, f = 1e4, re-solved every t_k / N, 400 km's drag.
ContinuousControlSettings table_settings(ControlLaw law, int n) {
  ContinuousControlSettings s;
  s.law = law;
  s.terminal_weight = 1e-4;
  s.velocity_weight = 1e4;
  s.resolve_interval_s = 5440.0 / n;
  s.drag_m_s2 = 8.55e-6;
  return s;
}

// Without drag the flight is the nominal: no deviation, no control, no energy difference.
TEST(ContinuousControl, WithoutDragTheNominalNeedsNoControl) {
  ContinuousControlSettings s;
  s.law = ControlLaw::kSdre;
  s.resolve_interval_s = 544;
  const ContinuousControlResult r = run_continuous_control(kR, kMu, matched_start(5000), s);
  EXPECT_LT(r.max_deviation.norm(), 1e-9);
  EXPECT_LT(r.delta_v_m_s, 1e-12);
  EXPECT_NEAR(r.energy_difference, 0, 1e-6);
  EXPECT_EQ(r.resolves, 10);
}

// Uncontrolled, a constant along-track P_y moves the HCW ellipse's radial position by
// x(t) = (2 P_y / n)(t - sin(n t)/n) from a closed start (4.1); (1.3) at 5 km agrees to 1 %,
// and S1's |ΔE| proxy is 2 (mu/r^2) |Δx(t_k)|.
TEST(ContinuousControl, UncontrolledDriftIsTheHcwResponseToConstantDrag) {
  ContinuousControlSettings s;
  s.controlled = false;
  s.drag_m_s2 = 8.55e-6;
  const ContinuousControlResult r = run_continuous_control(kR, kMu, matched_start(5000), s);
  const double t = s.horizon_s;
  const double expected = 2 * s.drag_m_s2 / kN * (t - std::sin(kN * t) / kN);
  EXPECT_NEAR(r.terminal_deviation[2] / expected, 1.0, 0.01);
  EXPECT_NEAR(r.energy_difference_proxy, 2 * kMu / (kR * kR) * r.terminal_deviation[2], 1e-9);
  EXPECT_EQ(r.delta_v_m_s, 0);
  EXPECT_EQ(r.resolves, 0);
  // The true energy difference is the work of the drag: P_y V t.
  EXPECT_NEAR(r.energy_difference / (s.drag_m_s2 * std::sqrt(kMu / kR) * t), 1.0, 0.02);
}

// The control law obeys the spacecraft: a missing channel stays zero, nadir-only never pushes
// outward, a thrust limit caps every channel.
TEST(ContinuousControl, ChannelsDirectionAndLimitsAreObeyed) {
  ContinuousControlSettings s;
  s.terminal_weight = 1e-4;
  s.velocity_weight = 1e4;
  s.drag_m_s2 = 8.55e-6;
  s.resolve_interval_s = 60;
  double max_ux = -1, max_uy = 0, min_ux = 1;
  const auto watch = [&](const ControlSample& c) {
    max_ux = std::max(max_ux, c.control[0]);
    min_ux = std::min(min_ux, c.control[0]);
    max_uy = std::max(max_uy, std::abs(c.control[1]));
    return true;
  };
  s.channels = ControlChannels::kXOnly;
  s.nadir_only = true;
  s.max_accel_m_s2 = 0.17e-3;
  const ContinuousControlResult r = run_continuous_control(kR, kMu, matched_start(5000), s, watch);
  EXPECT_EQ(max_uy, 0.0);
  EXPECT_LE(max_ux, 0.0);
  EXPECT_GE(min_ux, -0.17e-3);
  EXPECT_LT(min_ux, 0.0);  // it did fire
  EXPECT_GT(r.delta_v_m_s, 0);
}

// Re-solving every step, holding u for a step or recomputing it from the current deviation are
// the same law to within a few per cent; re-solving rarely (N = 5) costs more delta-V.
TEST(ContinuousControl, HoldingTheControlMattersOnlyWhenReSolvingRarely) {
  ContinuousControlSettings s;
  s.drag_m_s2 = 8.55e-6;
  const ContinuousControlResult held = run_continuous_control(kR, kMu, matched_start(5000), s);
  s.hold_control = false;
  const ContinuousControlResult fed = run_continuous_control(kR, kMu, matched_start(5000), s);
  EXPECT_NEAR(fed.delta_v_m_s / held.delta_v_m_s, 1.0, 0.02);
  s.hold_control = true;
  s.resolve_interval_s = s.horizon_s / 5;
  const ContinuousControlResult rare = run_continuous_control(kR, kMu, matched_start(5000), s);
  EXPECT_GT(rare.delta_v_m_s, 3 * held.delta_v_m_s);
  EXPECT_EQ(rare.resolves, 5);
}

// SDRE with the Riccati equation on adaptive steps (RKF7(8) along a prediction on 10 s nodes) is
// what S1's RK4 on the grid converges to: Table 4.10's N = 6 flight with both on a 0.25 s grid
// agrees to 1e-6 in ΔV, while RK4 on the 1 s grid is 6e-5 off (the Riccati solution relaxes
// from K F within seconds: a stiff start for a 1 s step); the tolerance changes ΔV by < 1e-8.
TEST(ContinuousControl, SdreWithAdaptiveRiccatiIsWhatTheFixedStepConvergesTo) {
  ContinuousControlSettings s = table_settings(ControlLaw::kSdre, 6);
  const auto delta_v = [&](double step_s, std::optional<double> tolerance) {
    ContinuousControlSettings t = s;
    t.step_s = step_s;
    t.riccati_rel_tolerance = tolerance;
    return run_continuous_control(kR, kMu, matched_start(5000), t).delta_v_m_s;
  };
  const double fine_fixed = delta_v(0.25, std::nullopt), fine_adaptive = delta_v(0.25, 1e-10);
  EXPECT_NEAR(fine_adaptive / fine_fixed, 1, 1e-6);
  const double fixed = delta_v(1, std::nullopt), adaptive = delta_v(1, 1e-10);
  EXPECT_NEAR(adaptive / fixed, 1, 1e-4);
  EXPECT_GT(std::abs(adaptive / fixed - 1), 1e-5);  // RK4's own error at 1 s, not the adaptive one's
  EXPECT_NEAR(delta_v(1, 1e-8) / delta_v(1, 1e-12), 1, 1e-8);
  std::printf("SDRE N = 6: delta-V %.10f (RK4 1 s), %.10f (adaptive, 1 s grid), %.10f / %.10f (0.25 s grid)\n", fixed,
              adaptive, fine_fixed, fine_adaptive);
}

// The flight and its nominal by RKF7(8) between re-solves give S1's RK4-at-1-s numbers: both are
// within ~1e-10 of the exact flight (RK4's error at 1 s on a 5440 s orbit), so every result
// agrees to 1e-8 relative (a millimetre at most in the 5 km positions of the samples), the grid
// instants are the same, and the stop of `on_step` is honoured.
TEST(ContinuousControl, DenseFlightGivesWhatRk4AtTheStepGives) {
  for (const ControlLaw law : {ControlLaw::kLqr, ControlLaw::kSdre}) {
    ContinuousControlSettings s = table_settings(law, 5);
    s.riccati_rel_tolerance = 1e-10;
    std::vector<ControlSample> rk4_samples, dense_samples;
    const auto keep = [](std::vector<ControlSample>& into) {
      return [&into](const ControlSample& c) { into.push_back(c); return true; };
    };
    const auto error = [](int i) { return Eigen::Vector4d(0.01 * i, -0.02, 5.0 * i, -3.0); };
    const ContinuousControlResult rk4 = run_continuous_control(kR, kMu, matched_start(5000), s, keep(rk4_samples), error);
    s.flight_rel_tolerance = 1e-12;
    const ContinuousControlResult dense = run_continuous_control(kR, kMu, matched_start(5000), s, keep(dense_samples), error);
    const auto close = [](double a, double b) { return std::abs(a - b) <= 1e-8 * std::abs(a) + 1e-12; };
    for (int i = 0; i < 4; ++i) {
      EXPECT_PRED2(close, rk4.max_deviation[i], dense.max_deviation[i]) << i;
      EXPECT_PRED2(close, rk4.terminal_deviation[i], dense.terminal_deviation[i]) << i;
    }
    for (int i = 0; i < 2; ++i) EXPECT_PRED2(close, rk4.max_control[i], dense.max_control[i]) << i;
    EXPECT_PRED2(close, rk4.delta_v_m_s, dense.delta_v_m_s);
    EXPECT_PRED2(close, rk4.energy_difference_proxy, dense.energy_difference_proxy);
    EXPECT_EQ(rk4.resolves, dense.resolves);
    ASSERT_EQ(rk4_samples.size(), dense_samples.size());
    ASSERT_EQ(rk4_samples.size(), 5441u);
    double worst_position = 0;
    for (std::size_t j = 0; j < rk4_samples.size(); ++j) {
      ASSERT_EQ(rk4_samples[j].t_s, dense_samples[j].t_s);
      ASSERT_LE((rk4_samples[j].control - dense_samples[j].control).cwiseAbs().maxCoeff(), 1e-12) << j;  // u ~ 1e-5
      worst_position = std::max({worst_position, (rk4_samples[j].flight - dense_samples[j].flight).head<2>().cwiseAbs().maxCoeff(),
                                 (rk4_samples[j].nominal - dense_samples[j].nominal).head<2>().cwiseAbs().maxCoeff()});
    }
    EXPECT_LT(worst_position, 1e-3);
    int seen = 0;
    run_continuous_control(kR, kMu, matched_start(5000), s, [&](const ControlSample&) { return ++seen < 100; });
    EXPECT_EQ(seen, 100);
  }
}

TEST(ContinuousControl, DenseFlightNeedsTheHeldControl) {
  ContinuousControlSettings s;
  s.flight_rel_tolerance = 1e-12;
  s.hold_control = false;
  EXPECT_THROW(run_continuous_control(kR, kMu, matched_start(5000), s), std::invalid_argument);
}

// An on/off thruster gives its level or nothing: every u_x of the flight is 0 or -limit (nadir
// only), each costs what it fired (ΔV = limit × time on), and neither is the throttled law.
TEST(ContinuousControl, OnOffThrustersFireAtTheirLevelOrNotAtAll) {
  ContinuousControlSettings s = table_settings(ControlLaw::kSdre, 5);
  s.channels = ControlChannels::kXOnly;
  s.nadir_only = true;
  s.max_accel_m_s2 = 0.17e-3;
  const auto fired_s = [&](ThrustModel model, double& delta_v) {
    ContinuousControlSettings t = s;
    t.thrust_model = model;
    double on = 0;
    const auto watch = [&](const ControlSample& c) {
      EXPECT_TRUE(c.control[0] == 0 || c.control[0] == -0.17e-3) << c.control[0];
      on += c.control[0] != 0;
      return true;
    };
    delta_v = run_continuous_control(kR, kMu, matched_start(5000), t, watch).delta_v_m_s;
    return on * t.step_s;
  };
  double any_dv = 0, nearest_dv = 0;
  const double any_s = fired_s(ThrustModel::kOnOff, any_dv), nearest_s = fired_s(ThrustModel::kOnOffNearest, nearest_dv);
  EXPECT_GT(any_s, 0);
  EXPECT_GT(nearest_s, 0);
  const double throttled = run_continuous_control(kR, kMu, matched_start(5000), s).delta_v_m_s;
  EXPECT_GT(std::abs(any_dv / throttled - 1), 0.01);
  EXPECT_GT(std::abs(nearest_dv / throttled - 1), 0.01);
  EXPECT_NEAR(any_dv, 0.17e-3 * any_s, 1e-9);
  EXPECT_NEAR(nearest_dv, 0.17e-3 * nearest_s, 1e-9);
  s.max_accel_m_s2.reset();
  s.thrust_model = ThrustModel::kOnOff;
  EXPECT_THROW(run_continuous_control(kR, kMu, matched_start(5000), s), std::invalid_argument);
}

// A single-channel law from the two-channel gain (the other input dropped) is another law than
// the one-input Riccati solution: same channel used, different ΔV; with both channels the choice
// changes nothing.
TEST(ContinuousControl, SingleChannelGainFromTheTwoChannelLawDiffers) {
  ContinuousControlSettings s = table_settings(ControlLaw::kLqr, 5);
  s.channels = ControlChannels::kXOnly;
  const ContinuousControlResult own = run_continuous_control(kR, kMu, matched_start(5000), s);
  s.single_channel_gain = SingleChannelGain::kTwoChannelDropped;
  const ContinuousControlResult dropped = run_continuous_control(kR, kMu, matched_start(5000), s);
  EXPECT_EQ(own.max_control[1], 0.0);
  EXPECT_EQ(dropped.max_control[1], 0.0);
  EXPECT_GT(dropped.max_control[0], 0.0);
  EXPECT_GT(std::abs(dropped.delta_v_m_s / own.delta_v_m_s - 1), 0.01);
  s.channels = ControlChannels::kBoth;
  const ContinuousControlResult both_dropped = run_continuous_control(kR, kMu, matched_start(5000), s);
  s.single_channel_gain = SingleChannelGain::kOwnRiccati;
  EXPECT_EQ(run_continuous_control(kR, kMu, matched_start(5000), s).delta_v_m_s, both_dropped.delta_v_m_s);
}

// With navigation errors SDRE may predict from what it knows, the estimate: another gain, so
// another ΔV; LQR's gain does not depend on the state, so nothing changes for it; without errors
// the setting changes nothing.
TEST(ContinuousControl, SdreMayPredictFromTheEstimate) {
  const auto error = [](int i) { return Eigen::Vector4d(0.03, -0.02 * i, 50.0, -30.0 * i); };
  for (const ControlLaw law : {ControlLaw::kSdre, ControlLaw::kLqr}) {
    ContinuousControlSettings s = table_settings(law, 5);
    const double truth = run_continuous_control(kR, kMu, matched_start(5000), s, {}, error).delta_v_m_s;
    const double plain = run_continuous_control(kR, kMu, matched_start(5000), s).delta_v_m_s;
    s.predict_from_estimate = true;
    const double known = run_continuous_control(kR, kMu, matched_start(5000), s, {}, error).delta_v_m_s;
    EXPECT_EQ(run_continuous_control(kR, kMu, matched_start(5000), s).delta_v_m_s, plain);
    if (law == ControlLaw::kSdre) {
      EXPECT_NE(known, truth);
    } else {
      EXPECT_EQ(known, truth);
    }
  }
}

// A nominal begun at another start makes the difference of starts the first deviation: without
// drag and control the deviation is then the free HCW motion between the two, not zero.
TEST(ContinuousControl, TheNominalMayBeginAtTheDesignedStart) {
  ContinuousControlSettings s;
  s.controlled = false;
  const Eigen::Vector4d designed = matched_start(5000);
  const Eigen::Vector4d flown = designed + Eigen::Vector4d(10, -10, 0.033, 0);
  const ContinuousControlResult same = run_continuous_control(kR, kMu, flown, s);
  const ContinuousControlResult apart = run_continuous_control(kR, kMu, flown, s, {}, {}, nullptr, &designed);
  EXPECT_LT(same.max_deviation.norm(), 1e-9);
  EXPECT_GE(apart.max_deviation[2], 10.0);      // Δx starts at 10 m
  EXPECT_GE(apart.max_deviation[0], 0.033);     // Δx' at 0.033 m/s
  EXPECT_GT(apart.max_deviation[3], 100.0);     // the velocity error drifts along-track
}

TEST(ContinuousControl, DeviationMatricesAndThrusterCatalogue) {
  const Eigen::Matrix4d lqr = lqr_deviation_matrix(kN);
  EXPECT_DOUBLE_EQ(lqr(0, 2), 3 * kN * kN);  // HCW's gravity-gradient term
  // SDRE as printed: θ'^2 - θ'^2 r^3/|r_pred|^3, zero on the target and about 3 θ'^2 x/r off it.
  EXPECT_NEAR(sdre_deviation_matrix(kR, kN, 0, 0)(0, 2), 0, 1e-20);
  EXPECT_NEAR(sdre_deviation_matrix(kR, kN, 1000, 0)(1, 3) / (3 * kN * kN * 1000 / kR), 1.0, 1e-3);
  ASSERT_NE(find_thruster("CHT"), nullptr);
  EXPECT_DOUBLE_EQ(find_thruster("CHT")->max_accel_m_s2, 0.22e-3);
  EXPECT_NEAR(find_thruster("HT")->thrust_N / 4.5, find_thruster("HT")->max_accel_m_s2, 0.03e-3);  // printed to 2 digits
  EXPECT_EQ(find_thruster("warp drive"), nullptr);
  EXPECT_EQ(thruster_catalogue().size(), 6u);
}

}  // namespace
}  // namespace orbitlab::relative
