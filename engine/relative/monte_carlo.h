#pragma once
// S1 section 2.4: Monte Carlo of passive inspection flight with dispersed initial conditions —
// independent normal errors (Tables 2.5/2.6) or correlated ones, P0 = A beta + B with A A^T = K0,
// K0_ij = r_ij sqrt(D_i D_j) (2.13, Table 2.7) — and a dispersed theta_0.
// Reproducible: run j of cycle c draws from its own generator seeded by (job seed, c, j), so a
// run's result does not depend on which runs precede it or on the thread that computes it.
// Normal variates come from SplitMix64 + the Marsaglia polar method, written out here so that
// the numbers are the same with every standard library.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "engine/relative/passive_flight.h"

namespace orbitlab::relative {

using Vector6 = Eigen::Matrix<double, 6, 1>;

// One cycle of trials: the standard deviations of (x, y, z [m], x', y', z' [m/s]) about the
// nominal start, their correlation matrix, and the standard deviation of theta_0.
struct Dispersion {
  Vector6 sigma = Vector6::Zero();
  Eigen::Matrix<double, 6, 6> correlation = Eigen::Matrix<double, 6, 6>::Identity();
  double sigma_theta0_rad = 0;
};

// Table 2.7's correlation pattern: r = position_position among x, y, z; position_velocity
// between each coordinate and its own rate; 0 elsewhere (velocities uncorrelated).
Eigen::Matrix<double, 6, 6> table_2_7_correlation(double position_position, double position_velocity);

// Throws std::invalid_argument when K0 is not positive semi-definite (no A exists).
Eigen::Matrix<double, 6, 6> dispersion_factor(const Dispersion& d);

class NormalSource {
 public:
  explicit NormalSource(std::uint64_t seed) : state_(seed) {}
  double uniform();  // in (0, 1)
  double normal();   // N(0, 1)

 private:
  std::uint64_t next();
  std::uint64_t state_;
  bool has_spare_ = false;
  double spare_ = 0;
};

std::uint64_t run_seed(std::uint64_t job_seed, int cycle, int run);

struct TrialOffset {
  Vector6 state = Vector6::Zero();  // added to the nominal (rho0, rho0')
  double theta0_rad = 0;
};
TrialOffset draw_offset(const Dispersion& d, const Eigen::Matrix<double, 6, 6>& factor, std::uint64_t seed);

struct TrialResult {
  TrialOffset offset;
  double t_star_s = 0;  // the cap when (1.5) held to the end
  bool reached = false;
  double flown_s = 0;   // how long the flight was propagated
};

// One trial: the nominal target at theta_0 + offset, the nominal relative start (designed for
// the nominal theta_0) + offset, passive flight to t* or the cap.
// run_to_cap: go on to the cap after (1.5) breaks (t* is the same; the cost is the full flight).
TrialResult run_trial(const orbit::ForceModel& forces, const TargetOrbit& nominal_target,
                      const RelativeState& nominal_start, const TrialOffset& offset,
                      const PassiveFlightSettings& settings, double cap_s, bool run_to_cap = false);

struct Statistics {
  double mean = 0, standard_deviation = 0, minimum = 0, maximum = 0;
  double p05 = 0, p25 = 0, p50 = 0, p75 = 0, p95 = 0;  // empirical quantiles (nearest rank)
  double reached_fraction = 0;
};
Statistics statistics(std::vector<double> values, const std::vector<bool>& reached);

}  // namespace orbitlab::relative
