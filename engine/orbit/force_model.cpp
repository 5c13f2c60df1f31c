#include "engine/orbit/force_model.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

#include "engine/environment/ephemeris.h"
#include "engine/integrate/rk4.h"

namespace orbitlab::orbit {

using Eigen::Vector3d;

namespace {
const Vector3d kEarthRate(0, 0, frames::kEarthRotationRate_rad_s);
constexpr double kSunTableStep_s = 3600.0;
// The table covers at most this much (9 600 nodes, 0.23 MiB): a century-long job would
// otherwise hold 21 MB of Sun; beyond it the series is evaluated as without a table.
constexpr double kMaxSunTableSpan_s = 401 * 86400.0;
}

ForceModel::ForceModel(const ForceModelSettings& s)
    : settings_(s),
      theta0_(time::greenwich_mean_sidereal_angle_rad(s.epoch_utc)),
      // TT - UTC at the epoch: a leap second during a run shifts the ephemerides by 1 s only.
      tt_minus_utc_s_(time::tai_minus_utc_s(s.epoch_utc) + time::kTTMinusTAI_s) {
  if (s.gravity == ForceModelSettings::Gravity::kSphericalHarmonics) {
    earth_fixed_gravity_.emplace(environment::egm96_coefficients(s.degree), s.degree, s.order);
  } else {
    inertial_gravity_ = environment::make_gravity(environment::earth_gravity_settings(
        s.gravity == ForceModelSettings::Gravity::kPointMass ? environment::GravityKind::kPointMass
                                                             : environment::GravityKind::kJ2));
  }
  perturbations_ = make_perturbations(s);
  for (const auto& m : perturbations_) {
    const AccelerationModel::Needs n = m->needs();
    needs_.sun = needs_.sun || n.sun;
    needs_.moon = needs_.moon || n.moon;
    needs_.density = needs_.density || n.density;
  }
  if (needs_.density) atmosphere_ = environment::make_atmosphere(s.drag->atmosphere);
  if (s.sun_table_span_s > 0 && (needs_.sun || needs_.density)) {
    const double span = std::min(s.sun_table_span_s, kMaxSunTableSpan_s);
    const std::size_t nodes = static_cast<std::size_t>(std::ceil(span / kSunTableStep_s)) + 2;
    sun_table_.reserve(nodes);
    for (std::size_t k = 0; k < nodes; ++k) sun_table_.push_back(environment::sun_position_eci(tt_at(k * kSunTableStep_s)));
  }
  if (needs_.moon && s.moon_ephemeris == ForceModelSettings::MoonEphemeris::kTwoBodyS1) {
    two_body_moon_.emplace();
  }
}

double ForceModel::mu() const {
  return earth_fixed_gravity_ ? earth_fixed_gravity_->mu() : inertial_gravity_->mu();
}

Eigen::Matrix3d ForceModel::eci_to_ecef(double t) const {
  const double theta = rotation_angle(t);
  Eigen::Matrix3d m;
  m << std::cos(theta), std::sin(theta), 0, -std::sin(theta), std::cos(theta), 0, 0, 0, 1;
  return m;
}

Vector3d ForceModel::gravity(double t, const Vector3d& r) const {
  if (!earth_fixed_gravity_) return inertial_gravity_->acceleration(r);
  const Eigen::Matrix3d to_ecef = eci_to_ecef(t);
  return to_ecef.transpose() * earth_fixed_gravity_->acceleration(to_ecef * r);
}

double ForceModel::density_ecef(double t, const Eigen::Matrix3d& to_ecef, const Vector3d& r_ecef,
                                const Vector3d& sun_eci) const {
  return atmosphere_->density(
      {r_ecef, frames::geodetic_height_m(r_ecef), settings_.epoch_utc.plus_seconds(t), to_ecef * sun_eci});
}

ForceModel::ThirdBodies ForceModel::third_bodies(double t, bool with_moon) const {
  return bodies_at(t, with_moon, atmosphere_ != nullptr);
}

// The Sun is needed for its gravity and for the atmosphere's density (unless the caller knows it).
ForceModel::ThirdBodies ForceModel::bodies_at(double t, bool with_moon, bool sun_for_density) const {
  ThirdBodies b;
  if (!sun_for_density && !needs_.sun && !needs_.moon) return b;
  if (sun_for_density || needs_.sun) b.sun_eci = sun_eci(t);
  if (needs_.moon && with_moon) {
    const time::JulianDate tt = tt_at(t);
    b.moon_eci = two_body_moon_ ? two_body_moon_->position_eci(tt) : environment::moon_position_eci(tt);
  }
  return b;
}

Vector3d ForceModel::acceleration(double t, const Vector3d& r, const Vector3d& v,
                                  std::optional<double> known_density) const {
  if (perturbations_.empty()) return gravity(t, r);
  const ThirdBodies b = bodies_at(t, true, atmosphere_ && !known_density);
  if (atmosphere_ && known_density) return with_perturbations(t, r, v, b, *known_density);
  return acceleration(t, r, v, b);
}

Vector3d ForceModel::acceleration(double t, const Vector3d& r, const Vector3d& v, const ThirdBodies& b) const {
  if (perturbations_.empty()) return gravity(t, r);  // the two-spacecraft flight's J2 field
  double rho = 0;
  if (atmosphere_) {
    const Eigen::Matrix3d m = eci_to_ecef(t);
    rho = density_ecef(t, m, m * r, b.sun_eci);
  }
  return with_perturbations(t, r, v, b, rho);
}

Vector3d ForceModel::with_perturbations(double t, const Vector3d& r, const Vector3d& v, const ThirdBodies& b,
                                        double rho) const {
  Vector3d a = gravity(t, r);
  const AccelerationContext context{t, r, v, b.sun_eci, b.moon_eci, rho};
  for (const auto& m : perturbations_) a += m->acceleration(context);
  return a;
}

double ForceModel::density(double t, const Vector3d& r) const {
  if (!atmosphere_) return 0.0;
  return density_ecef(t, eci_to_ecef(t) * r);
}

double ForceModel::density_ecef(double t, const Vector3d& r_ecef) const {
  if (!atmosphere_) return 0.0;
  return density_ecef(t, eci_to_ecef(t), r_ecef, sun_eci(t));
}

Vector3d ForceModel::sun_eci(double t) const {
  const double node = t / kSunTableStep_s;
  if (!(node >= 0) || node + 1 >= static_cast<double>(sun_table_.size())) {
    return environment::sun_position_eci(tt_at(t));
  }
  const std::size_t k = static_cast<std::size_t>(node);
  const double fraction = node - static_cast<double>(k);
  return sun_table_[k] + fraction * (sun_table_[k + 1] - sun_table_[k]);
}

// The harmonic field is evaluated where the position already is (Earth-fixed); only the
// perturbations, written for the inertial frame, see the rotated state. One rotation per call.
Vector3d ForceModel::greenwich_acceleration(double t, const Vector3d& r, const Vector3d& v,
                                            std::optional<double> density) const {
  const Eigen::Matrix3d m = eci_to_ecef(t);
  Vector3d a = earth_fixed_gravity_ ? earth_fixed_gravity_->acceleration(r)
                                    : Vector3d(m * inertial_gravity_->acceleration(m.transpose() * r));
  if (!perturbations_.empty()) {
    const Vector3d r_eci = m.transpose() * r;
    const Vector3d v_eci = m.transpose() * (v + kEarthRate.cross(r));
    const ThirdBodies b = bodies_at(t, true, atmosphere_ && !density);
    const double rho = density ? *density : atmosphere_ ? density_ecef(t, m, r, b.sun_eci) : 0.0;
    const AccelerationContext context{t, r_eci, v_eci, b.sun_eci, b.moon_eci, rho};
    Vector3d perturbing = Vector3d::Zero();
    for (const auto& model : perturbations_) perturbing += model->acceleration(context);
    a += m * perturbing;
  }
  return a - 2 * kEarthRate.cross(v) - kEarthRate.cross(kEarthRate.cross(r));
}

double ForceModel::energy_integral(double t, const Vector3d& r, const Vector3d& v) const {
  if (!earth_fixed_gravity_) return 0.5 * v.squaredNorm() - inertial_gravity_->potential(r);
  const double h_z = r.x() * v.y() - r.y() * v.x();
  return 0.5 * v.squaredNorm() - earth_fixed_gravity_->potential(eci_to_ecef(t) * r) -
         frames::kEarthRotationRate_rad_s * h_z;
}

CenterOfMassPropagator::CenterOfMassPropagator(const ForceModel& forces, Formulation formulation,
                                               const frames::State& eci,
                                               const IntegratorSettings& integrator)
    : forces_(forces), formulation_(formulation), settings_(integrator) {
  if (formulation_ == Formulation::kInertial) {
    y_ << eci.r, eci.v;
  } else {
    const Eigen::Matrix3d m = forces_.eci_to_ecef(0);
    const Vector3d r = m * eci.r;
    y_ << r, m * eci.v - kEarthRate.cross(r);
  }
  if (settings_.kind == IntegratorSettings::Kind::kRkf78) {
    adaptive_.emplace(
        [this](const integrate::AdaptiveIntegrator::State& y,
               integrate::AdaptiveIntegrator::State& dydt, double t) {
          const State6 d = derivative(t, Eigen::Map<const State6>(y.data()));
          dydt.assign(d.data(), d.data() + 6);
        },
        0.0, integrate::AdaptiveIntegrator::State(y_.data(), y_.data() + 6),
        integrate::AdaptiveIntegrator::Settings{settings_.abs_tolerance, settings_.rel_tolerance,
                                                settings_.step_s, 0.0});
  }
}

double CenterOfMassPropagator::time() const { return adaptive_ ? adaptive_->time() : t_; }

CenterOfMassPropagator::State6 CenterOfMassPropagator::derivative(double t, const State6& y) const {
  State6 dy;
  if (formulation_ == Formulation::kInertial) {
    dy << y.tail<3>(), forces_.acceleration(t, y.head<3>(), y.tail<3>());
    return dy;
  }
  dy << y.tail<3>(), forces_.greenwich_acceleration(t, y.head<3>(), y.tail<3>());
  return dy;
}

void CenterOfMassPropagator::step(double t_limit) {
  ++steps_;
  if (adaptive_) {
    adaptive_->step(t_limit);
    return;
  }
  const double step = settings_.step_s;
  const double h = (t_limit - t_ < step * (1.0 + 1e-12)) ? t_limit - t_ : step;
  y_ = integrate::rk4_step([this](double t, const State6& y) { return derivative(t, y); }, t_, y_, h);
  t_ = (h == t_limit - t_) ? t_limit : t_ + h;
}

frames::State CenterOfMassPropagator::to_eci(double t, const State6& y) const {
  if (formulation_ == Formulation::kInertial) return {y.head<3>(), y.tail<3>()};
  const Eigen::Matrix3d mt = forces_.eci_to_ecef(t).transpose();
  const Vector3d r = y.head<3>(), v = y.tail<3>();
  return {mt * r, mt * (v + kEarthRate.cross(r))};
}

frames::State CenterOfMassPropagator::state_at(double t) const {
  if (adaptive_) {
    const auto y = t == adaptive_->time() ? adaptive_->state() : adaptive_->dense(t);
    return to_eci(t, Eigen::Map<const State6>(y.data()));
  }
  if (t != t_) throw std::logic_error("RK4 state requested off its step");
  return to_eci(t_, y_);
}

}  // namespace orbitlab::orbit
