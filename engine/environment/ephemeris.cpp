#include "engine/environment/ephemeris.h"

#include <cmath>

#include "engine/core/constants.h"
#include "engine/core/kepler.h"

namespace orbitlab::environment {

namespace {

using constants::kDegToRad;
constexpr double kArcsec = kDegToRad / 3600.0;
constexpr double kObliquityJ2000_rad = 23.43929111 * kDegToRad;
constexpr double kPrecessionInLongitude_deg_per_century = 1.3972;

}  // namespace

// M&G (3.43)-(3.45).
EclipticPosition sun_ecliptic(const time::JulianDate& tt) {
  const double t = time::julian_centuries_tt(tt);
  const double m = (357.5256 + 35999.049 * t) * kDegToRad;
  const double longitude = (282.9400 + kPrecessionInLongitude_deg_per_century * t) * kDegToRad + m +
                           (6892.0 * std::sin(m) + 72.0 * std::sin(2 * m)) * kArcsec;
  const double distance_km = 149.619e6 - 2.499e6 * std::cos(m) - 0.021e6 * std::cos(2 * m);
  return {longitude, 0.0, distance_km * 1e3};
}

// M&G (3.47)-(3.49).
EclipticPosition moon_ecliptic(const time::JulianDate& tt) {
  const double t = time::julian_centuries_tt(tt);
  const double L0 = (218.31617 + 481266.48368 * t) * kDegToRad;  // J2000 equinox
  const double l = (134.96292 + 477198.86753 * t) * kDegToRad;
  const double lp = (357.52543 + 35999.04944 * t) * kDegToRad;
  const double F = (93.27283 + 483202.01873 * t) * kDegToRad;
  const double D = (297.85027 + 445267.11135 * t) * kDegToRad;
  const double dlon =
      (22640 * std::sin(l) + 769 * std::sin(2 * l) - 4586 * std::sin(l - 2 * D) +
       2370 * std::sin(2 * D) - 668 * std::sin(lp) - 412 * std::sin(2 * F) -
       212 * std::sin(2 * l - 2 * D) - 206 * std::sin(l + lp - 2 * D) + 192 * std::sin(l + 2 * D) -
       165 * std::sin(lp - 2 * D) + 148 * std::sin(l - lp) - 125 * std::sin(D) -
       110 * std::sin(l + lp) - 55 * std::sin(2 * F - 2 * D)) *
      kArcsec;
  const double latitude =
      18520 * kArcsec * std::sin(F + dlon + (412 * std::sin(2 * F) + 541 * std::sin(lp)) * kArcsec) +
      (-526 * std::sin(F - 2 * D) + 44 * std::sin(l + F - 2 * D) - 31 * std::sin(-l + F - 2 * D) -
       25 * std::sin(-2 * l + F) - 23 * std::sin(lp + F - 2 * D) + 21 * std::sin(-l + F) +
       11 * std::sin(-lp + F - 2 * D)) *
          kArcsec;
  const double distance_km = 385000 - 20905 * std::cos(l) - 3699 * std::cos(2 * D - l) -
                             2956 * std::cos(2 * D) - 570 * std::cos(2 * l) +
                             246 * std::cos(2 * l - 2 * D) - 205 * std::cos(lp - 2 * D) -
                             171 * std::cos(l + 2 * D) - 152 * std::cos(l + lp - 2 * D);
  const double longitude = L0 + dlon + kPrecessionInLongitude_deg_per_century * t * kDegToRad;
  return {longitude, latitude, distance_km * 1e3};
}

Eigen::Vector3d equatorial_from_ecliptic(const EclipticPosition& p) {
  const double cb = std::cos(p.latitude_rad), sb = std::sin(p.latitude_rad);
  const double cl = std::cos(p.longitude_rad), sl = std::sin(p.longitude_rad);
  const double ce = std::cos(kObliquityJ2000_rad), se = std::sin(kObliquityJ2000_rad);
  return p.distance_m * Eigen::Vector3d(cb * cl, cb * sl * ce - sb * se, cb * sl * se + sb * ce);
}

Eigen::Vector3d sun_position_eci(const time::JulianDate& tt) {
  return equatorial_from_ecliptic(sun_ecliptic(tt));
}

Eigen::Vector3d moon_position_eci(const time::JulianDate& tt) {
  return equatorial_from_ecliptic(moon_ecliptic(tt));
}

TwoBodyMoon::TwoBodyMoon() : epoch_tt_(time::julian_date({2023, 1, 30, 0, 0, 0})) {
  const Eigen::Vector3d r0 = moon_position_eci(epoch_tt_);
  const Eigen::Vector3d v0 = (moon_position_eci(epoch_tt_.plus_seconds(60)) - moon_position_eci(epoch_tt_.plus_seconds(-60))) / 120.0;
  elements_ = kepler::elements_from_state({r0, v0}, kEarthMoonMu_m3_s2);
  mean_anomaly0_rad_ = kepler::mean_from_true_anomaly(elements_.true_anomaly_rad, elements_.eccentricity);
  mean_motion_rad_s_ = std::sqrt(kEarthMoonMu_m3_s2 / std::pow(elements_.semi_major_axis_m, 3));
}

kepler::CartesianState TwoBodyMoon::state_eci(const time::JulianDate& tt) const {
  const double dt = ((tt.day - epoch_tt_.day) + (tt.fraction - epoch_tt_.fraction)) * time::kSecondsPerDay;
  kepler::Elements el = elements_;
  el.true_anomaly_rad = kepler::wrap_two_pi(
      kepler::true_from_mean_anomaly(mean_anomaly0_rad_ + mean_motion_rad_s_ * dt, el.eccentricity));
  el.arg_latitude_rad = kepler::wrap_two_pi(el.arg_perigee_rad + el.true_anomaly_rad);
  return kepler::state_from_elements(el, kEarthMoonMu_m3_s2);
}

Eigen::Vector3d TwoBodyMoon::position_eci(const time::JulianDate& tt) const { return state_eci(tt).r_m; }

Eigen::Vector3d third_body_acceleration(double mu, const Eigen::Vector3d& r_body,
                                        const Eigen::Vector3d& r) {
  const Eigen::Vector3d d = r_body - r;
  return mu * (d / std::pow(d.norm(), 3) - r_body / std::pow(r_body.norm(), 3));
}

}  // namespace orbitlab::environment
