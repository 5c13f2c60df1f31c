#pragma once
// Classical fixed-step fourth-order Runge-Kutta, the integrator both seeds use.
// State is any type with vector-space operators (Eigen vectors in practice).

namespace orbitlab::integrate {

// One step of size h from (t, x) for dx/dt = f(t, x).
template <class State, class Derivative>
State rk4_step(const Derivative& f, double t, const State& x, double h) {
  const State k1 = f(t, x);
  const State k2 = f(t + 0.5 * h, State(x + (0.5 * h) * k1));
  const State k3 = f(t + 0.5 * h, State(x + (0.5 * h) * k2));
  const State k4 = f(t + h, State(x + h * k3));
  return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

// Advances from t0 to t1 (t1 >= t0) with steps of at most h; the last step is shortened so
// that t1 is hit exactly. The step sequence depends only on (t0, t1, h): deterministic.
template <class State, class Derivative>
State rk4_advance(const Derivative& f, double t0, const State& x0, double t1, double h) {
  State x = x0;
  double t = t0;
  while (t < t1) {
    const double step = (t1 - t < h * (1.0 + 1e-12)) ? t1 - t : h;
    x = rk4_step(f, t, x, step);
    t = (step == t1 - t) ? t1 : t + step;
  }
  return x;
}

}  // namespace orbitlab::integrate
