#pragma once
// Seed 001's target orbits: the 500 km circular orbit of fig 2.14, Molniya (Table 2.3) and the
// GTO (Table 2.4), at a given initial argument of latitude theta_0.
#include "engine/core/constants.h"
#include "engine/relative/inspection.h"

namespace orbitlab::testing {

inline relative::TargetOrbit s1_circular_500km(double theta0_deg) {
  relative::TargetOrbit o;
  o.perigee_altitude_m = 500e3;
  o.inclination_rad = 51.6 * constants::kDegToRad;
  o.arg_latitude_rad = theta0_deg * constants::kDegToRad;
  return o;
}

inline relative::TargetOrbit s1_molniya(double theta0_deg) {
  relative::TargetOrbit o;
  o.perigee_altitude_m = 497e3;
  o.eccentricity = 0.74;
  o.inclination_rad = 63.4 * constants::kDegToRad;
  o.arg_perigee_rad = 270 * constants::kDegToRad;
  o.arg_latitude_rad = theta0_deg * constants::kDegToRad;
  return o;
}

inline relative::TargetOrbit s1_gto(double theta0_deg) {
  relative::TargetOrbit o;
  o.perigee_altitude_m = 200e3;
  o.eccentricity = 0.73;
  o.inclination_rad = 51.6 * constants::kDegToRad;
  o.arg_latitude_rad = theta0_deg * constants::kDegToRad;
  return o;
}

}  // namespace orbitlab::testing
