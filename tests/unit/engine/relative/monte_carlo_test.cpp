#include "engine/relative/monte_carlo.h"

#include <cmath>
#include <set>

#include <gtest/gtest.h>

namespace orbitlab::relative {
namespace {

// N(0, 1) to within 5 standard errors over 200 000 draws: mean, variance, and the tails.
TEST(NormalSource, DrawsStandardNormals) {
  NormalSource source(42);
  constexpr int kN = 200000;
  double sum = 0, squares = 0;
  int beyond_two = 0;
  for (int k = 0; k < kN; ++k) {
    const double x = source.normal();
    sum += x;
    squares += x * x;
    beyond_two += std::abs(x) > 2;
  }
  EXPECT_NEAR(sum / kN, 0, 5 / std::sqrt(kN));
  EXPECT_NEAR(squares / kN, 1, 5 * std::sqrt(2.0 / kN));
  EXPECT_NEAR(beyond_two / double(kN), 0.0455, 5 * std::sqrt(0.0455 / kN));
  NormalSource same(42);
  EXPECT_EQ(same.normal(), NormalSource(42).normal());
}

TEST(MonteCarlo, RunSeedsDifferForEveryTrialAndCycle) {
  std::set<std::uint64_t> seeds;
  for (int cycle = 0; cycle < 3; ++cycle) {
    for (int run = 0; run < 2000; ++run) seeds.insert(run_seed(7, cycle, run));
  }
  EXPECT_EQ(seeds.size(), 6000u);
  EXPECT_NE(run_seed(7, 0, 0), run_seed(8, 0, 0));
  EXPECT_EQ(run_seed(7, 1, 5), run_seed(7, 1, 5));
}

// (2.13): A A^T = K0 with K0_ij = r_ij sigma_i sigma_j, also with zero variances; Table 2.7's
// correlation pattern; and the drawn offsets have that covariance (3 % over 40 000 draws).
TEST(MonteCarlo, CorrelatedErrorsHaveTheCovarianceK0) {
  Dispersion d;
  d.sigma << 10, 10, 0, 0.1, 0.1, 0;
  d.correlation = table_2_7_correlation(0.2, 0.5);
  EXPECT_EQ(d.correlation(0, 1), 0.2);
  EXPECT_EQ(d.correlation(1, 4), 0.5);
  EXPECT_EQ(d.correlation(0, 4), 0.0);
  const Eigen::Matrix<double, 6, 6> k0 = d.sigma.asDiagonal() * d.correlation * d.sigma.asDiagonal();
  const Eigen::Matrix<double, 6, 6> a = dispersion_factor(d);
  EXPECT_LT((a * a.transpose() - k0).norm(), 1e-12 * k0.norm());
  Eigen::Matrix<double, 6, 6> sum = Eigen::Matrix<double, 6, 6>::Zero();
  constexpr int kN = 40000;
  for (int j = 0; j < kN; ++j) {
    const Vector6 x = draw_offset(d, a, run_seed(1, 0, j)).state;
    sum += x * x.transpose();
  }
  const Eigen::Matrix<double, 6, 6> empirical = sum / kN;
  for (int i : {0, 1, 3, 4}) {
    for (int j : {0, 1, 3, 4}) {
      EXPECT_NEAR(empirical(i, j), k0(i, j), 0.03 * d.sigma[i] * d.sigma[j]) << i << "," << j;
    }
  }
  EXPECT_EQ(empirical(2, 2), 0.0);
  Dispersion bad = d;
  bad.correlation = table_2_7_correlation(0.2, 0.99);
  bad.correlation(0, 3) = bad.correlation(3, 0) = 1.5;
  EXPECT_THROW(dispersion_factor(bad), std::invalid_argument);
}

TEST(MonteCarlo, StatisticsUseNearestRankQuantiles) {
  std::vector<double> v;
  for (int k = 100; k >= 1; --k) v.push_back(k);
  const Statistics s = statistics(v, std::vector<bool>(100, true));
  EXPECT_EQ(s.p05, 5);
  EXPECT_EQ(s.p50, 50);
  EXPECT_EQ(s.p95, 95);
  EXPECT_EQ(s.minimum, 1);
  EXPECT_EQ(s.maximum, 100);
  EXPECT_DOUBLE_EQ(s.mean, 50.5);
  EXPECT_NEAR(s.standard_deviation, 29.0115, 1e-4);
  EXPECT_EQ(s.reached_fraction, 1.0);
}

}  // namespace
}  // namespace orbitlab::relative
