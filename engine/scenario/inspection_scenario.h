#pragma once
// The `inspection` job kind: seed 001's inspector about a target (chapters 1-2). Modes:
//  - design: the nominal trajectory by (1.1) from the designed start, its sizes and energies;
//  - passive: passive flight by (1.2) under J2 (and the Moon), the deformation and t*;
//  - theta scan: t* against the target's initial argument of latitude (figs 2.14-2.16);
//  - design table: (2.8) against (2.9) over lists of x0, altitudes and eccentricities
//    (Tables 2.1/2.2);
//  - Monte Carlo and error sweep: t* from dispersed starts (section 2.4);
//  - perturbation sweep: against the altitude of a circular target, each disturbance alone —
//    differential drag by (1.3), J2 and the Moon by (1.2) — as a mean differential acceleration
//    and the t* it gives (figs 2.12, 2.13);
//  - design family: several nominal trajectories by (1.1) on one time axis, over lists of
//    eccentricities, theta_0 and starts (figs 2.1, 2.5, 2.6, 2.7);
//  - size scan: rho*max and rho*min of the nominal trajectory against theta_0 for each start
//    (figs 2.8-2.11);
//  - continuous control: chapter 4's LQR / SDRE against drag on (1.3), one case or several side
//    by side (Tables 4.1-4.9, 4.12, 4.14);
//  - impulse maintenance: chapter 3's single-impulse corrections, cases side by side
//    (Tables 3.1, 3.3, 3.4).
// Inputs in km and degrees for the target, m and m/s for the relative state (the thesis's units).
// Each mode is a module of engine/scenario/inspection/ (modes.h).

#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "engine/relative/continuous_control.h"
#include "engine/relative/impulse_correction.h"
#include "engine/scenario/run.h"
#include "engine/scenario/units.h"

namespace orbitlab::scenario {

// The shared parts (target, start, flight) and one struct per mode, as in the proto's
// InspectionScenario: a mode's fields live in its own struct, validated by its module.
struct InspectionScenarioInput {
  // The target's orbit (perigee altitude above S1's R_E = 6371 km).
  struct Target {
    double perigee_altitude_km = 500;
    double eccentricity = 0;
    double inclination_deg = 51.6;
    double raan_deg = 0;
    double arg_perigee_deg = 0;
    double arg_latitude_deg = 0;
    std::optional<int> critical_argument;  // 1..4: theta_0 = theta_0*_k of (2.12)
  };
  // The inspector's start in the target's orbital frame.
  struct Start {
    enum class Velocity { kEnergyMatched, kHill, kGiven };
    std::vector<double> position_m;  // rho_0, default (5000, 0, 0)
    Velocity velocity = Velocity::kEnergyMatched;
    std::vector<double> velocity_m_s;  // kGiven
    double z_velocity_m_s = 0;         // z_0' of the designed velocities
  };
  // How flights are propagated and when (1.5) breaks.
  struct Flight {
    enum class Deformation { kAuto, kCentreDrift, kRevolutionSize };
    bool j2 = true;
    bool moon = false;
    std::string epoch_utc;  // default kS1MoonEpochUtc
    std::optional<double> step_s;
    std::optional<double> threshold;
    Deformation deformation = Deformation::kAuto;
    enum class Integrator { kRk4, kRkf78, kAdams8 };
    Integrator integrator = Integrator::kRk4;
    std::optional<double> rel_tolerance;         // RKF78 only
    std::optional<double> monitor_interval_s;    // RKF78, Adams8
  };
  // theta_0 from start_deg to last_deg() (inclusive) by step_deg.
  struct ScanRange {
    double start_deg = 0, step_deg = 5;
    std::optional<double> end_deg;  // default 360 - step: the full circle without repeating 0
    double last_deg() const { return end_deg.value_or(360.0 - step_deg); }
    int points() const { return static_cast<int>(std::floor((last_deg() - start_deg) / step_deg + 1e-9)) + 1; }
  };

