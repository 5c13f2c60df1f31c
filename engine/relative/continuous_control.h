#pragma once
// S1 chapter 4: keeping the inspector on its nominal trajectory against differential drag with a
// continuous low thrust, on the planar model (1.3) about a circular target.
//  - LQR (4.1)-(4.6): the HCW deviation model ΔX'' = A ΔX + B u;
//  - SDRE (4.7)-(4.11): A(ΔX*) from the trajectory predicted without control from the current
//    state, as printed (its (1,3) and (2,4) entries θ'^2 - θ'^2 r^3/|r_pred|^3 drop HCW's 3θ'^2);
// with J = K ΔX(t_k)^T F ΔX(t_k) + ∫ u^T R u dt, F = diag(f, f, 1, 1), R = I, the Riccati
// equation integrated backward from k(t_k) = K F (S1 prints k(t_k) = F, with which K would have
// no effect) and re-solved every Δt; u = -R^-1 B^T k(t_i) ΔX(t_i) is held until t_{i+1} (what
// reproduces Table 4.2). ΔX = (Δx', Δy', Δx, Δy), the thesis's order: the flight by (1.3) with
// drag and control minus the nominal trajectory, (1.3) from the same start with neither.

#include <functional>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace orbitlab::relative {

enum class ControlLaw { kLqr, kSdre };
enum class ControlChannels { kBoth, kXOnly, kYOnly };
// How a thruster with a limit gives the law's u: throttled (u clipped at the limit), or on/off
// at the limit — whenever the law asks for any thrust, or when it asks for at least half.
enum class ThrustModel { kThrottled, kOnOff, kOnOffNearest };
// A single-channel law's gain: the Riccati equation with that one input, or the two-channel
// law's gain with the other input dropped (Table 4.12 does not say which).
enum class SingleChannelGain { kOwnRiccati, kTwoChannelDropped };

struct ContinuousControlSettings {
  ControlLaw law = ControlLaw::kLqr;
  ControlChannels channels = ControlChannels::kBoth;
  double terminal_weight = 1;  // K
  double velocity_weight = 1;  // f
  double horizon_s = 5440;     // t_k
  double resolve_interval_s = 1;
  double step_s = 1;           // RK4 on (1.3) and on the Riccati equation
  double drag_m_s2 = 0;        // P_y of (1.3) (see differential_drag_m_s2)
  std::optional<double> max_accel_m_s2;  // thrust limit per channel
  bool nadir_only = false;     // u_x <= 0 only (one thruster firing toward the Earth)
  ThrustModel thrust_model = ThrustModel::kThrottled;  // on/off needs max_accel_m_s2
  SingleChannelGain single_channel_gain = SingleChannelGain::kOwnRiccati;
  // SDRE with navigation errors: predict A(ΔX*) from the estimated state (what the spacecraft
  // knows) instead of the true one.
  bool predict_from_estimate = false;
  bool controlled = true;      // false: u = 0 (the uncontrolled reference of Table 4.14)
  // true: u computed at each re-solve and held; false: u = -B^T k(t_i) ΔX(t) every step with
  // the gain of the last re-solve.
  bool hold_control = true;
  // SDRE: k(t_i) by RKF7(8) at this relative tolerance, backward along the uncontrolled flight
  // predicted by RK4 at 10 s (A between its nodes from cubic Hermite positions); unset: S1's
  // RK4 on the run's grid for both. The Riccati solution relaxes from K F over a few seconds and
  // then over the orbit's time scale, so adaptive steps grow from ~1 s to minutes.
  std::optional<double> riccati_rel_tolerance;
  // The flight and its nominal by RKF7(8) at this relative tolerance, restarted at every
  // re-solve (u is then a constant), the grid's instants from the interpolant; unset: S1's RK4
  // at step_s. Needs hold_control.
  std::optional<double> flight_rel_tolerance;
};

struct ControlSample {
  double t_s = 0;
  Eigen::Vector4d flight;     // (x, y, x', y') by (1.3) with drag and control
  Eigen::Vector4d nominal;    // (x, y, x', y') without drag and control
  Eigen::Vector2d control;    // (u_x, u_y), m/s^2
};

// What S1's tables list (their modules), in SI.
struct ContinuousControlResult {
  Eigen::Vector4d max_deviation = Eigen::Vector4d::Zero();       // |Δx'|, |Δy'|, |Δx|, |Δy| max
  Eigen::Vector4d terminal_deviation = Eigen::Vector4d::Zero();  // at t_k
  Eigen::Vector2d max_control = Eigen::Vector2d::Zero();         // |u_x|, |u_y| max
  double delta_v_m_s = 0;             // V_x = ∫ |u| dt
  double energy_difference = 0;       // E_inspector - E_target at t_k, J/kg (true ΔE)
  double energy_difference_proxy = 0; // 2 (mu/r^2) |Δx(t_k)|: what S1's |ΔE(t_k)| columns hold
  int resolves = 0;                   // Riccati solutions
};

// LQR's k(t) on the run's time grid (0, step, ..., horizon): A is constant, so one backward pass
// from k(t_k) = K F serves every re-solve of a flight and every flight with the same settings
// and radius (a campaign's navigation runs compute it once).
std::vector<Eigen::Matrix4d> lqr_gain_schedule(double r_m, double mu, const ContinuousControlSettings& settings);

// `estimate_error(i)`, when given, is added to ΔX at the i-th re-solve (navigation error).
// `lqr_schedule`, when given, is lqr_gain_schedule(r_m, mu, settings), computed beforehand.
// `nominal_start`, when given, is where the nominal begins (the designed start, the flight
// leaving from a start with navigation errors); otherwise both begin at `start`.
ContinuousControlResult run_continuous_control(
    double r_m, double mu, const Eigen::Vector4d& start, const ContinuousControlSettings& settings,
    const std::function<bool(const ControlSample&)>& on_step = {},
    const std::function<Eigen::Vector4d(int)>& estimate_error = {},
    const std::vector<Eigen::Matrix4d>* lqr_schedule = nullptr, const Eigen::Vector4d* nominal_start = nullptr);

// The deviation model's matrices in ΔX order: LQR's HCW A, and SDRE's A(ΔX*) at the predicted
// position (x, y) of the flight without control.
Eigen::Matrix4d lqr_deviation_matrix(double theta_dot_rad_s);
Eigen::Matrix4d sdre_deviation_matrix(double r_m, double theta_dot_rad_s, double x_predicted_m, double y_predicted_m);

// Table 4.13: electric thrusters for nanosatellites and the largest control acceleration each
// gives the 4.5 kg SamSat-M (thrust / mass). The BET-1mN row prints 0.02 mm/s^2 (0.7 mN / 4.5 kg
// would be 0.16); Table 4.14 uses 0.02, and so does the catalogue.
struct Thruster {
  std::string_view name;
  double thrust_N;
  double max_accel_m_s2;
};
std::span<const Thruster> thruster_catalogue();
const Thruster* find_thruster(std::string_view name);

}  // namespace orbitlab::relative
