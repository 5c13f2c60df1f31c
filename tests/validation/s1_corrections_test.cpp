// Seed 001 chapter 3: single-impulse corrections onto the osculating relative trajectory (3.1).
// What is compared, and why not more:
//  - Table 3.1 / figs 3.2-3.4 (500 km circular, J2, ten impulses at one theta_0* each, the target
//    0.2 deg past it): corrections at 47.5 and 227.5 deg shrink the trajectory, at 132.5 and
//    312.5 deg they grow it (S1's text; its own numbering of the four points varies between the
//    text and the table); growing costs more ΔV than shrinking (Table 3.1: 5.1, 7.7 against 3.2,
//    3.3 m/s; orbitlab 3.5 against 2.7 m/s); ΔV lies within a few degrees of the local vertical
//    (figs 3.7, 3.8: 0-8 deg). orbitlab's t* between corrections (0.25-0.5 days) are shorter than
//    S1's (about 2 days on average): the osculating trajectory through a point off the x axis
//    keeps a J2 energy mismatch that the thesis's (unstated) details may avoid.
//  - Table 3.3 (Molniya, J2 and the Moon, five impulses): some points keep ρ*max within a few per
//    cent of the nominal's 20.5 km for well under 1 m/s, others let it grow several-fold for
//    several m/s — the thesis's finding; which point does which differs from the printed table
//    (orbitlab: 40.2 and 139.8 deg keep it, 319.8 deg grows it; S1: 40.2 and 319.8, 220.2).
//  - Table 3.4 (SamSat-M: fixed zenith impulses at point D): the printed start at theta_0* keeps
//    (1.5) for about a month under J2, as the thesis's own fig 2.14 says, so the every-revolution
//    corrections of the table need a drift the printed conditions do not give. With a stated
//    drift (y_0' lowered so that holding the centre takes 0.3 m/s a revolution) the outcomes the
//    thesis explains by fig 3.17 follow: 0.2 m/s slows the drift but does not stop it, 0.3 m/s
//    holds the centre with one impulse a revolution while D's smaller osculating trajectories
//    shrink it towards the keep-out sphere, 0.4 m/s overshoots onto a growing off-design one.
#include <algorithm>
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "engine/core/constants.h"
#include "engine/core/time.h"
#include "engine/relative/impulse_correction.h"
#include "engine/scenario/inspection_scenario.h"
#include "tests/support/scenario_table.h"
#include "tests/support/seed001_orbits.h"

