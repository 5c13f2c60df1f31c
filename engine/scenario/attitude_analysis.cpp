#include "engine/scenario/attitude_analysis.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "engine/attitude/averaging.h"
#include "engine/attitude/linear_analysis.h"
#include "engine/attitude/passive_search.h"
#include "engine/core/constants.h"
#include "engine/integrate/rk4.h"
#include "engine/scenario/validation.h"

namespace orbitlab::scenario {

namespace {

using attitude::ControlGains;
using attitude::ControlLaw;
using attitude::GyrostatParameters;
using Eigen::Vector3d;

constexpr double kDefaultYawAlpha = 5.30e-3;  // S0 section 6

bool all_finite(const std::vector<double>& v) {
  for (double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

Vector3d as_vector(const std::vector<double>& v) { return Vector3d(v[0], v[1], v[2]); }

GyrostatParameters parameters(const AttitudeAnalysisInput& in) {
  GyrostatParameters p = attitude::seed000_gyrostat();
  if (!in.inertia_kg_m2.empty()) p.inertia_kg_m2 = as_vector(in.inertia_kg_m2);
  if (in.orbit_rate_rad_s) p.orbit_rate_rad_s = *in.orbit_rate_rad_s;
  return p;
}

// S0's gains: section 5 for law (17), section 6 for law (19); the triple-root axis is filled in
// by the synthesis.
ControlGains default_gains(ControlLaw law) {
  ControlGains k;
  if (law == ControlLaw::kLaw17) {
    k.k_omega = Vector3d(78.00, 0, 26.16);
    k.k_h = Vector3d(3.00e-4, 0, 3.00e-4);
  } else {
    k.k_omega = Vector3d(300, 300, 0);
    k.k_h = Vector3d(-0.1, 0.05, 0);
    k.k_a = Vector3d(0.055, 0.1, 0);
  }
  return k;
}

constexpr Interval kAveragingSpan_s{3600, 30 * 86400.0};
constexpr Interval kAlpha_1_s{0, 1, true, true};  // law 19's α

}  // namespace

std::vector<FieldError> validate_attitude_analysis(const AttitudeAnalysisInput& in) {
  std::vector<FieldError> errors;
  if (in.analysis != AttitudeAnalysisInput::Analysis::kLinearisation) {
    if (!in.orbit) {
      errors.push_back({"attitude_analysis.orbit", "required: the search and the averaging run the full model"});
    } else {
      // The orbit's own timing is not used: validate it with a nominal day.
      for (FieldError e : validate_orbit_scenario(*in.orbit, {86400, 60}, JobLimits{})) {
        if (e.path.rfind("orbit", 0) == 0) e.path = "attitude_analysis." + e.path;
        errors.push_back(e);
      }
    }
    require_vector3(errors, "attitude_analysis.initial_angles_deg", in.initial_angles_deg);
    require_vector3(errors, "attitude_analysis.initial_rates_deg_s", in.initial_rates_deg_s);
    require_in(errors, "attitude_analysis.averaging_span_s", in.averaging_span_s, kAveragingSpan_s, "s");
    if (in.search_partials && in.analysis != AttitudeAnalysisInput::Analysis::kPassiveSearch) {
      errors.push_back({"attitude_analysis.search_partials", "applies to ANALYSIS_PASSIVE_SEARCH only"});
    }
    return errors;
  }
  if (!in.law) {
    errors.push_back({"attitude_analysis.law", "required: LAW_17 or LAW_19"});
  } else if (*in.law != ControlLaw::kLaw17 && *in.law != ControlLaw::kLaw19) {
    errors.push_back({"attitude_analysis.law", "sections 5 and 6 analyse LAW_17 and LAW_19 only"});
  }
  require_vector3(errors, "attitude_analysis.inertia_kg_m2", in.inertia_kg_m2);
  require_vector3(errors, "attitude_analysis.k_omega", in.k_omega);
  require_vector3(errors, "attitude_analysis.k_h", in.k_h);
  require_vector3(errors, "attitude_analysis.k_a", in.k_a);
  if (in.inertia_kg_m2.size() == 3 && all_finite(in.inertia_kg_m2) &&
      require_rigid_body_inertia(errors, "attitude_analysis.inertia_kg_m2", in.inertia_kg_m2)) {
    const double i1 = in.inertia_kg_m2[0], i2 = in.inertia_kg_m2[1], i3 = in.inertia_kg_m2[2];
    if (in.law == ControlLaw::kLaw17 && !(i1 < i3 && i3 < i2)) {
      errors.push_back({"attitude_analysis.inertia_kg_m2",
                        "law 17 is designed about the equilibrium (7), stable only for I1 < I3 < I2"});
    } else if (in.law == ControlLaw::kLaw19 && !(i1 < i2)) {
      errors.push_back({"attitude_analysis.inertia_kg_m2", "the law-19 synthesis needs I1 < I2"});
    }
  }
  require_in(errors, "attitude_analysis.orbit_rate_rad_s", in.orbit_rate_rad_s, ranges::kOrbitRate_rad_s, "rad/s");
  if (in.alpha) {
    if (in.law != ControlLaw::kLaw19) {
      errors.push_back({"attitude_analysis.alpha", "applies to LAW_19 (law 17's alpha is fixed by the inertia)"});
    } else {
      require_in(errors, "attitude_analysis.alpha", *in.alpha, kAlpha_1_s, "1/s");
    }
  }
  if (in.keep_given_gains && (in.k_omega.empty() || in.k_h.empty() ||
                              (in.law == ControlLaw::kLaw19 && in.k_a.empty()))) {
    errors.push_back({"attitude_analysis.keep_given_gains", "needs all gains of the law given"});
  }
  return errors;
}

namespace {

// Sections 3 and 4 on the full model; the convergence history is in the summary.
RunOutcome run_search_or_averaging(const AttitudeAnalysisInput& in, RunControl& control) {
  using constants::kDegToRad;
  using constants::kRadToDeg;
  const orbit::ForceModel forces(force_model_settings(*in.orbit));
  const auto el = initial_elements(*in.orbit);
  const auto s0 = kepler::state_from_elements(el, forces.mu());
  attitude::FullModelSettings model;
  if (!in.inertia_kg_m2.empty()) model.inertia_kg_m2 = as_vector(in.inertia_kg_m2);
  model.orbit_rate_rad_s = in.orbit_rate_rad_s.value_or(std::sqrt(forces.mu() / std::pow(el.semi_major_axis_m, 3)));
  RunOutcome out;
  auto& m = out.summary;
  const auto history = [&m](const std::vector<double>& values, const std::string& name) {
    for (std::size_t k = 0; k < values.size(); ++k) {
      m.push_back(series_element(name + "_iteration_" + std::to_string(k), values[k], "", name + "_iteration", static_cast<int>(k)));
    }
  };
  if (in.analysis == AttitudeAnalysisInput::Analysis::kPassiveSearch) {
    attitude::PassiveSearchSettings search;
    if (in.search_partials) search.partials = *in.search_partials;
    const attitude::PassiveSearchResult r = attitude::search_passive_mode(forces, model, {s0.r_m, s0.v_m_s}, search);
    m = {{"gamma", r.angles.gamma * kRadToDeg, "deg"},   {"delta", r.angles.delta * kRadToDeg, "deg"},
         {"beta", r.angles.beta * kRadToDeg, "deg"},     {"omega1", r.omega[0] * kRadToDeg, "deg/s"},
         {"omega2", r.omega[1] * kRadToDeg, "deg/s"},    {"omega3", r.omega[2] * kRadToDeg, "deg/s"},
         {"iterations", static_cast<double>(r.iterations), ""}, flag_metric("converged", r.converged)};
    history(r.phi_history, "phi");
  } else {
    const attitude::FullModel passive(forces, model, attitude::ControlLaw::kPassive);
    const std::vector<double> a = in.initial_angles_deg.empty() ? std::vector<double>{0.06, 1.34, -0.07} : in.initial_angles_deg;
    const std::vector<double> w = in.initial_rates_deg_s.empty() ? std::vector<double>{-1.35e-5, 0.0655, 8.68e-6} : in.initial_rates_deg_s;
    attitude::Vector18 x = passive.initial_state({s0.r_m, s0.v_m_s}, attitude::Angles{a[0] * kDegToRad, a[1] * kDegToRad, a[2] * kDegToRad},
                                                 Vector3d(w[0], w[1], w[2]) * kDegToRad, Vector3d::Zero());
    const auto f = [&](double t, const attitude::Vector18& y) { return passive.derivative(t, y); };
    const double span = in.averaging_span_s.value_or(2 * 86400.0);
    std::vector<Eigen::Matrix3d> samples;
    for (double t = 0;;) {
      if (std::fmod(t, 60.0) == 0) {
        samples.push_back(attitude::FullModel::attitude_matrix(x));
        control.on_progress(t / span);
      }
      if (t >= span) break;
      if (control.stop_requested()) {
        out.status = RunStatus::kCancelled;
        return out;
      }
      x = integrate::rk4_step(f, t, x, 2.0);
      t += 2.0;
      attitude::FullModel::orthonormalise(x);
    }
    const attitude::AveragingResult r = attitude::average_attitude(samples, {0, 0, 0});
    m = {{"gamma", r.angles.gamma * kRadToDeg, "deg"}, {"delta", r.angles.delta * kRadToDeg, "deg"},
         {"beta", r.angles.beta * kRadToDeg, "deg"},
         {"polar_gamma", r.polar_angles.gamma * kRadToDeg, "deg"}, {"polar_delta", r.polar_angles.delta * kRadToDeg, "deg"},
         {"polar_beta", r.polar_angles.beta * kRadToDeg, "deg"},
         {"iterations", static_cast<double>(r.iterations), ""}, flag_metric("converged", r.converged)};
    history(r.psi_history, "psi");
  }
  control.on_progress(1.0);
  return out;
}

}  // namespace

RunOutcome run_attitude_analysis(const AttitudeAnalysisInput& in, SampleSink& sink,
                                 RunControl& control) {
  if (!validate_attitude_analysis(in).empty()) {
    throw std::invalid_argument("attitude analysis input is invalid");
  }
  sink.on_columns({});
  if (in.analysis != AttitudeAnalysisInput::Analysis::kLinearisation) {
    return run_search_or_averaging(in, control);
  }
  const GyrostatParameters p = parameters(in);
  ControlGains k = default_gains(*in.law);
  if (!in.k_omega.empty()) k.k_omega = as_vector(in.k_omega);
  if (!in.k_h.empty()) k.k_h = as_vector(in.k_h);
  if (!in.k_a.empty()) k.k_a = as_vector(in.k_a);

  RunOutcome out;
  auto& m = out.summary;
  const bool law17 = in.law == ControlLaw::kLaw17;
  if (law17) {
    const auto g = attitude::law17_triple_root_gains(p);
    if (!in.keep_given_gains) {
      k.k_h[1] = g.k_h2;
      k.k_omega[1] = g.k_omega2;
    }
    m.push_back({"triple_root_alpha", g.alpha, "1/s"});
  } else {
    const double alpha = in.alpha.value_or(kDefaultYawAlpha);
    const auto g = attitude::law19_triple_root_gains(p, alpha);
    if (!in.keep_given_gains) {
      k.k_h[2] = g.k_h3;
      k.k_omega[2] = g.k_omega3;
      k.k_a[2] = g.k_a3;
    }
    m.push_back({"triple_root_alpha", alpha, "1/s"});
  }
  // The gains by axis (1..3), as the preprint's tables list them.
  for (int axis = 0; axis < 3; ++axis) {
    const std::string n = std::to_string(axis + 1);
    m.push_back(series_element("k_omega" + n, k.k_omega[axis], "N m s", "k_omega", axis + 1));
    m.push_back(series_element("k_h" + n, k.k_h[axis], "1/s", "k_h", axis + 1));
    if (!law17) m.push_back(series_element("k_a" + n, k.k_a[axis], "N m", "k_a", axis + 1));
  }
  m.push_back({"orbit_rate", p.orbit_rate_rad_s, "rad/s"});

  const auto law = attitude::make_control_law(law17 ? ControlLaw::kLaw17 : ControlLaw::kLaw19, k);
  const attitude::Vector9 x0 = law17 ? attitude::equilibrium_7(p) : attitude::equilibrium_20(p);
  attitude::Vector9 steps;
  steps << Vector3d::Constant(1e-6 * p.orbit_rate_rad_s), Vector3d::Constant(1e-6), Vector3d::Constant(1e-3);
  const attitude::Matrix9 j = attitude::numerical_jacobian(
      [&](const attitude::Vector9& x) { return attitude::simplified_derivative(p, *law, x); }, x0, steps);
  const auto& z1 = law17 ? attitude::kLaw17Z1 : attitude::kLaw19Z1;
  const auto& z2 = law17 ? attitude::kLaw17Z2 : attitude::kLaw19Z2;
  const attitude::Subsystems numeric = attitude::extract_subsystems(j, z1, z2);
  const attitude::Subsystems closed =
      law17 ? attitude::law17_closed_form(p, k) : attitude::law19_closed_form(p, k);
  m.push_back({"jacobian_vs_closed_form_q1", (numeric.q1 - closed.q1).norm() / closed.q1.norm(), "1"});
  m.push_back({"jacobian_vs_closed_form_q2", (numeric.q2 - closed.q2).norm() / closed.q2.norm(), "1"});
  m.push_back({"subsystem_coupling", attitude::coupling(j, z1, z2), "1/s"});

  const auto roots1 = attitude::eigenvalues(closed.q1);
  const auto roots2 = attitude::eigenvalues(closed.q2);
  const auto all9 = attitude::eigenvalues(j);
  m.push_back({"stability_degree_q1", attitude::stability_degree(roots1), "1/s"});
  m.push_back({"stability_degree_q2", attitude::stability_degree(roots2), "1/s"});
  m.push_back({"stability_degree", attitude::stability_degree(all9), "1/s"});
  // The roots of each subsystem, numbered from 1: its real and imaginary parts as two series.
  const auto add_roots = [&m](const std::string& subsystem, const auto& roots) {
    for (std::size_t r = 0; r < roots.size(); ++r) {
      const std::string root = subsystem + "_root" + std::to_string(r + 1);
      const int index = static_cast<int>(r + 1);
      m.push_back(series_element(root + "_re", roots[r].real(), "1/s", subsystem + "_root_re", index));
      m.push_back(series_element(root + "_im", roots[r].imag(), "1/s", subsystem + "_root_im", index));
    }
  };
  add_roots("q1", roots1);
  add_roots("q2", roots2);
  control.on_progress(1.0);
  return out;
}

}  // namespace orbitlab::scenario
