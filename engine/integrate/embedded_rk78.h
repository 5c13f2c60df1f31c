#pragma once
// Runge-Kutta-Fehlberg 7(8) on a fixed-size Eigen state (E. Fehlberg, NASA TR R-287, 1968:
// 13 stages, the 8th-order solution propagated, the 7th-order one for the error), with step
// control and the derivative at each step's end kept for the next step and for dense output.
// Header-only and allocation-free so that the derivative inlines: the hot loop of a
// multi-rate run (the orbit on its own step feeding the attitude's RK4, see attitude/full_model.h)
// and of the two-spacecraft flight. AdaptiveIntegrator (adaptive.h) is the general-purpose
// variant on std::vector with events.

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

namespace orbitlab::integrate {

namespace rkf78 {
// Fehlberg's tableau: nodes c, the lower-triangular a (row i holds stage i's weights on stages
// 0..i-1), the 8th-order weights b; the error is (41/840)(k0 + k10 - k11 - k12).
inline constexpr std::array<double, 13> kC = {0.0,      2.0 / 27, 1.0 / 9, 1.0 / 6, 5.0 / 12, 1.0 / 2, 5.0 / 6,
                                              1.0 / 6, 2.0 / 3,  1.0 / 3, 1.0,     0.0,      1.0};
inline constexpr double kA[13][12] = {
    {},
    {2.0 / 27},
    {1.0 / 36, 1.0 / 12},
    {1.0 / 24, 0, 1.0 / 8},
    {5.0 / 12, 0, -25.0 / 16, 25.0 / 16},
    {1.0 / 20, 0, 0, 1.0 / 4, 1.0 / 5},
    {-25.0 / 108, 0, 0, 125.0 / 108, -65.0 / 27, 125.0 / 54},
    {31.0 / 300, 0, 0, 0, 61.0 / 225, -2.0 / 9, 13.0 / 900},
    {2.0, 0, 0, -53.0 / 6, 704.0 / 45, -107.0 / 9, 67.0 / 90, 3.0},
    {-91.0 / 108, 0, 0, 23.0 / 108, -976.0 / 135, 311.0 / 54, -19.0 / 60, 17.0 / 6, -1.0 / 12},
    {2383.0 / 4100, 0, 0, -341.0 / 164, 4496.0 / 1025, -301.0 / 82, 2133.0 / 4100, 45.0 / 82, 45.0 / 164,
     18.0 / 41},
    {3.0 / 205, 0, 0, 0, 0, -6.0 / 41, -3.0 / 205, -3.0 / 41, 3.0 / 41, 6.0 / 41, 0},
    {-1777.0 / 4100, 0, 0, -341.0 / 164, 4496.0 / 1025, -289.0 / 82, 2193.0 / 4100, 51.0 / 82, 33.0 / 164,
     12.0 / 41, 0, 1.0},
};
inline constexpr std::array<double, 13> kB = {0, 0, 0, 0, 0, 34.0 / 105, 9.0 / 35, 9.0 / 35, 9.0 / 280, 9.0 / 280,
                                              0, 41.0 / 840, 41.0 / 840};
inline constexpr double kErrorWeight = 41.0 / 840;
}  // namespace rkf78

struct EmbeddedRk78Settings {
  double abs_tolerance = 1e-6;
  double rel_tolerance = 1e-12;
  double initial_step = 10;
  double max_step = 0;  // 0: unlimited
};

// f(t, y) -> dy/dt, both State. Steps are accepted when max_i |err_i| / (abs + rel |y_i|) <= 1
// (the same measure as AdaptiveIntegrator's odeint controller); the next step grows by at most 5x
// and shrinks by at most 5x per try.
template <int N, class Derivative>
class EmbeddedRk78 {
 public:
  using State = Eigen::Matrix<double, N, 1>;

  EmbeddedRk78(Derivative f, double t0, const State& y0, const EmbeddedRk78Settings& settings)
      : f_(std::move(f)), settings_(settings), t_(t0), t_previous_(t0), y_(y0), y_previous_(y0), h_(settings.initial_step) {
    if (!(settings_.abs_tolerance > 0) || !(settings_.rel_tolerance > 0) || !(h_ > 0)) {
      throw std::invalid_argument("adaptive integrator needs positive tolerances and initial step");
    }
    dydt_ = f_(t_, y_);
    dydt_previous_ = dydt_;
  }

