#pragma once
// The engine's inertial frame against the frames other tools exchange ephemerides in.
//  - The engine integrates in the mean equator and equinox of the job's epoch ("MOD" in the
//    exports): nutation is not modelled and the precession during a job (50" a year) is
//    neglected, so one constant rotation per job maps it onto the standard frames.
//  - EME2000 (the J2000 mean equator and equinox): the IAU 1976 precession (Lieske et al. 1977,
//    A&A 58, 1; Vallado, "Fundamentals of Astrodynamics", eq. 3-88) from J2000 to the epoch.
//  - GCRF: EME2000 by the constant frame bias (IERS Conventions 2010, eq. 5.21/5.33:
//    dα0 = -14.6 mas, ξ0 = -16.617 mas, η0 = -6.8192 mas), half a metre at LEO.

#include <Eigen/Core>

#include "engine/core/time.h"

namespace orbitlab::frames {

// x_MOD = P x_EME2000, with the mean of date at `tt` (Terrestrial Time).
Eigen::Matrix3d eme2000_to_mean_of_date(const time::JulianDate& tt);

// x_EME2000 = B x_GCRF.
Eigen::Matrix3d gcrf_to_eme2000();

}  // namespace orbitlab::frames
