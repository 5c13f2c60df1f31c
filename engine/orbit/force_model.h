#pragma once
// Forces on a spacecraft's centre of mass — the central body's gravity plus a list of perturbing
// AccelerationModels made from the settings (acceleration_model.h) — and the propagator of its motion in either of the two
// formulations the seeds use: the inertial frame (S1) or the rotating Greenwich frame (S0, with
// the Coriolis and centrifugal terms). Settings struct + model, as elsewhere in the engine.
// Frames: ECI = mean equator and equinox of date; the Earth-fixed frame turns from it by
// theta(t) = GMST(epoch) + w_E t (UT1 = UTC; GMST's own rate differs from w_E by 1e-7 relative).

#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "engine/core/frames.h"
#include "engine/core/time.h"
#include "engine/environment/atmosphere.h"
#include "engine/environment/ephemeris.h"
#include "engine/environment/gravity.h"
#include "engine/environment/spherical_harmonics.h"
#include "engine/integrate/adaptive.h"
#include "engine/orbit/acceleration_model.h"

namespace orbitlab::orbit {

struct DragSettings {
  environment::AtmosphereSettings atmosphere;
  double cd_area_over_mass_m2_kg = 0;  // C_D A / m
};

struct ForceModelSettings {
  enum class Gravity { kPointMass, kJ2, kSphericalHarmonics };
  Gravity gravity = Gravity::kJ2;
  int degree = 16;  // spherical harmonics only
  int order = 16;
  time::JulianDate epoch_utc = time::JulianDate::normalised(time::kJulianDateJ2000, 0);
  std::optional<DragSettings> drag;
  bool sun = false;
  bool moon = false;
  // kSeries: the analytic low-precision Moon; kTwoBodyS1: S1's two-body Moon from 2023-01-30.
  enum class MoonEphemeris { kSeries, kTwoBodyS1 };
  MoonEphemeris moon_ephemeris = MoonEphemeris::kSeries;
  // > 0: the Sun's series is evaluated once an hour over [0, span] at construction and
  // interpolated linearly in between (the Sun moves 0.04 deg an hour: the chord is within
  // 7e-8 of the arc, far inside the series' own 0.01 deg), instead of at every call. The table
  // stops at 401 days (memory stays flat in duration); the series serves the rest.
  double sun_table_span_s = 0;
};

class ForceModel {
 public:
  explicit ForceModel(const ForceModelSettings& settings);

  double mu() const;
  double rotation_angle(double t) const { return theta0_ + frames::kEarthRotationRate_rad_s * t; }
  Eigen::Matrix3d eci_to_ecef(double t) const;
  // Total acceleration (gravity + drag + third bodies) in ECI at t seconds after the epoch.
  // `density`, when given, is the atmospheric density there (saves a second evaluation when the
  // caller needs it too, e.g. for the aerodynamic torque).
  Eigen::Vector3d acceleration(double t, const Eigen::Vector3d& r_eci, const Eigen::Vector3d& v_eci,
                               std::optional<double> density = std::nullopt) const;
  // The Sun's and Moon's positions at t (zero where the model does not need them): computed
  // once for several spacecraft at the same instant (formation flying) and passed below.
  struct ThirdBodies {
    Eigen::Vector3d sun_eci = Eigen::Vector3d::Zero();
    Eigen::Vector3d moon_eci = Eigen::Vector3d::Zero();
  };
  // with_moon = false leaves the Moon to a caller that integrates it (S1's two-body Moon).
  ThirdBodies third_bodies(double t, bool with_moon = true) const;
  // S1's two-body Moon when the model uses it (nullptr otherwise), and TT at t.
  const environment::TwoBodyMoon* two_body_moon() const { return two_body_moon_ ? &*two_body_moon_ : nullptr; }
  time::JulianDate tt_at(double t) const { return settings_.epoch_utc.plus_seconds(t + tt_minus_utc_s_); }
  Eigen::Vector3d acceleration(double t, const Eigen::Vector3d& r_eci, const Eigen::Vector3d& v_eci,
                               const ThirdBodies& bodies) const;
  // The energy integral the gravity field conserves: v^2/2 - U for the point-mass and J2 fields,
  // the Jacobi integral v^2/2 - U - w_E (r x v)_z for the Earth-fixed harmonic field.
  double energy_integral(double t, const Eigen::Vector3d& r_eci, const Eigen::Vector3d& v_eci) const;
  // Atmospheric density at the spacecraft (kg/m^3); 0 without drag. ECI or Earth-fixed position.
  double density(double t, const Eigen::Vector3d& r_eci) const;
  double density_ecef(double t, const Eigen::Vector3d& r_ecef) const;
  // Acceleration relative to the rotating Earth (S0's Greenwich formulation):
  // r'' = a - 2 w x r' - w x (w x r), all in the Earth-fixed frame.
  Eigen::Vector3d greenwich_acceleration(double t, const Eigen::Vector3d& r_ecef,
                                         const Eigen::Vector3d& v_ecef,
                                         std::optional<double> density = std::nullopt) const;

