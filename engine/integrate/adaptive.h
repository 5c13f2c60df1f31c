#pragma once
// Adaptive Runge-Kutta-Fehlberg 7(8) with step-size control, from Boost.Odeint (13 stages; it
// propagates the 8th-order solution and controls the step with the embedded 7th-order one),
// plus dense output and event location.
// Dense output: the state at any time inside the last accepted step is obtained by one RKF78 step
// of the needed length from the step's start. That step is shorter than an accepted one, so the
// interpolant is as accurate as the integration itself, which polynomial interpolants of the
// stages are not at these tolerances; it costs 13 evaluations per query.

#include <cstddef>
#include <functional>
#include <optional>
#include <vector>

namespace orbitlab::integrate {

class AdaptiveIntegrator {
 public:
  using State = std::vector<double>;
  using Derivative = std::function<void(const State& y, State& dydt, double t)>;

  struct Settings {
    double abs_tolerance = 1e-9;
    double rel_tolerance = 1e-12;
    double initial_step = 1.0;
    double max_step = 0;  // 0: unlimited
  };

  AdaptiveIntegrator(Derivative f, double t0, State y0, Settings settings);

  // Takes one accepted step, never beyond t_limit (> time()).
  void step(double t_limit);
  double time() const { return t_; }
  double previous_time() const { return t_previous_; }
  const State& state() const { return y_; }
  // State at tau in [previous_time(), time()].
  State dense(double tau) const;

  std::size_t accepted_steps() const { return accepted_; }
  std::size_t rejected_steps() const { return rejected_; }
  double last_step_size() const { return t_ - t_previous_; }

 private:
  Derivative f_;
  Settings settings_;
  double t_, t_previous_;
  State y_, y_previous_;
  double dt_;
  std::size_t accepted_ = 0, rejected_ = 0;
};

struct Event {
  double t;
  AdaptiveIntegrator::State y;
};

// Where g(t, y(t)) changes sign inside the integrator's last step, found on the dense output by
// the Illinois variant of regula falsi to |dt| <= time_tolerance; nullopt if the sign is the same
// at both ends of the step.
using EventFunction = std::function<double(double t, const AdaptiveIntegrator::State& y)>;
std::optional<Event> locate_sign_change(const AdaptiveIntegrator& integrator, const EventFunction& g,
                                        double time_tolerance);

}  // namespace orbitlab::integrate
