#pragma once
// Physical constants used by the engine, SI units. Sources are named per constant.

namespace orbitlab::constants {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegToRad = kPi / 180.0;
inline constexpr double kRadToDeg = 180.0 / kPi;

// EGM96 / JGM-3 gravitational parameter and reference radius (shared/data README, section 1).
inline constexpr double kEarthMu_m3_s2 = 3.986004415e14;
inline constexpr double kEarthGravityRadius_m = 6378136.3;
// EGM96 J2 = -sqrt(5) * Cbar20 (shared/data README check value).
inline constexpr double kEarthJ2 = 1.0826266836e-3;

// WGS-84 equatorial radius: the reference for altitudes given at the API edge
// (S0 quotes altitudes above 6378.137 km, see spec/physics.md Part A).
inline constexpr double kEarthEquatorialRadius_m = 6378137.0;

// IAU 2012 astronomical unit.
inline constexpr double kAstronomicalUnit_m = 149597870700.0;

}  // namespace orbitlab::constants
