// Seed 001 chapter 4: continuous control of the inspector against differential drag, a 3U
// CubeSat about the ISS (Δσ = 0.0242 m^2/kg), rho0 = (5 km, 0) with (2.8), t_k = 5440 s, (1.3) by
// RK4 with h = 1 s. The thesis does not print the density; with rho_a = 6.0e-12 kg/m^3 at 400 km,
// 3.5e-11 at 300 km and 1.5e-12 at 500 km (one value per altitude, fitted to two digits) the
// tables reproduce. Tolerances: 6 % where the fitted density (≈3 %) and the printed digits
// (2-3) are all that differ; 10 % for Table 4.1's longer horizons; 35 % for SDRE at 500 km,
// whose rows want a density nearer 1.3e-12 than the 1.5e-12 that fits LQR's.
// Not compared (S1's own inconsistencies, see physics.md): Table 4.1's and the N = 6 terminal
// rows, Table 4.9's SDRE columns for 2 and 10 km; Tables 4.12 and 4.14 only in the cells their
// closest variant on issue 20's grid reaches (docs/reproducing-shcherbakov-ch3-4.md).
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "engine/relative/continuous_control.h"
#include "engine/relative/inspection.h"
#include "engine/relative/perturbations.h"
#include "engine/scenario/inspection_scenario.h"
#include "tests/support/scenario_table.h"

