#pragma once
// Low-precision analytic Sun and Moon (Montenbruck & Gill, "Satellite Orbits", sec. 3.3.2,
// eqs. 3.43-3.49; the same numbers as shared/data/sun_moon_lowprecision_mg.csv).
// Geocentric positions in metres, in the mean equator and equinox of date (the engine's ECI):
// ecliptic longitude + 1.3972 deg T for precession, rotated by the J2000 obliquity (the change
// of obliquity, 47" per century, is below the series' accuracy).
// Stated accuracy (M&G): Sun ~0.1-0.2 % in position (~1'), Moon a few ' and a few hundred km.

#include <Eigen/Core>

#include "engine/core/constants.h"
#include "engine/core/time.h"
#include "engine/core/kepler.h"

namespace orbitlab::environment {

struct EclipticPosition {
  double longitude_rad;  // of date
  double latitude_rad;
  double distance_m;
};

EclipticPosition sun_ecliptic(const time::JulianDate& tt);
EclipticPosition moon_ecliptic(const time::JulianDate& tt);

Eigen::Vector3d sun_position_eci(const time::JulianDate& tt);
Eigen::Vector3d moon_position_eci(const time::JulianDate& tt);

// Ecliptic (of date, J2000 obliquity) to equatorial (of date).
Eigen::Vector3d equatorial_from_ecliptic(const EclipticPosition& p);

// S1's Moon (ch. 1, model (1.2)): a two-body orbit about the Earth with mu_E + mu_M, started
// from the Moon's position at 2023-01-30 00:00. S1 does not print that state; it is taken here
// from the analytic series (position, and velocity by a +-60 s central difference), at
// 2023-01-30 00:00 TT. Positions in ECI (mean of date), metres.
class TwoBodyMoon {
 public:
  TwoBodyMoon();
  Eigen::Vector3d position_eci(const time::JulianDate& tt) const;
  // Position and velocity: the initial state when a caller integrates the Moon itself, as S1's
  // model (1.2) does.
  kepler::CartesianState state_eci(const time::JulianDate& tt) const;
  const time::JulianDate& reference_epoch_tt() const { return epoch_tt_; }

 private:
  time::JulianDate epoch_tt_;
  // The osculating orbit at the epoch, kept so that each position costs one Kepler solve.
  kepler::Elements elements_;
  double mean_anomaly0_rad_ = 0, mean_motion_rad_s_ = 0;
};

inline constexpr double kSunMu_m3_s2 = 1.32712440018e20;  // DE430
inline constexpr double kMoonMu_m3_s2 = 4.9028000661e12;  // DE430
// The two-body Moon's orbit about the Earth: mu_E + mu_M.
inline constexpr double kEarthMoonMu_m3_s2 = constants::kEarthMu_m3_s2 + kMoonMu_m3_s2;

// Perturbing acceleration of a third body on a satellite at r (both geocentric), in the form of
// S1: direct minus indirect term, a = mu_b [(r_b - r)/|r_b - r|^3 - r_b/|r_b|^3].
Eigen::Vector3d third_body_acceleration(double mu_body, const Eigen::Vector3d& r_body,
                                        const Eigen::Vector3d& r);

}  // namespace orbitlab::environment