  // One accepted step, never beyond t_limit (> time()); lands exactly on t_limit when it is
  // within the step.
  void step(double t_limit) {
    if (!(t_limit > t_)) throw std::invalid_argument("step limit must lie ahead");
    for (int attempt = 0; attempt < 200; ++attempt) {
      double h = std::min(h_, t_limit - t_);
      if (settings_.max_step > 0) h = std::min(h, settings_.max_step);
      const bool hits_limit = h >= t_limit - t_;
      State y_new, error;
      try_step(h, y_new, error);
      double worst = 0;
      for (int i = 0; i < N; ++i) {
        worst = std::max(worst, std::abs(error[i]) / (settings_.abs_tolerance + settings_.rel_tolerance * std::abs(y_[i])));
      }
      if (!std::isfinite(worst)) worst = 1e10;
      if (worst <= 1.0) {
        t_previous_ = t_;
        y_previous_ = y_;
        dydt_previous_ = dydt_;
        t_ = hits_limit ? t_limit : t_ + h;
        y_ = y_new;
        dydt_ = f_(t_, y_);
        ++accepted_;
        // Grow only when the error is well inside the tolerance; a step cut by the limit keeps
        // the longer proposal for the next one.
        const double grow = worst < 0.5 ? std::min(0.9 * std::pow(std::max(worst, 1e-16), -1.0 / 8), 5.0) : 1.0;
        h_ = std::max(hits_limit ? h_ : 0.0, h * grow);
        return;
      }
      ++rejected_;
      h_ = h * std::max(0.9 * std::pow(worst, -1.0 / 7), 0.2);
      if (!(h_ > 1e-12 * std::max(1.0, std::abs(t_)))) break;
    }
    throw std::runtime_error("adaptive integrator cannot meet the tolerance at t = " + std::to_string(t_) +
                             " s (step collapsed)");
  }

  double time() const { return t_; }
  double previous_time() const { return t_previous_; }
  const State& state() const { return y_; }
  const State& derivative() const { return dydt_; }
  const State& previous_state() const { return y_previous_; }
  const State& previous_derivative() const { return dydt_previous_; }
  std::size_t accepted_steps() const { return accepted_; }
  std::size_t rejected_steps() const { return rejected_; }
  double next_step() const { return h_; }  // the step the next try starts from

 private:
  void try_step(double h, State& y_new, State& error) const {
    std::array<State, 13> k;
    k[0] = dydt_;
    for (int i = 1; i < 13; ++i) {
      State y = y_;
      for (int j = 0; j < i; ++j) {
        if (rkf78::kA[i][j] != 0) y += (h * rkf78::kA[i][j]) * k[j];
      }
      k[i] = f_(t_ + rkf78::kC[i] * h, y);
    }
    y_new = y_;
    for (int i = 0; i < 13; ++i) {
      if (rkf78::kB[i] != 0) y_new += (h * rkf78::kB[i]) * k[i];
    }
    error = (h * rkf78::kErrorWeight) * (k[0] + k[10] - k[11] - k[12]);
  }

  Derivative f_;
  EmbeddedRk78Settings settings_;
  double t_, t_previous_;
  State y_, y_previous_, dydt_, dydt_previous_;
  double h_;
  std::size_t accepted_ = 0, rejected_ = 0;
};

// Quintic Hermite interpolation of a second-order motion over one step: position, velocity and
// acceleration at both ends (what an RK step of (r, v) with the end derivatives gives) fix the
// position to O(h^6); the velocity is its derivative, O(h^5). For a LEO orbit on 60 s steps:
// ~1e-5 m and ~1.5e-6 m/s (r (w h)^6 / 46080 and ~6/h of it); on 100 s steps ~3e-4 m.
// Vector: the position's type (Eigen::Vector3d in space, Eigen::Vector2d on the planar (1.3)).
template <class Vector>
struct HermiteQuinticOf {
  double t0, h;
  Vector r0, v0, a0, r1, v1, a1;

  void at(double t, Vector& r, Vector& v) const {
    const double s = (t - t0) / h, s2 = s * s, s3 = s2 * s, s4 = s3 * s, s5 = s4 * s;
    const double h0 = 1 - 10 * s3 + 15 * s4 - 6 * s5, h1 = s - 6 * s3 + 8 * s4 - 3 * s5,
                 h2 = 0.5 * (s2 - 3 * s3 + 3 * s4 - s5), h3 = 10 * s3 - 15 * s4 + 6 * s5,
                 h4 = -4 * s3 + 7 * s4 - 3 * s5, h5 = 0.5 * (s3 - 2 * s4 + s5);
    const double d0 = -30 * s2 + 60 * s3 - 30 * s4, d1 = 1 - 18 * s2 + 32 * s3 - 15 * s4,
                 d2 = 0.5 * (2 * s - 9 * s2 + 12 * s3 - 5 * s4), d3 = 30 * s2 - 60 * s3 + 30 * s4,
                 d4 = -12 * s2 + 28 * s3 - 15 * s4, d5 = 0.5 * (3 * s2 - 8 * s3 + 5 * s4);
    r = h0 * r0 + (h1 * h) * v0 + (h2 * h * h) * a0 + h3 * r1 + (h4 * h) * v1 + (h5 * h * h) * a1;
    v = (d0 / h) * r0 + d1 * v0 + (d2 * h) * a0 + (d3 / h) * r1 + d4 * v1 + (d5 * h) * a1;
  }
};
using HermiteQuintic = HermiteQuinticOf<Eigen::Vector3d>;

}  // namespace orbitlab::integrate