  std::size_t sun_table_nodes() const { return sun_table_.size(); }  // tests, memory accounting

 private:
  Eigen::Vector3d gravity(double t, const Eigen::Vector3d& r_eci) const;
  ThirdBodies bodies_at(double t, bool with_moon, bool sun_for_density) const;
  double density_ecef(double t, const Eigen::Matrix3d& to_ecef, const Eigen::Vector3d& r_ecef,
                      const Eigen::Vector3d& sun_eci) const;
  Eigen::Vector3d with_perturbations(double t, const Eigen::Vector3d& r, const Eigen::Vector3d& v,
                                     const ThirdBodies& bodies, double density) const;

  Eigen::Vector3d sun_eci(double t) const;

  ForceModelSettings settings_;
  std::vector<Eigen::Vector3d> sun_table_;  // every kSunTableStep_s from t = 0
  double theta0_;
  double tt_minus_utc_s_;
  std::unique_ptr<environment::GravityModel> inertial_gravity_;
  std::optional<environment::SphericalHarmonicGravity> earth_fixed_gravity_;
  std::unique_ptr<environment::AtmosphereModel> atmosphere_;
  std::optional<environment::TwoBodyMoon> two_body_moon_;
  std::vector<std::unique_ptr<AccelerationModel>> perturbations_;
  AccelerationModel::Needs needs_;  // of the whole list
};

enum class Formulation {
  kInertial,   // r, v in ECI (S1 (1.2))
  kGreenwich,  // r, v relative to the rotating Earth (S0 section 1)
};

struct IntegratorSettings {
  enum class Kind { kRk4, kRkf78 };
  Kind kind = Kind::kRk4;
  double step_s = 10;              // RK4 step; RKF78 initial step
  double rel_tolerance = 1e-12;    // RKF78
  double abs_tolerance = 1e-6;     // RKF78, in the state's units (m, m/s)
};

// Propagation of the centre of mass by fixed-step RK4 (the seeds' method) or adaptive RKF7(8);
// the state is exposed in ECI whatever the formulation, so the two can be compared directly.
class CenterOfMassPropagator {
 public:
  CenterOfMassPropagator(const ForceModel& forces, Formulation formulation,
                         const frames::State& eci_at_epoch, const IntegratorSettings& integrator);
  // One step toward t_limit (> time()), never beyond it. RK4 lands on t_limit when it is within
  // one step; RKF78 takes the step its error control allows.
  void step(double t_limit);
  double time() const;
  // ECI state at t within the last step (RKF78: dense output; RK4: t must be time()).
  frames::State state_at(double t) const;
  std::size_t steps() const { return steps_; }

 private:
  using State6 = Eigen::Matrix<double, 6, 1>;
  State6 derivative(double t, const State6& y) const;
  frames::State to_eci(double t, const State6& y) const;

  const ForceModel& forces_;
  Formulation formulation_;
  IntegratorSettings settings_;
  double t_ = 0;
  State6 y_;
  std::optional<integrate::AdaptiveIntegrator> adaptive_;
  std::size_t steps_ = 0;
};

}  // namespace orbitlab::orbit
