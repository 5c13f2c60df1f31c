#pragma once
// Reference frames. Naming (Basilisk style): r_BN_N = position of B relative to N, in N.
//  - ECI: Earth-centred inertial, mean equator and equinox of date (the frame in which the seeds
//    give RAAN); nutation is not modelled, so "of date" = the mean frame.
//  - ECEF / Greenwich (S0's Y1Y2Y3): rotated from ECI by the Greenwich mean sidereal angle about
//    z; polar motion and nutation are neglected (< 20 m at LEO, far below the seeds' needs).
//  - Orbital frames of a reference body: S0's X1X2X3 (X3 radial, X2 orbit normal, X1 = X2 x X3)
//    and S1's xyz (x radial, y in the orbit plane toward the motion, z = x cross y).
// A rotating frame maps position and velocity: rho = R (r - r0), rho_dot = R (v - v0) - w x rho,
// with w the frame's angular velocity expressed in the frame.

#include <Eigen/Core>

namespace orbitlab::frames {

inline constexpr double kEarthRotationRate_rad_s = 7.292115e-5;  // WGS-84 / GOST value

struct State {
  Eigen::Vector3d r;
  Eigen::Vector3d v;
};

// A frame moving and rotating relative to a parent frame.
struct RotatingFrame {
  Eigen::Matrix3d rotation;      // parent -> frame (rows: the frame's axes in the parent)
  Eigen::Vector3d origin;        // frame origin in the parent
  Eigen::Vector3d origin_velocity;
  Eigen::Vector3d omega;         // frame angular velocity relative to the parent, in the frame

  State from_parent(const State& in_parent) const;
  State to_parent(const State& in_frame) const;
};

// ECI -> ECEF at a Greenwich sidereal angle (the Earth turns at kEarthRotationRate_rad_s).
RotatingFrame earth_fixed_frame(double greenwich_sidereal_angle_rad);

// Orbital frames attached to a body with state `reference` (in the parent frame).
RotatingFrame s0_orbital_frame(const State& reference);  // X3 radial, X2 normal
RotatingFrame s1_orbital_frame(const State& reference);  // x radial, y along track, z normal

// Geocentric latitude and east longitude (rad) and radius (m) of an Earth-fixed position.
struct Spherical {
  double latitude_rad;
  double longitude_rad;
  double radius_m;
};
Spherical spherical_from_cartesian(const Eigen::Vector3d& r);

// Geodetic coordinates on the WGS-84 ellipsoid (a = 6378137 m, f = 1/298.257223563).
struct Geodetic {
  double latitude_rad;
  double longitude_rad;
  double height_m;
};
// Bowring's inversion, two rounds: within 2e-8 m in height and 1e-14 rad in latitude from 5 km
// below the surface to beyond GEO.
Geodetic geodetic_from_ecef(const Eigen::Vector3d& r_ecef);
// The height alone (one round, the same 2e-8 m), without trigonometry: what a density model needs.
double geodetic_height_m(const Eigen::Vector3d& r_ecef);
Eigen::Vector3d ecef_from_geodetic(const Geodetic& g);

}  // namespace orbitlab::frames
