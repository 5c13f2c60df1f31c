#include "engine/scenario/attitude_scenario.h"

#include <array>
#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

#include "engine/attitude/full_model.h"
#include "engine/attitude/linear_analysis.h"
#include "engine/core/constants.h"
#include "engine/integrate/rk4.h"
#include "engine/orbit/greenwich_track.h"
#include "engine/scenario/validation.h"

namespace orbitlab::scenario {

namespace {

using attitude::Angles;
using attitude::ControlGains;
using Eigen::Vector3d;
using constants::kDegToRad;
using constants::kRadToDeg;
using Law = AttitudeScenarioInput::Law;
using Model = AttitudeScenarioInput::Model;

// S0 section 4: the averaged A0 (gamma, delta, beta).
constexpr double kSeed000A0Deg[3] = {-0.002, 0.801, -0.005};

bool valid3(const std::vector<double>& v) {
  if (v.size() != 3) return false;
  for (double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}
Vector3d vec(const std::vector<double>& v) { return Vector3d(v[0], v[1], v[2]); }

attitude::GyrostatParameters parameters(const AttitudeScenarioInput& in, double omega0) {
  attitude::GyrostatParameters p{Vector3d(2600, 11100, 10900), omega0};
  if (!in.inertia_kg_m2.empty()) p.inertia_kg_m2 = vec(in.inertia_kg_m2);
  return p;
}

ControlGains gains_for(const AttitudeScenarioInput& in, const attitude::GyrostatParameters& p) {
  ControlGains k;
  k.xi = in.xi.value_or(0.01);
  if (in.law == Law::kLaw17) {
    const auto pitch = attitude::law17_triple_root_gains(p);
    k.k_h = Vector3d(3.00e-4, pitch.k_h2, 3.00e-4);
    k.k_omega = Vector3d(78.00, pitch.k_omega2, 26.16);
  } else if (in.law == Law::kLaw19) {
    const auto yaw = attitude::law19_triple_root_gains(p, 5.30e-3);
    k.k_h = Vector3d(-0.1, 0.05, yaw.k_h3);
    k.k_omega = Vector3d(300, 300, yaw.k_omega3);
    k.k_a = Vector3d(0.055, 0.1, yaw.k_a3);
  }
  if (!in.k_omega.empty()) k.k_omega = vec(in.k_omega);
  if (!in.k_h.empty()) k.k_h = vec(in.k_h);
  if (!in.k_a.empty()) k.k_a = vec(in.k_a);
  return k;
}

// RK4 from t to t_sample in steps of at most `step` (the last one shortened to land on the
// sample), polling for cancellation every step; `after_step` may project the state (B rows).
// Returns false when cancelled.
template <class State, class Derivative, class AfterStep>
bool advance_to_sample(double& t, double t_sample, double step, State& x, const Derivative& f,
                       const RunControl& control, const AfterStep& after_step) {
  while (t < t_sample) {
    if (control.stop_requested()) return false;
    const double h = (t_sample - t < step * (1.0 + 1e-12)) ? t_sample - t : step;
    try {
      x = integrate::rk4_step(f, t, x, h);
    } catch (const std::domain_error& e) {
      throw std::runtime_error("stopped at t = " + std::to_string(t) + " s: " + e.what());
    }
    t = (h == t_sample - t) ? t_sample : t + h;
    after_step(x);
    if (!x.allFinite()) throw std::runtime_error("state became non-finite at t = " + std::to_string(t) + " s");
  }
  return true;
}

constexpr Interval kXi_1_s{0, 10, true, true};    // the laws' ξ of (15)-(19)
constexpr Interval kStep_s{0, 30, true, false};

Angles angles_deg(const std::vector<double>& v) {
  return v.empty() ? Angles{0, 0, 0} : Angles{v[0] * kDegToRad, v[1] * kDegToRad, v[2] * kDegToRad};
}

}  // namespace

std::vector<FieldError> validate_attitude_scenario(const AttitudeScenarioInput& in,
                                                   const JobTiming& timing, const JobLimits& limits) {
  std::vector<FieldError> errors;
  if (in.model == Model::kFull) {
    if (!in.orbit) {
      errors.push_back({"attitude.orbit", "required for the full model (the centre of mass)"});
      validate_timing(timing, limits, errors);
    } else {
      for (FieldError e : validate_orbit_scenario(*in.orbit, timing, limits)) {
        if (e.path.rfind("orbit", 0) == 0) e.path = "attitude." + e.path;
        errors.push_back(e);
      }
    }
  } else {
    validate_timing(timing, limits, errors);
    if (in.law == Law::kLaw11) {
      errors.push_back({"attitude.law", "LAW_11 needs the full model (its A0 comes from the full passive motion)"});
    }
    if (!in.orbit_rate_rad_s && !in.orbit) {
      errors.push_back({"attitude.orbit_rate_rad_s", "the simplified model needs omega_0 (or an orbit)"});
    }
  }
  for (const auto& [v, path] : {std::pair{&in.k_omega, "attitude.k_omega"}, {&in.k_h, "attitude.k_h"}, {&in.k_a, "attitude.k_a"},
                                 {&in.a0_angles_deg, "attitude.a0_angles_deg"}, {&in.initial_angles_deg, "attitude.initial_angles_deg"},
                                 {&in.initial_rates_deg_s, "attitude.initial_rates_deg_s"},
                                 {&in.initial_wheel_momentum_n_m_s, "attitude.initial_wheel_momentum_n_m_s"},
                                 {&in.inertia_kg_m2, "attitude.inertia_kg_m2"}}) {
    require_vector3(errors, path, *v);
  }
  if (valid3(in.inertia_kg_m2)) require_rigid_body_inertia(errors, "attitude.inertia_kg_m2", in.inertia_kg_m2);
  if (valid3(in.initial_angles_deg)) {
    require(errors, "attitude.initial_angles_deg", std::abs(in.initial_angles_deg[2]) < 89,
            "beta must stay within (-89, 89) deg (the angles are singular at 90)");
  }
  require_in(errors, "attitude.xi", in.xi, kXi_1_s, "1/s");
  require(errors, "attitude.max_wheel_momentum_n_m_s", !in.max_wheel_momentum_n_m_s || *in.max_wheel_momentum_n_m_s > 0, "must be positive");
  require(errors, "attitude.max_wheel_torque_n_m", !in.max_wheel_torque_n_m || *in.max_wheel_torque_n_m > 0, "must be positive");
  if (in.step_s && !kStep_s.contains(*in.step_s)) {
    errors.push_back({"attitude.step_s", "must be in " + kStep_s.text() + " s (the fastest closed-loop roots need it)"});
  }
  require_in(errors, "attitude.orbit_rate_rad_s", in.orbit_rate_rad_s, ranges::kOrbitRate_rad_s, "rad/s");
  const double step = in.step_s.value_or(kDefaultAttitudeStep_s);
  if (std::isfinite(timing.duration_s) && step > 0 && timing.duration_s / step > limits.max_integration_steps) {
    errors.push_back({"attitude.step_s", "gives too many integration steps for the server limit"});
  }
  return errors;
}

std::vector<ColumnInfo> attitude_columns(Model model) {
  std::vector<ColumnInfo> c = {{"gamma", "deg"},   {"delta", "deg"},   {"beta", "deg"},
                               {"omega1", "deg/s"}, {"omega2", "deg/s"}, {"omega3", "deg/s"},
                               {"h1", "N m s"},     {"h2", "N m s"},     {"h3", "N m s"},
                               {"h_norm", "N m s"}, {"m1", "N m"},       {"m2", "N m"},
                               {"m3", "N m"}};
  if (model == Model::kFull) {
    c.push_back({"altitude", "km"});
    // The attitude quaternion (Hamilton, scalar last; the AEM turns it into EME2000 or GCRF): it
    // turns mean-of-epoch inertial components into body components, x_body = R(q)^T x_inertial.
    for (const char* name : {"q1", "q2", "q3", "q4"}) c.push_back({name, "1"});
    // The centre of mass in the same inertial frame (what the CZML and a globe need).
    for (const char* name : {"x", "y", "z"}) c.push_back({name, "km"});
    for (const char* name : {"vx", "vy", "vz"}) c.push_back({name, "km/s"});
  }
  return c;
}

RunOutcome run_attitude_scenario(const AttitudeScenarioInput& in, const JobTiming& timing,
                                 SampleSink& sink, RunControl& control) {
  if (!validate_attitude_scenario(in, timing, JobLimits::unbounded()).empty()) {
    throw std::invalid_argument("attitude scenario input is invalid");
  }
  const double step = in.step_s.value_or(kDefaultAttitudeStep_s);
  const auto columns = attitude_columns(in.model);
  sink.on_columns(columns);

  std::optional<orbit::ForceModel> forces;
  frames::State orbit0{};
  double omega0 = in.orbit_rate_rad_s.value_or(0);
  if (in.orbit) {
    orbit::ForceModelSettings force_settings = force_model_settings(*in.orbit);
    force_settings.sun_table_span_s = timing.duration_s;
    forces.emplace(force_settings);
    const auto el = initial_elements(*in.orbit);
    const auto s = kepler::state_from_elements(el, forces->mu());
    orbit0 = {s.r_m, s.v_m_s};
    // S0: omega_0 is the mean motion at the initial moment.
    if (!in.orbit_rate_rad_s) omega0 = std::sqrt(forces->mu() / std::pow(el.semi_major_axis_m, 3));
  }
  const attitude::GyrostatParameters p = parameters(in, omega0);
  const ControlGains gains = gains_for(in, p);
  const Angles angles0 = angles_deg(in.initial_angles_deg);
  const Vector3d rates0 = in.initial_rates_deg_s.empty() ? Vector3d(0, omega0, 0)
                                                         : Vector3d(vec(in.initial_rates_deg_s) * kDegToRad);
  const Vector3d h0 = in.initial_wheel_momentum_n_m_s.empty() ? Vector3d::Zero()
                                                              : vec(in.initial_wheel_momentum_n_m_s);

  double max_h = 0, steady_gamma = 0, steady_beta = 0, steady_delta_lo = INFINITY, steady_delta_hi = -INFINITY;
  std::vector<double> row(columns.size());
  RunOutcome outcome;
  Angles last_angles{};
  Vector3d last_h = h0;

  const auto record = [&](double t, const Angles& a, const Vector3d& omega, const Vector3d& h,
                          const Vector3d& m, double altitude_km, const Eigen::Quaterniond& q,
                          const frames::State& eci) {
    row = {a.gamma * kRadToDeg, a.delta * kRadToDeg, a.beta * kRadToDeg, omega[0] * kRadToDeg,
           omega[1] * kRadToDeg, omega[2] * kRadToDeg, h[0], h[1], h[2], h.norm(), m[0], m[1], m[2]};
    if (in.model == Model::kFull) {
      row.insert(row.end(), {altitude_km, q.x(), q.y(), q.z(), q.w(), eci.r.x() / 1e3, eci.r.y() / 1e3, eci.r.z() / 1e3,
                             eci.v.x() / 1e3, eci.v.y() / 1e3, eci.v.z() / 1e3});
    }
    sink.on_sample(t, row);
    max_h = std::max(max_h, h.norm());
    if (t >= 0.5 * timing.duration_s) {  // the second half: steady state after the transient
      steady_gamma = std::max(steady_gamma, std::abs(a.gamma) * kRadToDeg);
      steady_beta = std::max(steady_beta, std::abs(a.beta) * kRadToDeg);
      steady_delta_lo = std::min(steady_delta_lo, a.delta * kRadToDeg);
      steady_delta_hi = std::max(steady_delta_hi, a.delta * kRadToDeg);
    }
    last_angles = a;
    last_h = h;
    control.on_progress(t / timing.duration_s);
  };

  const auto times = sample_times(timing);
  if (in.model == Model::kFull) {
    attitude::FullModelSettings settings;
    settings.inertia_kg_m2 = p.inertia_kg_m2;
    settings.gains = gains;
    settings.orbit_rate_rad_s = omega0;
    if (in.law == Law::kLaw11) {
      settings.reference_a0 = in.a0_angles_deg.empty()
                                  ? Angles{kSeed000A0Deg[0] * kDegToRad, kSeed000A0Deg[1] * kDegToRad, kSeed000A0Deg[2] * kDegToRad}
                                  : angles_deg(in.a0_angles_deg);
    }
    settings.limits.max_momentum_n_m_s = in.max_wheel_momentum_n_m_s;
    settings.limits.max_torque_n_m = in.max_wheel_torque_n_m;
    const attitude::FullModel model(*forces, settings, in.law);
    const attitude::Vector18 x0 = model.initial_state(orbit0, angles0, rates0, h0);
    Eigen::Quaterniond last_q(model.body_to_inertial(0, x0));
    if (last_q.w() < 0) last_q.coeffs() = -last_q.coeffs();
    const auto record_full = [&](double t, const attitude::OrbitPoint& point, const attitude::Vector12& y) {
      const attitude::FullModelOutputs o = model.outputs(point, y);
      Eigen::Quaterniond q(model.body_to_inertial(t, y));
      // q and -q are one attitude; keep the sign nearest the previous sample so that the AEM
      // is continuous (an orbitally oriented body turns once per orbit in inertial space).
      if (q.coeffs().dot(last_q.coeffs()) < 0) q.coeffs() = -q.coeffs();
      last_q = q;
      // point is relative to the rotating Earth: r_I = M^T r, v_I = M^T (v + w_E x r).
      const Eigen::Matrix3d to_eci = forces->eci_to_ecef(t).transpose();
      const frames::State eci{to_eci * point.r,
                              to_eci * (point.v + Vector3d(0, 0, frames::kEarthRotationRate_rad_s).cross(point.r))};
      record(t, o.angles, o.omega, o.h, o.control_torque,
             (point.r.norm() - constants::kEarthEquatorialRadius_m) / 1e3, q.normalized(), eci);
    };
    const auto orthonormalise = [](auto& y) { attitude::FullModel::orthonormalise(y); };
    double t = 0;
    if (!in.orbit->adaptive) {
      // S0's single RK4 of the coupled 18-dimensional system.
      attitude::Vector18 x = x0;
      const auto f = [&](double t, const attitude::Vector18& y) { return model.derivative(t, y); };
      for (double t_sample : times) {
        if (!advance_to_sample(t, t_sample, step, x, f, control, orthonormalise)) {
          outcome.status = RunStatus::kCancelled;
          return outcome;
        }
        record_full(t_sample, model.orbit_point(t, x.head<3>(), x.segment<3>(3)), x.tail<12>());
      }
    } else {
      // Multi-rate: the centre of mass on its own adaptive RKF7(8) step (its motion is smooth
      // over many attitude steps; it does not depend on the attitude), read between its steps
      // by quintic Hermite interpolation, and the rotational motion on the seeds' RK4 at
      // attitude.step_s. Each instant the RK4 asks for (t, t + h/2, t + h) costs one
      // interpolation and one density; the 16x16 field is evaluated 3x less often (13 calls per
      // ~100 s orbit step against 4 per 10 s attitude step).
      integrate::EmbeddedRk78Settings orbit_settings;
      orbit_settings.rel_tolerance = in.orbit->rel_tolerance.value_or(kDefaultRelTolerance);
      orbit_settings.abs_tolerance = 1e-9;  // metres and m/s: below what the relative one asks
      orbit_settings.initial_step = in.orbit->step_s.value_or(kDefaultOrbitStep_s);
      orbit::GreenwichTrack track(*forces, x0.head<6>(), orbit_settings);
      // The last two instants asked for: RK4 asks for t + h/2 twice and for t + h again as the
      // next step's t. Times only grow, so the current orbit step always holds the next one.
      std::array<std::pair<double, attitude::OrbitPoint>, 2> recent{};
      int recent_count = 0, recent_next = 0;
      const auto orbit_at = [&](double tau) -> const attitude::OrbitPoint& {
        for (int k = 0; k < recent_count; ++k) {
          if (recent[k].first == tau) return recent[k].second;
        }
        Eigen::Vector3d r, v;
        track.at(tau, r, v);
        auto& slot = recent[recent_next];
        recent_next = (recent_next + 1) % 2;
        recent_count = std::min(recent_count + 1, 2);
        slot = {tau, model.orbit_point(tau, r, v)};
        return slot.second;
      };
      attitude::Vector12 y = x0.tail<12>();
      const auto f = [&](double tau, const attitude::Vector12& state) {
        return model.attitude_derivative(orbit_at(tau), state);
      };
      for (double t_sample : times) {
        if (!advance_to_sample(t, t_sample, step, y, f, control, orthonormalise)) {
          outcome.status = RunStatus::kCancelled;
          return outcome;
        }
        record_full(t_sample, orbit_at(t), y);
      }
    }
  } else {
    // Law 11 needs the full model (validation says so): the simplified model runs the others.
    const auto law = attitude::make_control_law(in.law, gains);
    attitude::Vector9 x;
    x << rates0, angles0.gamma, angles0.delta, angles0.beta, h0;
    const auto f = [&](double, const attitude::Vector9& y) { return attitude::simplified_derivative(p, *law, y); };
    double t = 0;
    for (double t_sample : times) {
      if (!advance_to_sample(t, t_sample, step, x, f, control, [](attitude::Vector9&) {})) {
        outcome.status = RunStatus::kCancelled;
        return outcome;
      }
      const Vector3d m = law->drives_wheels() ? attitude::control_torque(*law, p, x) : Vector3d::Zero();
      record(t_sample, {x[3], x[4], x[5]}, x.head<3>(), x.tail<3>(), m, 0, Eigen::Quaterniond::Identity(),
             {Vector3d::Zero(), Vector3d::Zero()});  // no orbit: the columns are not written
    }
  }
  outcome.summary = {
      {"final_gamma", last_angles.gamma * kRadToDeg, "deg"},
      {"final_delta", last_angles.delta * kRadToDeg, "deg"},
      {"final_beta", last_angles.beta * kRadToDeg, "deg"},
      {"final_wheel_momentum", last_h.norm(), "N m s"},
      {"max_wheel_momentum", max_h, "N m s"},
      {"steady_max_abs_gamma", steady_gamma, "deg"},
      {"steady_max_abs_beta", steady_beta, "deg"},
      {"steady_delta_range", steady_delta_hi - steady_delta_lo, "deg"},
      {"orbit_rate", omega0, "rad/s"},
  };
  return outcome;
}

}  // namespace orbitlab::scenario
