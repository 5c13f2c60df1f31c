#pragma once
// Seed 000's orbit at t = 0 (section 2): 400 x 450 km, i 63 deg, RAAN 164 deg, argument of
// perigee 53.5 deg, at the ascending node. Shared by the engine's unit and validation tests.
#include "engine/core/constants.h"
#include "engine/core/frames.h"
#include "engine/core/kepler.h"

namespace orbitlab::testing {

inline frames::State seed000_orbit(double mu) {
  kepler::Elements el;
  const double rp = constants::kEarthEquatorialRadius_m + 400e3, ra = constants::kEarthEquatorialRadius_m + 450e3;
  el.semi_major_axis_m = 0.5 * (rp + ra);
  el.eccentricity = (ra - rp) / (ra + rp);
  el.inclination_rad = 63 * constants::kDegToRad;
  el.raan_rad = 164 * constants::kDegToRad;
  el.arg_perigee_rad = 53.5 * constants::kDegToRad;
  el.arg_latitude_rad = 0;
  const auto s = kepler::state_from_elements(el, mu);
  return {s.r_m, s.v_m_s};
}

}  // namespace orbitlab::testing