  struct Design {};
  struct Passive {};
  struct ThetaScan : ScanRange {
    bool with_and_without_moon = false;
  };
  // The target at perigee, rho_0 = (x0, 0, 0), every combination of the lists.
  struct DesignTable {
    std::vector<double> x0_m, perigee_altitudes_km, eccentricities;
  };
  struct MonteCarlo {
    struct Cycle {
      std::string label;
      std::vector<double> sigma_position_m, sigma_velocity_m_s;  // 1 or 3 values (or none: 0)
      double r_position_position = 0, r_position_velocity = 0;
      double sigma_theta0_deg = 0;
    };
    std::vector<Cycle> cycles;
    int runs = 1000;
    int first_run = 0;        // trial indices first_run .. first_run + runs - 1
    bool run_to_cap = false;  // propagate every trial to the cap even after t*
  };
  struct ErrorSweep {
    enum class Quantity { kX0, kYDot0, kTheta0 };
    Quantity quantity = Quantity::kX0;
    std::vector<double> errors;  // m, m/s or deg
  };
  // Circular targets at these altitudes; J2 for nominal trajectories from (x0, 0, 0) for each
  // x0_m; the Moon and drag from the start; drag for each ballistic-coefficient difference Δσ
  // with the density given per altitude, or (empty) the engine's static exponential atmosphere.
  struct PerturbationSweep {
    std::vector<double> altitudes_km, x0_m, ballistic_differences_m2_kg, drag_density_kg_m3;
  };
  // Starts as (x, y, z) triples in m (empty: the start's position), crossed with these lists
  // (empty: the target's own value).
  struct DesignFamily {
    std::vector<double> positions_m, eccentricities, arg_latitudes_deg;
  };
  struct SizeScan : ScanRange {
    std::vector<double> positions_m;  // starts as triples (empty: the start's position)
  };
  // Continuous control: each case resolved (the job's control with the case's fields over it).
  struct Control {
    relative::ControlLaw law = relative::ControlLaw::kLqr;
    relative::ControlChannels channels = relative::ControlChannels::kBoth;
    double terminal_weight = 1, velocity_weight = 1, horizon_s = 5440;
    std::optional<int> resolve_count;
    double resolve_interval_s = 1, step_s = 1, ballistic_difference_m2_kg = 0.0242;
    std::optional<double> density_kg_m3;  // unset: the exponential atmosphere at the altitude
    std::string thruster;                 // Table 4.13 name, or empty
    std::optional<double> max_accel_m_s2;
    bool nadir_only = false, uncontrolled = false, continuous_feedback = false;
    relative::ThrustModel thrust_model = relative::ThrustModel::kThrottled;  // on/off needs a limit
    relative::SingleChannelGain single_channel_gain = relative::SingleChannelGain::kOwnRiccati;
    std::optional<double> riccati_rel_tolerance;  // SDRE on adaptive steps; unset: RK4 at step_s
    std::optional<double> flight_rel_tolerance;   // (1.3) by RKF7(8) between re-solves; unset: RK4
    // Tables 4.10/4.11: this many extra flights with normal navigation errors (σ per axis) in
    // the start and in the estimate at every re-solve; seeded by the job's seed.
    int navigation_runs = 0;
    double sigma_position_m = 10, sigma_velocity_m_s = 0.033;
    // Where the errors enter (the thesis: "at the start and when the law is formed"), and
    // whether the nominal begins at the designed start (a start error is then a deviation the
    // law must remove) rather than at the flown one (a start error only moves the nominal).
    enum class NavigationErrors { kStartAndEstimates, kStartOnly, kEstimatesOnly };
    NavigationErrors navigation_errors = NavigationErrors::kStartAndEstimates;
    bool nominal_from_design = false;
    bool predict_from_estimate = false;  // SDRE's prediction from the estimate, not the true state
  };
  struct ControlCase {
    std::string label;  // empty for a single unnamed case
    Control control;
    std::optional<double> perigee_altitude_km, x0_m;
  };
  struct ContinuousControl {
    std::vector<ControlCase> cases;
  };
  // Impulse maintenance: each case resolved like the control cases.
  struct Maintenance {
    relative::CorrectionPoints points = relative::CorrectionPoints::kCriticalArguments;
    std::optional<int> point;  // 1..4 (theta_0*) or 1..2 (A/B, C/D)
    int max_impulses = 10;
    double budget_m_s = 1e9;
    std::optional<double> fixed_magnitude_m_s;
    double keep_out_m = 0;
    std::optional<double> max_passive_s;
    bool region_trigger = false;
    bool match_field_energy = false;  // osculating trajectories matched in the whole field (J2)
    bool hill_drift_free = false;      // osculating trajectories by HCW's drift-free condition
    bool nominal_target_state = false;  // (2.8) with the circular target's nominal r, θ'
    // Section 3.2's statistics: this many more missions with normal errors in the start (σ per
    // in-plane axis), in theta_0 and in every impulse (σ per in-plane axis), seeded by the job.
    int runs = 0;
    double sigma_position_m = 10, sigma_velocity_m_s = 0.033, sigma_theta0_deg = 1.7e-3, sigma_impulse_m_s = 0.01;
  };
  struct MaintenanceCase {
    std::string label;
    Maintenance maintenance;
    std::optional<int> critical_argument;
    double arg_latitude_offset_deg = 0;
    // Added to the designed y_0' (m/s): the centre then drifts 6π|offset|/n a revolution, which
    // zenith impulses of 3π|offset| hold (a stated drift for Table 3.4, see the preset).
    double along_track_velocity_offset_m_s = 0;
  };
  struct ImpulseMaintenance {
    std::vector<MaintenanceCase> cases;
  };

  using Mode = std::variant<Passive, Design, ThetaScan, DesignTable, MonteCarlo, ErrorSweep, PerturbationSweep, DesignFamily,
                            SizeScan, ContinuousControl, ImpulseMaintenance>;
  Target target;
  Start start;
  Flight flight;
  Mode mode;                // default: passive flight
  std::uint64_t seed = 0;   // the job's (Monte Carlo, navigation and mission errors)
};

inline constexpr const char* kS1MoonEpochUtc = "2023-01-30T00:00:00Z";
inline constexpr double kDefaultInspectionStep_s = 10.0;
// Adams-Bashforth-Moulton 8's step: 5e-4 m in two days of the 10 km ellipse against RK4 at 1 s
// (RK4 at 10 s: 8e-4 m; Adams at 60 s: 1.3e-2 m), with a sixth of RK4's derivatives.
inline constexpr double kDefaultAdamsStep_s = 40.0;

std::vector<FieldError> validate_inspection_scenario(const InspectionScenarioInput& input,
                                                     const JobTiming& timing, const JobLimits& limits);
RunOutcome run_inspection_scenario(const InspectionScenarioInput& input, const JobTiming& timing,
                                   SampleSink& sink, RunControl& control);
// The independent units of a campaign mode (Monte Carlo, sweeps, scans, tables, control and
// maintenance cases with their error runs); nullptr for the modes that run as one stream
// (design, passive, design family). run_inspection_scenario runs exactly these units in process.
// Throws std::invalid_argument for an invalid input.
std::unique_ptr<UnitPlan> plan_inspection_units(const InspectionScenarioInput& input, const JobTiming& timing);

}  // namespace orbitlab::scenario