namespace orbitlab::relative {
namespace {

using constants::kDegToRad;

orbit::ForceModel s1_field(bool moon) {
  orbit::ForceModelSettings s;
  s.gravity = orbit::ForceModelSettings::Gravity::kJ2;
  s.moon = moon;
  s.moon_ephemeris = orbit::ForceModelSettings::MoonEphemeris::kTwoBodyS1;
  s.epoch_utc = time::julian_date(time::parse_iso8601("2023-01-30T00:00:00Z"));
  return orbit::ForceModel(s);
}

MaintenanceResult maintain(const orbit::ForceModel& forces, TargetOrbit target, int point, double offset_deg, int impulses,
                           std::optional<double> max_passive_s = std::nullopt, bool match_field_energy = false,
                           bool hill_drift_free = false) {
  const auto critical = critical_arguments_of_latitude(target.inclination_rad);
  target.arg_latitude_rad = critical[point - 1] + offset_deg * kDegToRad;
  const TargetPolar p = target_polar(target, forces.mu());
  const RelativeState start{{5000, 0, 0}, energy_matched_velocity(p, {5000, 0, 0}, 0, forces.mu())};
  CorrectionSettings s;
  s.fixed_point = point;
  s.max_impulses = impulses;
  s.duration_s = 400 * 86400.0;
  s.max_passive_s = max_passive_s;
  s.match_field_energy = match_field_energy;
  s.hill_drift_free = hill_drift_free;
  return run_impulse_maintenance(forces, target, start, s);
}

// Why orbitlab's t* between corrections is short (Table 3.1; 0.25-0.4 days against S1's ~2): the
// central-field osculating trajectory (2.8) through a point off the x axis leaves a J2 energy
// mismatch that drifts the centre. Matching the energies in the whole field removes it: one
// correction of about 0.27 m/s then keeps (1.5) for months (orbitlab: 163 days), so S1's ~2 days
// lie between the two and stay unexplained.
TEST(S1Table31, MatchingTheFieldEnergyRemovesTheDriftAfterACorrection) {
  const orbit::ForceModel j2 = s1_field(false);
  for (int point : {1, 2}) {
    const MaintenanceResult central = maintain(j2, testing::s1_circular_500km(0), point, 0.2, 2);
    const MaintenanceResult field = maintain(j2, testing::s1_circular_500km(0), point, 0.2, 1, std::nullopt, true);
    ASSERT_EQ(central.corrections.size(), 2u);
    ASSERT_EQ(field.corrections.size(), 1u);
    EXPECT_LT(central.corrections[0].t_star_s, 86400.0) << point;
    EXPECT_GT(field.corrections[0].t_star_s, 60 * 86400.0) << point;
    EXPECT_NEAR(field.corrections[0].delta_v_m_s.norm(), central.corrections[0].delta_v_m_s.norm(), 0.05) << point;
  }
}

TEST(S1Table31, PointsShrinkOrGrowTheTrajectory) {
  const orbit::ForceModel j2 = s1_field(false);
  double shrink_cost = 0, grow_cost = 1e9;
  for (int point = 1; point <= 4; ++point) {
    const MaintenanceResult r = maintain(j2, testing::s1_circular_500km(0), point, 0.2, 10);
    ASSERT_EQ(r.corrections.size(), 10u) << point;
    const double final_size = r.corrections.back().sizes_after.rho_max_m;
    const bool shrinks = point == 1 || point == 3;  // 47.5 and 227.5 deg
    if (shrinks) {
      EXPECT_LT(final_size, 0.85 * r.nominal.rho_max_m) << point;  // orbitlab: 10 -> 7.9 km
      shrink_cost = std::max(shrink_cost, r.total_delta_v_m_s);
    } else {
      EXPECT_GT(final_size, 1.2 * r.nominal.rho_max_m) << point;  // orbitlab: 10 -> 14.1 km
      grow_cost = std::min(grow_cost, r.total_delta_v_m_s);
    }
    for (const Correction& c : r.corrections) EXPECT_LT(c.alpha_rad, 8 * kDegToRad) << point;
    EXPECT_GT(r.total_delta_v_m_s, 1.0);  // the thesis's 3.2-7.7 m/s; orbitlab 2.7-3.5
    EXPECT_LT(r.total_delta_v_m_s, 10.0);
  }
  EXPECT_GT(grow_cost, shrink_cost);
}

// Issue 20's best variant of Table 3.1 (docs/data/shcherbakov-ch3/table-3-1.csv: 3 of 12 cells
// within 10 %, the preset 1): the osculating trajectory by HCW's drift-free condition instead of
// equal energies. The shrinking points' ΣΔV (3.2 and 3.3 m/s at 47.5 and 227.5 deg) and the
// final ρ*max at 132.5 deg (13 km) come within 10 %; measured 2.99 m/s, 13.6 km. Tolerance: 10 %,
// the study's target. The growing points' ΣΔV, every Σt* (2-5 days against 20-24) and the other
// final sizes are not reached on the study's grid.
TEST(S1Table31, TheHillDriftFreeTrajectoryReproducesTheShrinkingPointsCost) {
  const orbit::ForceModel j2 = s1_field(false);
  const struct {
    int point;
    double sum_dv_m_s;
  } shrinking[] = {{1, 3.2}, {3, 3.3}};
  for (const auto& row : shrinking) {
    const MaintenanceResult r = maintain(j2, testing::s1_circular_500km(0), row.point, 0.2, 10, std::nullopt, false, true);
    ASSERT_EQ(r.corrections.size(), 10u) << row.point;
    EXPECT_NEAR(r.total_delta_v_m_s / row.sum_dv_m_s, 1, 0.1) << row.point << ": " << r.total_delta_v_m_s;
  }
  const MaintenanceResult growing = maintain(j2, testing::s1_circular_500km(0), 2, 0.2, 10, std::nullopt, false, true);
  ASSERT_EQ(growing.corrections.size(), 10u);
  EXPECT_NEAR(growing.corrections.back().sizes_after.rho_max_m / 13e3, 1, 0.1) << growing.corrections.back().sizes_after.rho_max_m;
  const MaintenanceResult preset = maintain(j2, testing::s1_circular_500km(0), 1, 0.2, 10);
  EXPECT_GT(std::abs(preset.total_delta_v_m_s / 3.2 - 1), 0.1);  // the energy-matched reading: 2.67 m/s
}

TEST(S1Table33, OnMolniyaSomePointsKeepTheSizeCheaplyAndOthersLetItGrow) {
  const orbit::ForceModel forces = s1_field(true);
  int kept = 0, grown = 0;
  for (int point = 1; point <= 4; ++point) {
    const MaintenanceResult r = maintain(forces, testing::s1_molniya(0), point, 0, 5, 70 * 86400.0);  // S1's 70-day stretches
    ASSERT_EQ(r.corrections.size(), 5u) << point;
    double worst = 0;
    for (const Correction& c : r.corrections) worst = std::max(worst, std::abs(c.sizes_after.rho_max_m / r.nominal.rho_max_m - 1));
    if (worst < 0.05 && r.total_delta_v_m_s < 1) ++kept;
    if (r.corrections.back().sizes_after.rho_max_m > 2 * r.nominal.rho_max_m && r.total_delta_v_m_s > 3) ++grown;
    EXPECT_GT(r.total_t_star_s, 60 * 86400.0) << point;  // five passive stretches of weeks (S1: 105-350 days)
  }
  EXPECT_GE(kept, 2);
  EXPECT_GE(grown, 1);
}

// Issue 20's best variant of Table 3.3 (docs/data/shcherbakov-ch3/table-3-3.csv: 15 of 48 cells
// within 10 %): the osculating trajectory matched in the whole field. At 319.8 deg, the point
// that keeps the size, every printed size after a correction (20, 20.1, 20.2, 20.3, 20.4 km)
// and stretch (25.6, 29.1, 30, 31, 34.2 days) and the sum of t* (149.9 days) come within 10 %.
// Measured: 20.2-21.3 km, 27.7-33.1 days, 146.4 days. Tolerance: 10 %, the study's target. Its
// ΣΔV (0.64 against 0.26 m/s) and the other points' rows are not reached on the study's grid.
TEST(S1Table33, TheWholeFieldTrajectoryReproducesThePointThatKeepsTheSize) {
  const orbit::ForceModel forces = s1_field(true);
  const MaintenanceResult r = maintain(forces, testing::s1_molniya(0), 4, 0, 5, 70 * 86400.0, true);
  ASSERT_EQ(r.corrections.size(), 5u);
  const double sizes_km[] = {20, 20.1, 20.2, 20.3, 20.4}, stretches_days[] = {25.6, 29.1, 30, 31, 34.2};
  for (std::size_t k = 0; k < 5; ++k) {
    RecordProperty("correction" + std::to_string(k + 1), std::to_string(r.corrections[k].sizes_after.rho_max_m) + " m, " +
                                                           std::to_string(r.corrections[k].t_star_s / 86400) + " d");
    EXPECT_NEAR(r.corrections[k].sizes_after.rho_max_m / 1000, sizes_km[k], 0.1 * sizes_km[k]) << k;
    EXPECT_NEAR(r.corrections[k].t_star_s / 86400, stretches_days[k], 0.1 * stretches_days[k]) << k;
  }
  EXPECT_NEAR(r.total_t_star_s / 86400, 149.9, 0.1 * 149.9);
  EXPECT_GT(r.total_delta_v_m_s, 1.1 * 0.26);  // not reached: the record of what the grid gives
}

// Figs 3.23/3.24 against issue 20's grid (docs/data/shcherbakov-ch3/figs-3-23-3-24.csv; no
// variant brings a mean impulse within 10 %): the presets' Molniya run corrects once, 0.13 m/s
// against the printed mean 0.2; on the GTO the printed 0.6 m/s lies within what theta_0*1 with the
// central-field trajectory gives over the Moon's phase (0.54-0.87 m/s at 0, 1/4, 1/2, 3/4 of a
// sidereal month after S1's epoch) and far above theta_0*3's, the presets' (0.055 m/s). The
// presets' 70 days with J2 and S1's Moon, (1.5) or the allowed region (1.6) calling for a
// correction; checked as measured, so that a change shows.
TEST(S1Figs323And324, TheGtosPrintedMeanImpulseLiesWithinTheFirstPointsMoonPhases) {
  using In = scenario::InspectionScenarioInput;
  const auto mean_impulse = [](bool gto, int point, double days_after_epoch, int& impulses) {
    In in;
    if (gto) {
      in.target.perigee_altitude_km = 200;
      in.target.eccentricity = 0.73;
    } else {
      in.target.perigee_altitude_km = 497;
      in.target.eccentricity = 0.74;
      in.target.inclination_deg = 63.4;
      in.target.arg_perigee_deg = 270;
    }
    in.target.critical_argument = point;
    in.flight.moon = true;
    in.flight.epoch_utc = time::format_iso8601(time::julian_date(time::parse_iso8601("2023-01-30T00:00:00Z")).plus_seconds(days_after_epoch * 86400.0), 0);
    auto& campaign = in.mode.emplace<In::ImpulseMaintenance>();
    In::MaintenanceCase c;
    c.maintenance.point = point;
    c.maintenance.max_impulses = 100000;
    c.maintenance.region_trigger = true;
    campaign.cases = {c};
    const scenario::JobTiming timing{70 * 86400.0, 600};
    EXPECT_TRUE(scenario::validate_inspection_scenario(in, timing, {}).empty());
    testing::ScenarioTable table;
    testing::NeverStop control;
    const scenario::RunOutcome out = scenario::run_inspection_scenario(in, timing, table, control);
    impulses = static_cast<int>(testing::summary_value(out, "impulses"));
    return impulses ? testing::summary_value(out, "delta_v_total") / impulses : 0.0;
  };
  int impulses = 0;
  EXPECT_NEAR(mean_impulse(false, 3, 0, impulses), 0.13, 0.01);
  EXPECT_EQ(impulses, 1);
  EXPECT_LT(mean_impulse(true, 3, 0, impulses), 0.1);
  double lowest = 1e9, highest = 0;
  for (const double quarter : {0.0, 0.25, 0.5, 0.75}) {
    const double mean = mean_impulse(true, 1, quarter * 27.32, impulses);
    EXPECT_GE(impulses, 4) << quarter;
    lowest = std::min(lowest, mean);
    highest = std::max(highest, mean);
  }
  EXPECT_LT(lowest, 0.6);
  EXPECT_GT(highest, 0.6);
}

// Section 3.2, figs 3.19-3.22: missions kept going until 50 m/s are spent, with errors in the
// start, theta_0 and every impulse. S1 (95 %): the mean impulse at most 2 m/s, a correction at
// least every 30 h, up to 95 of them, 20-95 days in all. orbitlab (1000 missions): mean impulse
// 0.31-0.34 m/s, a correction every 13-90 h (median 23 h), 50-162 of them, 90-200 days (the
// 200-day cap): cheaper impulses, so the 50 m/s last longer.
// Both campaigns hold with the seeds' RK4 at 10 s and with Adams 8 at 40 s, which the presets fly
// (docs/data/flight-integrators/ compares the full presets).
using CampaignIntegrator = scenario::InspectionScenarioInput::Flight::Integrator;
class S1Fig319 : public ::testing::TestWithParam<CampaignIntegrator> {};
class S1Table32 : public ::testing::TestWithParam<CampaignIntegrator> {};
std::string integrator_name(const ::testing::TestParamInfo<CampaignIntegrator>& info) {
  return info.param == CampaignIntegrator::kAdams8 ? "Adams8" : "Rk4";
}

TEST_P(S1Fig319, StochasticMaintenanceKeepsImpulsesSmallAndFrequent) {
  using In = scenario::InspectionScenarioInput;
  In in;
  in.flight.integrator = GetParam();
  auto& campaign = in.mode.emplace<In::ImpulseMaintenance>();
  in.target.critical_argument = 3;  // 227.5 deg
  in.seed = 319;
  In::MaintenanceCase c;
  c.maintenance.max_impulses = 100000;
  c.maintenance.budget_m_s = 50;
  c.maintenance.region_trigger = true;
  c.maintenance.runs = 8;
  campaign.cases = {c};
  const scenario::JobTiming timing{200 * 86400.0, 86400};
  ASSERT_TRUE(scenario::validate_inspection_scenario(in, timing, {}).empty());
  testing::ScenarioTable table;
  testing::NeverStop control;
  const scenario::RunOutcome out = scenario::run_inspection_scenario(in, timing, table, control);
  EXPECT_LT(testing::summary_value(out, "runs_mean_delta_v_p95"), 2.0);
  EXPECT_LT(testing::summary_value(out, "runs_mean_t_star_median"), 30.0);  // hours
  EXPECT_GT(testing::summary_value(out, "runs_impulses_median"), 20);
  EXPECT_GT(testing::summary_value(out, "runs_mission_days_p05"), 20);
  // The error-free mission formed at theta_0* needs no correction in 200 days.
  EXPECT_EQ(testing::summary_value(out, "impulses"), 0);
}

// The preset s1-table-3-2: 30 days at fig 3.5's points A-D (cases a-d) from theta_0*3, `runs`
// missions each with errors in the start and theta_0 (seed 32).
scenario::RunOutcome run_table_3_2(CampaignIntegrator integrator, int runs, bool nominal_target_state) {
  using In = scenario::InspectionScenarioInput;
  In in;
  in.flight.integrator = integrator;
  auto& campaign = in.mode.emplace<In::ImpulseMaintenance>();
  in.target.critical_argument = 3;
  in.seed = 32;
  for (const auto& [label, points, point] : {std::tuple{"a", CorrectionPoints::kNominalCrossings, 1},
                                             {"b", CorrectionPoints::kNominalCrossings, 2},
                                             {"c", CorrectionPoints::kLocalVertical, 1},
                                             {"d", CorrectionPoints::kLocalVertical, 2}}) {
    In::MaintenanceCase c;
    c.label = label;
    c.maintenance.points = points;
    c.maintenance.point = point;
    c.maintenance.max_impulses = 100000;
    c.maintenance.runs = runs;
    c.maintenance.sigma_impulse_m_s = 0;
    c.maintenance.nominal_target_state = nominal_target_state;
    campaign.cases.push_back(c);
  }
  const scenario::JobTiming timing{30 * 86400.0, 86400};
  EXPECT_TRUE(scenario::validate_inspection_scenario(in, timing, {}).empty());
  testing::ScenarioTable table;
  testing::NeverStop control;
  return scenario::run_inspection_scenario(in, timing, table, control);
}

// Table 3.2 (30 days, errors in the start and theta_0): correcting at A/B keeps the size, at C/D
// the trajectory shrinks (S1: the semi-minor axis 5 -> 3.69 km at C, 4.26 km at D); single
// impulses of about 0.3 m/s (S1: 0.28-0.46 m/s; orbitlab 0.27-0.33).
TEST_P(S1Table32, PointsAThroughDOnTheNominalAndOnTheLocalVertical) {
  using In = scenario::InspectionScenarioInput;
  const scenario::RunOutcome out = run_table_3_2(GetParam(), 6, false);
  const auto value = [&](const std::string& name) { return testing::summary_value(out, name); };
  for (const std::string l : {"a", "b", "c", "d"}) {
    EXPECT_GT(value("runs_mean_delta_v_median_" + l), 0.2) << l;
    EXPECT_LT(value("runs_mean_delta_v_median_" + l), 0.5) << l;
  }
  for (const std::string l : {"a", "b"}) EXPECT_NEAR(value("runs_final_rho_min_median_" + l) / 5000, 1, 0.05) << l;
  for (const std::string l : {"c", "d"}) EXPECT_LT(value("runs_final_rho_min_median_" + l), 5000) << l;
  // Figs 3.7/3.8: ΔV close to the local vertical at every point (S1: 0-4 deg at B, D; up to
  // 8 deg at A, C): 95 % of the impulses within 8 deg (orbitlab, 6 missions: p95 2.7 / 2.3 / 1.6 /
  // 0.6 deg, max 8.9 / 6.2 / 5.9 / 4.8 deg at A / B / C / D).
  for (const std::string l : {"a", "b", "c", "d"}) EXPECT_LT(value("runs_alpha_p95_" + l), 8) << l;
}

// Issue 20's best variant of Table 3.2 (docs/data/shcherbakov-ch3/table-3-2.csv, 500 missions a
// point: 4 of 26 cells within 10 %, the preset 3): (2.8) with the target's nominal circular state,
// fig 3.5's C and D read the other way round. The single impulses' printed bounds at A (0.28),
// at D read as orbitlab's C (0.29-0.3) and at C read as orbitlab's D (up to 0.38 m/s) come within
// 10 %; here on the study's first 100 missions (the same draws), Adams 8 at 40 s as the preset
// (measured 0.270, 0.281-0.311, 0.371 m/s).
// Not reached: t* between impulses (orbitlab 11-240 h against 3.75-9.45) and so ΣΔV (at most
// 18.5 m/s against 21.8-53), the final semi-minor axes (4.77-4.9 against 3.69 and 4.26 km).
TEST(S1Table32, TheNominalTargetStateBringsTheSingleImpulsesBounds) {
  const scenario::RunOutcome out = run_table_3_2(CampaignIntegrator::kAdams8, 100, true);
  const auto value = [&](const std::string& name) { return testing::summary_value(out, name); };
  EXPECT_NEAR(value("runs_mean_delta_v_p05_a"), 0.28, 0.028);
  EXPECT_NEAR(value("runs_mean_delta_v_p05_c"), 0.29, 0.029);
  EXPECT_NEAR(value("runs_mean_delta_v_p95_c"), 0.3, 0.03);
  EXPECT_NEAR(value("runs_mean_delta_v_p95_d"), 0.38, 0.038);
  EXPECT_GT(value("runs_mean_t_star_p05_a"), 1.1 * 6.45);  // not reached: hours between impulses
}

INSTANTIATE_TEST_SUITE_P(Integrators, S1Fig319, ::testing::Values(CampaignIntegrator::kRk4, CampaignIntegrator::kAdams8),
                         integrator_name);
INSTANTIATE_TEST_SUITE_P(Integrators, S1Table32, ::testing::Values(CampaignIntegrator::kRk4, CampaignIntegrator::kAdams8),
                         integrator_name);

// SamSat-M's three printed cases (0.2, 0.3, 0.4 m/s to zenith at D, 50 m/s, 1 km keep-out), the
// target `offset_deg` past theta_0* = 227.5 deg, the start's y_0' offset by `drift` (m/s), each
// labelled `prefix` + 2, 3, 4.
void add_fixed_zenith_cases(scenario::InspectionScenarioInput::ImpulseMaintenance& campaign, const std::string& prefix,
                            double drift, double offset_deg) {
  for (const double dv : {0.2, 0.3, 0.4}) {
    scenario::InspectionScenarioInput::MaintenanceCase c;
    c.label = prefix + std::to_string(static_cast<int>(dv * 10));
    c.arg_latitude_offset_deg = offset_deg;
    c.along_track_velocity_offset_m_s = drift;
    c.maintenance.points = CorrectionPoints::kLocalVertical;
    c.maintenance.point = 2;  // D
    c.maintenance.fixed_magnitude_m_s = dv;
    c.maintenance.max_impulses = 100000;
    c.maintenance.budget_m_s = 50;
    c.maintenance.keep_out_m = 1000;
    campaign.cases.push_back(c);
  }
}

// 70 days of the campaign, as the preset runs it.
scenario::RunOutcome run_fixed_zenith(const scenario::InspectionScenarioInput& in) {
  const scenario::JobTiming timing{70 * 86400.0, 3600};
  EXPECT_TRUE(scenario::validate_inspection_scenario(in, timing, {}).empty());
  testing::ScenarioTable table;
  testing::NeverStop control;
  return scenario::run_inspection_scenario(in, timing, table, control);
}

// Table 3.4 / figs 3.14-3.17, the preset s1-table-3-4's six cases.
TEST(S1Table34, FixedZenithImpulsesAtPointDSlowHoldOrOvershootTheDrift) {
  using In = scenario::InspectionScenarioInput;
  In in;
  auto& campaign = in.mode.emplace<In::ImpulseMaintenance>();
  in.target.critical_argument = 3;  // 227.5 deg
  const double holding_dv = 0.3;
  add_fixed_zenith_cases(campaign, "dv", 0.0, 0.2);
  add_fixed_zenith_cases(campaign, "drift_dv", -holding_dv / (3 * constants::kPi), 0.2);
  const scenario::RunOutcome out = run_fixed_zenith(in);
  const auto value = [&](const std::string& name) { return testing::summary_value(out, name); };
  const double period_days = 2 * constants::kPi / std::sqrt(constants::kEarthMu_m3_s2 / std::pow(kS1EarthRadius_m + 500e3, 3)) / 86400;
  const auto impulses = [&](const std::string& l) { return static_cast<int>(value("impulses_" + l)); };
  const auto rho_min_after = [&](const std::string& l, int k) { return value("impulse" + std::to_string(k) + "_rho_min_after_" + l); };

  // The printed start: no correction for four weeks (orbitlab: 36.5 days).
  for (const std::string l : {"dv2", "dv3", "dv4"}) EXPECT_GT(value("t_star_initial_" + l), 28) << l;

  // The drifting start: from the first revolution on, one impulse a revolution.
  for (const std::string l : {"drift_dv2", "drift_dv3", "drift_dv4"}) {
    EXPECT_LT(value("t_star_initial_" + l), 1.5 * period_days) << l;
    ASSERT_GE(impulses(l), 10) << l;
    for (int k = 1; k < 10; ++k) EXPECT_LT(value("impulse" + std::to_string(k) + "_t_star_" + l), 1.5 * period_days) << l << k;
  }
  // 0.2 m/s: the centre keeps drifting; the crossing of the vertical moves away from the
  // trajectory's extreme and the mission ends at the keep-out sphere within days (S1: 2.8 days;
  // orbitlab 1.4), its trajectory halved within ten impulses.
  EXPECT_EQ(value("ended_by_drift_dv2"), static_cast<double>(MaintenanceEnd::kKeepOut));
  EXPECT_LT(value("mission_time_drift_dv2"), 3);
  EXPECT_LT(rho_min_after("drift_dv2", 10), 0.5 * 5000);
  // 0.3 m/s: the centre is held — ρ*min loses under 5 % over the first ten impulses (orbitlab 3 %,
  // 15 m an impulse: D's osculating trajectories are smaller, S1's own remark) — and the mission
  // lasts three times as long as with 0.2 m/s (S1: 13.7 against 2.8 days; orbitlab 4.3 against 1.4).
  EXPECT_GT(rho_min_after("drift_dv3", 10), 0.95 * 5000);
  EXPECT_GT(value("mission_time_drift_dv3"), 2.5 * value("mission_time_drift_dv2"));
  // 0.4 m/s: more than the drift needs — the trajectory grows off the nominal (fig 3.16's black one).
  EXPECT_GT(rho_min_after("drift_dv4", 20), 1.05 * 5000);
}

// Issue 20's best variant of Table 3.4 (docs/data/shcherbakov-ch3/table-3-4.csv: one drift for
// the whole table, swept 0 .. -0.064 m/s): y_0' lowered by 0.016 m/s, the target 0.2 deg before
// theta_0*. One cell comes within 10 %: 0.4 m/s spends the 50 m/s (S1: 50), in 125 impulses
// (S1: 143). The others are not reached on the grid: 0.3 m/s fires 45 times (S1: 160), 0.2 m/s
// 17 times for 3.4 m/s (S1: 40, 8 m/s). Checked as measured, so that a change shows.
TEST(S1Table34, TheBestDriftOnTheGridSpendsTheBudgetAtPointFourTenths) {
  using In = scenario::InspectionScenarioInput;
  In in;
  auto& campaign = in.mode.emplace<In::ImpulseMaintenance>();
  in.target.critical_argument = 3;  // 227.5 deg
  add_fixed_zenith_cases(campaign, "dv", -0.016, -0.2);
  const scenario::RunOutcome out = run_fixed_zenith(in);
  const auto value = [&](const std::string& name) { return testing::summary_value(out, name); };
  EXPECT_NEAR(value("delta_v_total_dv4"), 50, 0.1 * 50);
  EXPECT_NEAR(value("impulses_dv4"), 143, 0.15 * 143);
  EXPECT_LT(value("impulses_dv3"), 0.5 * 160);
  EXPECT_LT(value("delta_v_total_dv2"), 0.5 * 8);
}


}  // namespace
}  // namespace orbitlab::relative
