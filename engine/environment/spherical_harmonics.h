#pragma once
// Spherical-harmonic gravity field of degree N and order M from fully normalised coefficients
// (4-pi geodesy normalisation, no Condon-Shortley phase), evaluated in the Earth-fixed frame.
// Recursion: the Cunningham V/W functions (Montenbruck & Gill, "Satellite Orbits", sec. 3.2.4)
// in fully normalised form, so every quantity stays O(1) to any degree in the coefficient file
// (the unnormalised recursion over- and underflows past degree ~150). The acceleration gradient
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

  // Per (n, m) term, laid out order by order (m outer, n inner) as the evaluation walks them:
  // the coefficients multiplied by the acceleration factors (see the .cpp for the derivation).
  struct Term {
    double c, s;                  // Cbar, Sbar (potential)
    double c_high, s_high;        // x/y factors on the order m+1 column
    double c_low, s_low;          // x/y factors on the order m-1 column
    double c_z, s_z;              // z factors on the order m column
  };
  struct ColumnStep {
    double a, b;                  // Vbar_nm = a z~ Vbar_{n-1,m} - b rho^2 Vbar_{n-2,m}
  };

  GravityCoefficients coefficients_;
  int degree_;
  int order_;
  std::vector<double> diagonal_;            // d_m, m = 1..degree+1
  std::vector<std::size_t> column_offset_;  // start of order m in column_steps_ (n = m+1..)
  std::vector<ColumnStep> column_steps_;
  std::vector<std::size_t> term_offset_;    // start of order m in terms_ (n = m..degree)
  std::vector<Term> terms_;
};

}  // namespace orbitlab::environment
