#pragma once
// Spherical-harmonic gravity field of degree N and order M from fully normalised coefficients
// (4-pi geodesy normalisation, no Condon-Shortley phase), evaluated in the Earth-fixed frame.
// Recursion: the Cunningham V/W functions (Montenbruck & Gill, "Satellite Orbits", sec. 3.2.4)
// in fully normalised form, so every quantity stays O(1) to any degree in the coefficient file
// (the unnormalised recursion over- and underflows past degree ~150). No trigonometry: the
// Cartesian position enters through x R/r^2, y R/r^2, z R/r^2 and R/r only. Each column of V and
// W is its diagonal value times one polynomial in z R/r^2 and (R/r)^2 (the recursion along a
// column is linear and the same for V and W), so the sums run once per column, not per term. The acceleration gradient
// (for variational equations) is the exact derivative of the same recursion by forward-mode
// automatic differentiation.

#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "engine/environment/gravity.h"

namespace orbitlab::environment {

struct GravityCoefficients {
  double mu_m3_s2 = 0;
  double reference_radius_m = 0;
  int max_degree = 0;
  std::vector<double> c;  // Cbar_nm at index n(n+1)/2 + m, C00 = 1, degree 1 = 0
  std::vector<double> s;  // Sbar_nm
  double cbar(int n, int m) const { return c[n * (n + 1) / 2 + m]; }
  double sbar(int n, int m) const { return s[n * (n + 1) / 2 + m]; }
};

// Parses "n,m,C,S" rows ('#' comments, one header line) up to max_degree; throws
// std::invalid_argument on malformed rows or when the file stops short of max_degree.
GravityCoefficients parse_gravity_coefficients(std::string_view csv, double mu_m3_s2,
                                               double reference_radius_m, int max_degree);

// EGM96 to degree/order 70, compiled in (engine/environment/data).
GravityCoefficients egm96_coefficients(int max_degree);
inline constexpr int kEgm96MaxDegree = 70;

class SphericalHarmonicGravity final : public GravityModel {
 public:
  // Terms n <= degree, m <= min(n, order). Throws std::invalid_argument when degree exceeds the
  // coefficients or order > degree.
  SphericalHarmonicGravity(GravityCoefficients coefficients, int degree, int order);

  // Earth-fixed position in, Earth-fixed acceleration / potential out.
  Eigen::Vector3d acceleration(const Eigen::Vector3d& r_m) const override;
  double potential(const Eigen::Vector3d& r_m) const override;
  double mu() const override { return coefficients_.mu_m3_s2; }
  // d(acceleration)/d(position), 3x3, symmetric and trace-free outside the Earth.
  Eigen::Matrix3d acceleration_gradient(const Eigen::Vector3d& r_m) const;

  int degree() const { return degree_; }
  int order() const { return order_; }

 private:
  template <class T, bool kWithPotential>
  Eigen::Matrix<T, 3, 1> evaluate(const Eigen::Matrix<T, 3, 1>& r, T* potential) const;

  // g is laid out by (k, m), k = n - m, row k contiguous in m, so the recursion fills a row of
  // every column at once (no chain of dependences along a column). A zero pad column sits
  // before m = 0 (read as g_{n+1,m-1} at m = 0, where the factor is 0).
  std::size_t g_index(int k, int m) const { return static_cast<std::size_t>(k) * g_stride_ + m + 1; }
  std::size_t t_index(int k, int m) const { return static_cast<std::size_t>(k) * t_stride_ + m; }

  GravityCoefficients coefficients_;
  int degree_;
  int order_;
  std::size_t g_stride_ = 0;      // nmax + 2 = degree + 3
  std::vector<double> diagonal_;  // d_m, m = 1..degree+1
  // g_{m+k,m} = a zt g_{m+k-1,m} - b rho^2 g_{m+k-2,m}: a, b at g_index(k, m).
  std::vector<double> step_a_, step_b_;
  // Per term (n = m + k, m) at t_index(k, m): the coefficients times the acceleration factors
  // of M&G (3.33) on columns m+1 (high), m-1 (low) and m (z), and the plain coefficients
  // (potential); zero where the term is outside degree/order. Cosine and sine apart.
  std::size_t t_stride_ = 0;  // order + 1
  std::vector<double> potential_c_, potential_s_, high_c_, high_s_, low_c_, low_s_, z_c_, z_s_;
};

}  // namespace orbitlab::environment
