#pragma once
// Adams-Bashforth-Moulton of order 8 at a fixed step, in PECE mode: the 8-step Adams-Bashforth
// predictor, one derivative, the 8th-order (7-step) Adams-Moulton corrector, one derivative.
// Two derivatives per step against RK4's four and RKF7(8)'s thirteen, for motions as smooth as
// an orbit (the classic of orbit propagation: Hairer, Norsett & Wanner, Solving ODE I, III.1;
// Montenbruck & Gill 4.2). Started by seven RKF7(8) steps at a tight tolerance landing on the
// grid. Header-only and allocation-free, like EmbeddedRk78; the derivative at each grid point
// is kept, so a step's ends give quintic Hermite dense output (HermiteQuintic).

#include <array>
#include <cstddef>
#include <stdexcept>

#include <Eigen/Core>

#include "engine/integrate/embedded_rk78.h"

namespace orbitlab::integrate {

namespace adams {
inline constexpr int kSteps = 8;
// Backward-difference coefficients (Hairer, Norsett & Wanner, Table III.1.1 and III.1.2):
// y_{n+1} = y_n + h sum_i gamma_i nabla^i f_n (explicit) or gamma*_i nabla^i f_{n+1} (implicit).
inline constexpr std::array<double, kSteps> kGammaExplicit = {
    1.0, 1.0 / 2, 5.0 / 12, 3.0 / 8, 251.0 / 720, 95.0 / 288, 19087.0 / 60480, 5257.0 / 17280};
inline constexpr std::array<double, kSteps> kGammaImplicit = {
    1.0, -1.0 / 2, -1.0 / 12, -1.0 / 24, -19.0 / 720, -3.0 / 160, -863.0 / 60480, -275.0 / 24192};

// The same formulas on the values: sum_i gamma_i nabla^i f_m = sum_j beta_j f_{m-j},
// beta_j = (-1)^j sum_{i >= j} gamma_i C(i, j).
constexpr std::array<double, kSteps> lagrange_weights(const std::array<double, kSteps>& gamma) {
  std::array<double, kSteps> beta{};
  for (int j = 0; j < kSteps; ++j) {
    double sum = 0;
    for (int i = j; i < kSteps; ++i) {
      double binomial = 1;
      for (int m = 0; m < j; ++m) binomial = binomial * (i - m) / (m + 1);
      sum += gamma[i] * binomial;
    }
    beta[j] = (j % 2 ? -1 : 1) * sum;
  }
  return beta;
}
inline constexpr std::array<double, kSteps> kPredictor = lagrange_weights(kGammaExplicit);  // on f_n .. f_{n-7}
inline constexpr std::array<double, kSteps> kCorrector = lagrange_weights(kGammaImplicit);  // on f_{n+1} .. f_{n-6}
}  // namespace adams

template <int N, class Derivative>
class AdamsBashforthMoulton8 {
 public:
  using State = Eigen::Matrix<double, N, 1>;

  AdamsBashforthMoulton8(Derivative f, double t0, const State& y0, double step_s)
      : f_(std::move(f)), h_(step_s), t0_(t0), t_(t0), y_(y0), y_previous_(y0) {
    if (!(h_ > 0)) throw std::invalid_argument("Adams-Bashforth-Moulton needs a positive step");
    history_[0] = f_(t0, y0);
    // The first seven grid points by RKF7(8), far tighter than the multistep's own error.
    EmbeddedRk78Settings start;
    start.rel_tolerance = 1e-14;
    start.abs_tolerance = 1e-12;
    start.initial_step = h_ / 4;
    EmbeddedRk78<N, Derivative> starter(f_, t0, y0, start);
    for (int k = 1; k < adams::kSteps; ++k) {
      const double grid_point = t0 + k * h_;
      while (starter.time() < grid_point) starter.step(grid_point);
      starter_states_[k] = starter.state();
      history_[k] = starter.derivative();
    }
    // history_ holds f_0 .. f_7 in order; head_ is the index of the newest used so far.
    head_ = 0;
    derivative_ = history_[0];
    derivative_previous_ = derivative_;
  }

  // One step of h: the first seven replay the starter's grid points, the rest are PECE.
  void step() {
    y_previous_ = y_;
    derivative_previous_ = derivative_;
    ++count_;
    if (count_ < adams::kSteps) {
      y_ = starter_states_[count_];
      head_ = count_;
    } else {
      State predicted = y_;
      for (int j = 0; j < adams::kSteps; ++j) predicted += (h_ * adams::kPredictor[j]) * back(j);
      const double t_new = t0_ + static_cast<double>(count_) * h_;
      const State f_predicted = f_(t_new, predicted);
      State corrected = y_ + (h_ * adams::kCorrector[0]) * f_predicted;
      for (int j = 1; j < adams::kSteps; ++j) corrected += (h_ * adams::kCorrector[j]) * back(j - 1);
      y_ = corrected;
      head_ = (head_ + 1) % adams::kSteps;  // overwrites f_{n-7}, no longer needed
      history_[head_] = f_(t_new, y_);
    }
    derivative_ = history_[head_];
    t_ = t0_ + static_cast<double>(count_) * h_;  // the grid, without accumulated rounding
  }

  double step_size() const { return h_; }
  double time() const { return t_; }
  double previous_time() const { return count_ > 0 ? t0_ + static_cast<double>(count_ - 1) * h_ : t0_; }
  const State& state() const { return y_; }
  const State& derivative() const { return derivative_; }
  const State& previous_state() const { return y_previous_; }
  const State& previous_derivative() const { return derivative_previous_; }
  std::size_t steps() const { return count_; }

 private:
  const State& back(int j) const { return history_[(head_ + adams::kSteps - j) % adams::kSteps]; }  // f_{n-j}


  Derivative f_;
  double h_, t0_, t_;
  State y_, y_previous_, derivative_, derivative_previous_;
  std::array<State, adams::kSteps> history_;
  std::array<State, adams::kSteps> starter_states_;
  int head_ = 0;
  std::size_t count_ = 0;
};

}  // namespace orbitlab::integrate
