#include "engine/relative/monte_carlo.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include <Eigen/Cholesky>

namespace orbitlab::relative {

Eigen::Matrix<double, 6, 6> table_2_7_correlation(double pp, double pv) {
  Eigen::Matrix<double, 6, 6> r = Eigen::Matrix<double, 6, 6>::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (i != j) r(i, j) = pp;
    }
    r(i, i + 3) = r(i + 3, i) = pv;
  }
  return r;
}

Eigen::Matrix<double, 6, 6> dispersion_factor(const Dispersion& d) {
  // K0 = r_ij sigma_i sigma_j; A with A A^T = K0 (S1 (2.13)). LDL^T tolerates zero variances.
  const Eigen::Matrix<double, 6, 6> k0 = d.sigma.asDiagonal() * d.correlation * d.sigma.asDiagonal();
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(k0);
  if (ldlt.info() != Eigen::Success || (ldlt.vectorD().array() < -1e-12 * (1 + k0.norm())).any()) {
    throw std::invalid_argument("the covariance K0 of the dispersion is not positive semi-definite");
  }
  const Eigen::Matrix<double, 6, 1> root = ldlt.vectorD().cwiseMax(0.0).cwiseSqrt();
  // K0 = P^T L D L^T P  =>  A = P^T L sqrt(D).
  Eigen::Matrix<double, 6, 6> l = ldlt.matrixL();
  return ldlt.transpositionsP().transpose() * (l * root.asDiagonal());
}

namespace {
// SplitMix64's finaliser (Steele, Lea, Flood 2014): a bijective 64-bit mix.
std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
}  // namespace

std::uint64_t NormalSource::next() { return mix64(state_ += 0x9e3779b97f4a7c15ULL); }

double NormalSource::uniform() {
  return (static_cast<double>(next() >> 11) + 0.5) * 0x1.0p-53;  // (0, 1), never 0 or 1
}

double NormalSource::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  for (;;) {  // Marsaglia's polar method
    const double u = 2 * uniform() - 1, v = 2 * uniform() - 1;
    const double s = u * u + v * v;
    if (s > 0 && s < 1) {
      const double f = std::sqrt(-2 * std::log(s) / s);
      spare_ = v * f;
      has_spare_ = true;
      return u * f;
    }
  }
}

std::uint64_t run_seed(std::uint64_t job_seed, int cycle, int run) {
  const std::uint64_t trial = (static_cast<std::uint64_t>(static_cast<std::uint32_t>(cycle)) << 32) |
                              static_cast<std::uint32_t>(run);
  return mix64(job_seed + mix64(trial + 0x9e3779b97f4a7c15ULL));
}

TrialOffset draw_offset(const Dispersion& d, const Eigen::Matrix<double, 6, 6>& factor, std::uint64_t seed) {
  NormalSource normal(seed);
  Vector6 beta;
  for (int k = 0; k < 6; ++k) beta[k] = normal.normal();
  TrialOffset offset;
  offset.state = factor * beta;
  offset.theta0_rad = d.sigma_theta0_rad * normal.normal();
  return offset;
}

TrialResult run_trial(const orbit::ForceModel& forces, const TargetOrbit& nominal_target,
                      const RelativeState& nominal_start, const TrialOffset& offset,
                      const PassiveFlightSettings& settings, double cap_s, bool run_to_cap) {
  TargetOrbit target = nominal_target;
  target.arg_latitude_rad += offset.theta0_rad;
  const RelativeState start{nominal_start.rho_m + offset.state.head<3>(),
                            nominal_start.rho_dot_m_s + offset.state.tail<3>()};
  PassiveFlightSettings flight = settings;
  flight.monitor_after_t_star = false;  // a trial reports t* alone
  const PassiveFlightResult r = run_passive_flight(forces, target, start, flight, cap_s, cap_s, !run_to_cap,
                                                   [](const PassiveSample&) { return true; });
  TrialResult out;
  out.offset = offset;
  out.reached = r.t_star_s.has_value();
  out.t_star_s = r.t_star_s.value_or(r.duration_s);
  out.flown_s = r.duration_s;
  return out;
}

Statistics statistics(std::vector<double> values, const std::vector<bool>& reached) {
  Statistics s;
  if (values.empty()) return s;
  const double n = static_cast<double>(values.size());
  s.mean = std::accumulate(values.begin(), values.end(), 0.0) / n;
  double squares = 0;
  for (double v : values) squares += (v - s.mean) * (v - s.mean);
  s.standard_deviation = values.size() > 1 ? std::sqrt(squares / (n - 1)) : 0;
  std::sort(values.begin(), values.end());
  s.minimum = values.front();
  s.maximum = values.back();
  const auto quantile = [&](double p) {  // nearest rank
    const auto rank = static_cast<std::size_t>(std::ceil(p * n));
    return values[std::clamp<std::size_t>(rank, 1, values.size()) - 1];
  };
  s.p05 = quantile(0.05);
  s.p25 = quantile(0.25);
  s.p50 = quantile(0.50);
  s.p75 = quantile(0.75);
  s.p95 = quantile(0.95);
  s.reached_fraction = static_cast<double>(std::count(reached.begin(), reached.end(), true)) / n;
  return s;
}

}  // namespace orbitlab::relative