namespace orbitlab::relative {
namespace {

constexpr double kMu = kS1EarthMu_m3_s2;

double density_at(double h_km) { return h_km == 300 ? 3.5e-11 : h_km == 400 ? 6.0e-12 : 1.5e-12; }

struct Case {
  ControlLaw law = ControlLaw::kLqr;
  double altitude_km = 400;
  double x0_m = 5000;
  double terminal_weight = 1e-4, velocity_weight = 1e4;
  double resolve_interval_s = 5440.0 / 5;
  double horizon_s = 5440;
  ControlChannels channels = ControlChannels::kBoth;
  bool nadir_only = false;
  std::optional<double> max_accel;
  ThrustModel thrust_model = ThrustModel::kThrottled;
  SingleChannelGain single_channel_gain = SingleChannelGain::kOwnRiccati;
  bool hold_control = true;
};

ContinuousControlResult run(const Case& c) {
  const double r = kS1EarthRadius_m + c.altitude_km * 1e3;
  const double n = std::sqrt(kMu / (r * r * r));
  const Eigen::Vector3d v = energy_matched_velocity({r, 0, 0, n}, {c.x0_m, 0, 0}, 0, kMu);
  ContinuousControlSettings s;
  s.law = c.law;
  s.channels = c.channels;
  s.terminal_weight = c.terminal_weight;
  s.velocity_weight = c.velocity_weight;
  s.resolve_interval_s = c.resolve_interval_s;
  s.horizon_s = c.horizon_s;
  s.drag_m_s2 = differential_drag_m_s2(density_at(c.altitude_km), 0.0242, r, kMu);
  s.nadir_only = c.nadir_only;
  s.max_accel_m_s2 = c.max_accel;
  s.thrust_model = c.thrust_model;
  s.single_channel_gain = c.single_channel_gain;
  s.hold_control = c.hold_control;
  return run_continuous_control(r, kMu, {c.x0_m, 0, v.x(), v.y()}, s);
}

// |Δx|max, |Δy|max (m), V_x (m/s), |ΔE(t_k)| (S1's, the proxy 2 (mu/r^2)|Δx(t_k)|, m^2/s^2).
struct Printed {
  double dx_max, dy_max, delta_v, energy;
};

void expect_printed(const ContinuousControlResult& r, const Printed& p, double tolerance, const std::string& what) {
  EXPECT_NEAR(r.max_deviation[2] / p.dx_max, 1, tolerance) << what << " |dx|max " << r.max_deviation[2];
  EXPECT_NEAR(r.max_deviation[3] / p.dy_max, 1, tolerance) << what << " |dy|max " << r.max_deviation[3];
  // V_x is printed to two digits: allow the rounding on top.
  EXPECT_NEAR(r.delta_v_m_s, p.delta_v, tolerance * p.delta_v + 0.005) << what << " V_x";
  if (p.energy > 0) {
    EXPECT_NEAR(r.energy_difference_proxy / p.energy, 1, tolerance) << what << " |dE| " << r.energy_difference_proxy;
  }
}

TEST(S1Table47, LqrAgainstSdreAtEachReSolveInterval) {
  const struct {
    int n;
    Printed lqr, sdre;
  } rows[] = {{6, {7.7, 16.2, 0.07, 0}, {36.2, 86.2, 0.37, 0}},
              {5, {109, 33.7, 0.41, 1890}, {38.6, 108, 0.54, 340}},
              {4, {556, 270, 1.39, 9660}, {38.3, 145, 0.62, 580}}};
  double previous_lqr_cost = 0;
  for (const auto& row : rows) {
    Case c;
    c.resolve_interval_s = 5440.0 / row.n;
    const ContinuousControlResult lqr = run(c);
    c.law = ControlLaw::kSdre;
    const ContinuousControlResult sdre = run(c);
    expect_printed(lqr, row.lqr, 0.06, "LQR N=" + std::to_string(row.n));
    expect_printed(sdre, row.sdre, 0.06, "SDRE N=" + std::to_string(row.n));
    // Re-solving more rarely costs LQR more (Table 4.2's finding).
    EXPECT_GT(lqr.delta_v_m_s, previous_lqr_cost);
    previous_lqr_cost = lqr.delta_v_m_s;
    if (row.n < 6) {
      EXPECT_LT(sdre.energy_difference_proxy, lqr.energy_difference_proxy / 5);
    }
  }
}

TEST(S1Table48, LowerOrbitsCostMoreAndSdreCutsTheEnergyDifference) {
  const struct {
    double h;
    Printed lqr, sdre;
    double sdre_tolerance;
  } rows[] = {{300, {684, 225, 2.52, 12240}, {226, 668, 3.29, 2190}, 0.06},
              {400, {109, 33.7, 0.41, 1890}, {38.5, 108, 0.54, 340}, 0.06},
              {500, {24.2, 7, 0.09, 410}, {8.6, 22.9, 0.1, 70}, 0.35}};
  double previous_lqr = 1e9, previous_sdre = 1e9;
  for (const auto& row : rows) {
    Case c;
    c.altitude_km = row.h;
    const ContinuousControlResult lqr = run(c);
    c.law = ControlLaw::kSdre;
    const ContinuousControlResult sdre = run(c);
    expect_printed(lqr, row.lqr, 0.06, "LQR " + std::to_string(row.h));
    expect_printed(sdre, row.sdre, row.sdre_tolerance, "SDRE " + std::to_string(row.h));
    EXPECT_LT(lqr.delta_v_m_s, previous_lqr);
    EXPECT_LT(sdre.delta_v_m_s, previous_sdre);
    previous_lqr = lqr.delta_v_m_s;
    previous_sdre = sdre.delta_v_m_s;
    // "SDRE lowers the energy difference more than 5 times" (orbitlab: 5.5, 5.2, 4.8).
    EXPECT_GT(lqr.energy_difference_proxy / sdre.energy_difference_proxy, 4.5) << row.h;
  }
}

TEST(S1Table41, LqrCostScalesWithTheHorizon) {
  const Printed rows[] = {{4.5, 6.6, 0.06, 0}, {31.2, 169.4, 0.12, 0}, {59.4, 360.2, 0.18, 0}};
  double first = 0;
  for (int j = 1; j <= 3; ++j) {
    Case c;
    c.terminal_weight = c.velocity_weight = 1;  // section 4.1.1's K = f = 1
    c.resolve_interval_s = 1;
    c.horizon_s = 5440.0 * j;
    const ContinuousControlResult r = run(c);
    expect_printed(r, rows[j - 1], 0.10, "t_k = " + std::to_string(j) + " periods");
    if (j == 1) first = r.delta_v_m_s;
    EXPECT_NEAR(r.delta_v_m_s / first, j, 0.05 * j);
  }
}

// Tables 4.5, 4.6: a larger K lowers |ΔE(t_k)| and raises V_x, for both laws (SDRE re-solved every
// second costs 5 s a case: two of its five columns).
TEST(S1Tables45And46, LargerTerminalWeightLowersTheEnergyDifferenceAndCostsMore) {
  double previous_energy = 0, previous_cost = 0;
  for (double k : {1e-8, 1e-7, 1e-6, 1e-5, 1e-4}) {
    Case c;
    c.terminal_weight = k;
    c.resolve_interval_s = 1;
    const ContinuousControlResult r = run(c);
    if (previous_energy > 0) {
      EXPECT_LT(r.energy_difference_proxy, previous_energy) << k;
    }
    EXPECT_GT(r.delta_v_m_s, previous_cost * (1 - 1e-9)) << k;
    previous_energy = r.energy_difference_proxy;
    previous_cost = r.delta_v_m_s;
  }
  Case c;
  c.law = ControlLaw::kSdre;
  c.resolve_interval_s = 1;
  c.terminal_weight = 1e-7;
  const ContinuousControlResult loose = run(c);
  c.terminal_weight = 1e-4;
  const ContinuousControlResult tight = run(c);
  expect_printed(tight, {28.9, 57.3, 0.28, 0}, 0.06, "Table 4.6 K = 1e-4");
  EXPECT_LT(tight.energy_difference_proxy, 0.01 * loose.energy_difference_proxy);
  EXPECT_GT(tight.delta_v_m_s, loose.delta_v_m_s);
}

// Table 4.12's finding: u_x alone keeps the trajectory better than u_y alone. (Its printed values
// are not reproduced: orbitlab's u_x-only deviations are 10-100 times larger.)
TEST(S1Table412, RadialControlAloneBeatsAlongTrackControlAlone) {
  for (int n : {6, 5, 4}) {
    Case c;
    c.law = ControlLaw::kSdre;
    c.resolve_interval_s = 5440.0 / n;
    c.channels = ControlChannels::kXOnly;
    const ContinuousControlResult ux = run(c);
    c.channels = ControlChannels::kYOnly;
    const ContinuousControlResult uy = run(c);
    EXPECT_EQ(ux.max_control[1], 0.0);
    EXPECT_EQ(uy.max_control[0], 0.0);
    EXPECT_LT(ux.energy_difference_proxy, 0.5 * uy.energy_difference_proxy) << n;
  }
}

// Table 4.14 at 300 km: one nadir-pointing thruster of Table 4.13; the delta-V follows the
// thruster's acceleration limit as printed (1.7, 0.7, 0.6, 0.1 m/s; 15 %, the last printed to one
// digit) and the strongest ones lower |ΔE| below the uncontrolled 8410.
TEST(S1Table414, NadirOnlyThrustersAt300Km) {
  const struct {
    const char* name;
    double delta_v;
  } rows[] = {{"RIT 10 EVO", 1.7}, {"CHT", 0.7}, {"U-M1", 0.6}, {"BET-1mN", 0.1}};
  Case c;
  c.altitude_km = 300;
  c.law = ControlLaw::kSdre;
  c.channels = ControlChannels::kXOnly;
  c.nadir_only = true;
  double previous = 1e9;
  for (const auto& row : rows) {
    c.max_accel = find_thruster(row.name)->max_accel_m_s2;
    const ContinuousControlResult r = run(c);
    EXPECT_NEAR(r.delta_v_m_s / row.delta_v, 1, 0.15) << row.name;
    EXPECT_LT(r.delta_v_m_s, previous);
    EXPECT_LT(r.energy_difference_proxy, 8410) << row.name;
    previous = r.delta_v_m_s;
  }
}

// Tables 4.3 and 4.4 reproduce in every printed cell (issue 20's study of Tables 4.1-4.9,
// clients/studies/shcherbakov_tables_4_1_4_9.py: 36 of 36 each with the presets' choices): per
// column the maxima of |Δx|, |Δy|, |Δx'|, |Δy'|, |u_x|, |u_y|, their values at t_k, V_x and
// |ΔE(t_k)| (S1's proxy). Tolerance: 10 %, the target (measured: 6.9 % at most, the
// fitted density's share and the printed digits); V_x printed to two digits gets the rounding on top.
TEST(S1Tables43And44, EveryPrintedCellIsWithinTenPercent) {
  struct Column {
    double altitude_km, x0_m;
    double cells[12];  // m, m, 1e-2 m/s, 1e-2 m/s, 1e-5 m/s^2 (x2), m, m, 1e-2 m/s (x2), m/s, m^2/s^2
  };
  const Column columns[] = {
      {300, 5000, {697.3, 230, 169, 129, 170, 34.3, 697.3, 230, 169, 129, 2.57, 12000}},
      {400, 5000, {111.1, 34.9, 27, 19, 27.4, 5.5, 111.1, 34.4, 27, 19, 0.41, 1900}},
      {500, 5000, {24.6, 7.2, 6, 4, 6, 1.2, 24.6, 7.2, 6, 4, 0.09, 400}},
      {400, 2000, {107.8, 33.2, 26, 19, 26.6, 5.3, 107.8, 33.2, 26, 19, 0.4, 1800}},
      {400, 10000, {110.4, 34.3, 27, 19, 27.4, 5.3, 110.4, 34.3, 27, 19, 0.41, 1900}},
  };
  for (const Column& column : columns) {
    Case c;
    c.altitude_km = column.altitude_km;
    c.x0_m = column.x0_m;
    c.terminal_weight = 1;
    c.velocity_weight = 1;
    const ContinuousControlResult r = run(c);
    // ΔX order (Δx', Δy', Δx, Δy): the table's rows are Δx, Δy, Δx', Δy'.
    const double measured[12] = {r.max_deviation[2],      r.max_deviation[3],      r.max_deviation[0] / 1e-2, r.max_deviation[1] / 1e-2,
                                 r.max_control[0] / 1e-5, r.max_control[1] / 1e-5, r.terminal_deviation[2],  r.terminal_deviation[3],
                                 r.terminal_deviation[0] / 1e-2, r.terminal_deviation[1] / 1e-2, r.delta_v_m_s, r.energy_difference_proxy};
    for (int k = 0; k < 12; ++k) {
      const double slack = k == 10 ? 0.005 : 0;
      EXPECT_NEAR(measured[k], column.cells[k], 0.1 * column.cells[k] + slack)
          << column.altitude_km << " km, x0 " << column.x0_m << " m, row " << k + 1;
    }
  }
}

// Table 4.12's closest law on issue 20's grid (clients/studies/shcherbakov_table_4_12.py,
// docs/data/shcherbakov-ch4/): the single-channel law from the two-channel SDRE gain with the
// other input dropped, fed back from ΔX every step, brings the N = 6 deviations to the printed
// scale (4 of 66 cells within 10 %, the study's criterion, checked here; median difference 62 %)
// where the one-input Riccati gain held between re-solves, the preset's, is 6-8 times too large.
TEST(S1Table412, TheTwoChannelGainFedBackContinuouslyIsTheClosestSingleChannelLaw) {
  Case c;
  c.law = ControlLaw::kSdre;
  c.resolve_interval_s = 5440.0 / 6;
  c.single_channel_gain = SingleChannelGain::kTwoChannelDropped;
  c.hold_control = false;
  c.channels = ControlChannels::kXOnly;
  const ContinuousControlResult ux = run(c);
  EXPECT_NEAR(ux.max_deviation[2] / 34.2, 1, 0.1) << ux.max_deviation[2];           // |Δx|max
  EXPECT_NEAR(ux.terminal_deviation[1] / 0.0857, 1, 0.1) << ux.terminal_deviation[1];  // |Δy'(t_k)|
  c.channels = ControlChannels::kYOnly;
  const ContinuousControlResult uy = run(c);
  EXPECT_NEAR(uy.max_deviation[0] / 0.811, 1, 0.1) << uy.max_deviation[0];          // |Δx'|max
  EXPECT_LT(ux.energy_difference_proxy, 0.5 * uy.energy_difference_proxy);          // the finding holds
  Case preset = c;
  preset.channels = ControlChannels::kXOnly;
  preset.single_channel_gain = SingleChannelGain::kOwnRiccati;
  preset.hold_control = true;
  EXPECT_GT(run(preset).max_deviation[2], 5 * 34.2);
}

// Table 4.14's closest thruster model on issue 20's grid (clients/studies/shcherbakov_table_4_14.py):
// on/off at the printed levels with u fed back every step (10 of 27 cells within 10 %; the
// throttled preset 8). At 500 km it gives the printed row's pattern, three thrusters with the
// same cost: V_x within 3 % of one another (printed 0.07 for each; 15 %: 0.061 here) and |ΔE|
// within 10 % of the printed 190, where a throttled thruster gives 1100-2250.
TEST(S1Table414, OnOffThrustersFedBackContinuouslyCostTheSameAt500Km) {
  Case c;
  c.altitude_km = 500;
  c.law = ControlLaw::kLqr;
  c.channels = ControlChannels::kXOnly;
  c.nadir_only = true;
  c.thrust_model = ThrustModel::kOnOff;
  c.hold_control = false;
  std::vector<double> costs;
  for (const char* name : {"RIT 10 EVO", "CHT", "U-M1"}) {
    c.max_accel = find_thruster(name)->max_accel_m_s2;
    const ContinuousControlResult r = run(c);
    EXPECT_NEAR(r.energy_difference_proxy / 190, 1, 0.1) << name << " " << r.energy_difference_proxy;
    EXPECT_NEAR(r.delta_v_m_s / 0.07, 1, 0.15) << name << " " << r.delta_v_m_s;
    costs.push_back(r.delta_v_m_s);
  }
  EXPECT_NEAR(costs[0] / costs[2], 1, 0.03);
  EXPECT_NEAR(costs[1] / costs[2], 1, 0.03);
  c.thrust_model = ThrustModel::kThrottled;
  c.hold_control = true;
  c.law = ControlLaw::kSdre;
  EXPECT_GT(run(c).energy_difference_proxy, 5 * 190);  // the preset's throttled thruster
}

// Tables 4.10/4.11's finding with navigation errors (σ 10 m, 0.033 m/s per axis in the start and
// at every re-solve): SDRE needs far less delta-V than LQR and leaves a smaller |ΔE|, and LQR's
// cost grows as it re-solves more rarely. (The printed means are not matched: orbitlab's LQR
// costs 2-3 times, its |ΔE| 8-12 times the printed; SDRE's |ΔE| is near the printed 830-1600.)
// Both with S1's RK4 (Riccati and flight) on the 1 s grid and with the adaptive steps the presets
// use (riccati_rel_tolerance 1e-10: every summary value within 0.3 % of the fixed step's, nearer
// the exact gain, docs/data/sdre-riccati/; flight_rel_tolerance 1e-12: within 1e-7 of RK4's,
// docs/data/control-flight/).
class S1Tables410And411 : public ::testing::TestWithParam<bool> {};

TEST_P(S1Tables410And411, WithNavigationErrorsSdreCostsFarLessThanLqr) {
  using In = scenario::InspectionScenarioInput;
  In in;
  auto& campaign = in.mode.emplace<In::ContinuousControl>();
  in.target.perigee_altitude_km = 400;
  in.seed = 410;
  for (int n : {5, 4}) {
    for (auto law : {ControlLaw::kLqr, ControlLaw::kSdre}) {
      In::ControlCase c;
      c.label = std::string(law == ControlLaw::kLqr ? "lqr" : "sdre") + "_n" + std::to_string(n);
      c.control.law = law;
      c.control.terminal_weight = 1e-4;
      c.control.velocity_weight = 1e4;
      c.control.density_kg_m3 = 6e-12;
      c.control.resolve_count = n;
      c.control.navigation_runs = 100;
      if (GetParam()) {
        c.control.riccati_rel_tolerance = 1e-10;
        c.control.flight_rel_tolerance = 1e-12;
      }
      campaign.cases.push_back(c);
    }
  }
  const scenario::JobTiming timing{0, 600};
  ASSERT_TRUE(scenario::validate_inspection_scenario(in, timing, {}).empty());
  testing::ScenarioTable table;
  testing::NeverStop control;
  const scenario::RunOutcome out = scenario::run_inspection_scenario(in, timing, table, control);
  const auto mean = [&](const std::string& what, const std::string& label) { return testing::summary_value(out, what + "_mean_" + label); };
  for (const char* n : {"n5", "n4"}) {
    EXPECT_LT(mean("delta_v", std::string("sdre_") + n), mean("delta_v", std::string("lqr_") + n) / 3) << n;
    EXPECT_LT(mean("energy_difference_proxy", std::string("sdre_") + n), mean("energy_difference_proxy", std::string("lqr_") + n) / 5) << n;
  }
  EXPECT_GT(mean("delta_v", "lqr_n4"), mean("delta_v", "lqr_n5"));
  // Reproducible from the seed: the same job gives the same means.
  testing::ScenarioTable again;
  EXPECT_EQ(testing::summary_value(scenario::run_inspection_scenario(in, timing, again, control), "delta_v_mean_sdre_n5"),
            mean("delta_v", "sdre_n5"));
}

INSTANTIATE_TEST_SUITE_P(Riccati, S1Tables410And411, ::testing::Bool(),
                         [](const auto& info) { return info.param ? "Adaptive" : "Rk4OnTheGrid"; });

// The job of clients/studies/shcherbakov_tables_4_10_4_11.py for one error model: Table 4.10's
// six cases (N = 6, 5, 4 at 5 km), then Table 4.11's 2 and 10 km at N = 5, in the study's order
// (a flight's errors are drawn from the job's seed, its case's index and its own), 200 flights
// each, so the means are the study's CSV rows to the last digit.
scenario::RunOutcome navigation_study(double sigma_scale, bool nominal_from_design, bool continuous_feedback) {
  using In = scenario::InspectionScenarioInput;
  In in;
  auto& campaign = in.mode.emplace<In::ContinuousControl>();
  in.target.perigee_altitude_km = 400;
  in.seed = 410;
  const auto add = [&](const std::string& label, ControlLaw law, int n, std::optional<double> x0_m) {
    In::ControlCase c;
    c.label = label;
    c.x0_m = x0_m;
    c.control.law = law;
    c.control.terminal_weight = 1e-4;
    c.control.velocity_weight = 1e4;
    c.control.density_kg_m3 = 6e-12;
    c.control.resolve_count = n;
    c.control.navigation_runs = 200;
    c.control.sigma_position_m = 10 * sigma_scale;
    c.control.sigma_velocity_m_s = 0.033 * sigma_scale;
    c.control.nominal_from_design = nominal_from_design;
    c.control.riccati_rel_tolerance = 1e-10;
    if (continuous_feedback) {
      c.control.continuous_feedback = true;
    } else {
      c.control.flight_rel_tolerance = 1e-12;
    }
    campaign.cases.push_back(c);
  };
  for (int n : {6, 5, 4}) {
    add("lqr_n" + std::to_string(n), ControlLaw::kLqr, n, std::nullopt);
    add("sdre_n" + std::to_string(n), ControlLaw::kSdre, n, std::nullopt);
  }
  for (const char* km : {"2", "10"}) {
    add(std::string("lqr_x") + km + "km", ControlLaw::kLqr, 5, std::stod(km) * 1e3);
    add(std::string("sdre_x") + km + "km", ControlLaw::kSdre, 5, std::stod(km) * 1e3);
  }
  const scenario::JobTiming timing{0, 600};
  EXPECT_TRUE(scenario::validate_inspection_scenario(in, timing, {}).empty());
  testing::ScenarioTable table;
  testing::NeverStop control;
  return scenario::run_inspection_scenario(in, timing, table, control);
}

// Issue 20's best variant of Table 4.10 (docs/data/shcherbakov-ch4/table-4-10.csv): errors in the
// start and at every re-solve, read as 2 sigma bounds (5 m, 0.0165 m/s per axis), u held. LQR's
// mean V_x at N = 5 and 4 (5.36, 6.8 m/s) and SDRE's |ΔE| at N = 4 (830) come within 10 %
// (measured 5.54, 6.33, 844); LQR's |ΔE| stays 4-5 times the printed one and SDRE's V_x 1.1-2.4
// times. Tolerance: 10 %, the study's target, on the study's own flights.
TEST(S1Table410, TwoSigmaErrorsGiveLqrsCostAndSdresEnergyAtTheLongestInterval) {
  const scenario::RunOutcome out = navigation_study(0.5, false, false);
  const auto mean = [&](const std::string& name) { return testing::summary_value(out, name); };
  EXPECT_NEAR(mean("delta_v_mean_lqr_n5") / 5.36, 1, 0.1) << mean("delta_v_mean_lqr_n5");
  EXPECT_NEAR(mean("delta_v_mean_lqr_n4") / 6.8, 1, 0.1) << mean("delta_v_mean_lqr_n4");
  EXPECT_NEAR(mean("energy_difference_proxy_mean_sdre_n4") / 830, 1, 0.1) << mean("energy_difference_proxy_mean_sdre_n4");
  EXPECT_GT(mean("energy_difference_proxy_mean_lqr_n5"), 3 * 5810);  // not reached
}

// Issue 20's best variant of Table 4.11 (table-4-11.csv; 3 of 12 cells within 10 %, tied on cells
// with the held 2 sigma variant, chosen by the smaller largest difference): the nominal from the
// designed start, 2 sigma errors, u fed back every step. SDRE's mean V_x at 2, 5, 10 km (0.4, 0.41,
// 0.42 m/s) comes within 10 % (measured 0.38-0.40), while LQR's errors are then nearly inert
// (V_x 0.07 against 5.3). Tolerance: 10 %, the study's target.
TEST(S1Table411, FeedbackFromTheDesignedStartGivesSdresCostAtEverySize) {
  const scenario::RunOutcome out = navigation_study(0.5, true, true);
  const auto mean = [&](const std::string& name) { return testing::summary_value(out, name); };
  EXPECT_NEAR(mean("delta_v_mean_sdre_x2km") / 0.4, 1, 0.1) << mean("delta_v_mean_sdre_x2km");
  EXPECT_NEAR(mean("delta_v_mean_sdre_n5") / 0.41, 1, 0.1) << mean("delta_v_mean_sdre_n5");
  EXPECT_NEAR(mean("delta_v_mean_sdre_x10km") / 0.42, 1, 0.1) << mean("delta_v_mean_sdre_x10km");
  EXPECT_LT(mean("delta_v_mean_lqr_n5"), 0.1 * 5.36);  // not reached
}

}  // namespace
}  // namespace orbitlab::relative
