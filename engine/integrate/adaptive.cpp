#include "engine/integrate/adaptive.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <boost/numeric/odeint/stepper/controlled_runge_kutta.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta_fehlberg78.hpp>

namespace orbitlab::integrate {

namespace odeint = boost::numeric::odeint;
using Stepper = odeint::runge_kutta_fehlberg78<AdaptiveIntegrator::State>;
using Controlled = odeint::controlled_runge_kutta<Stepper>;

AdaptiveIntegrator::AdaptiveIntegrator(Derivative f, double t0, State y0, Settings settings)
    : f_(std::move(f)),
      settings_(settings),
      t_(t0),
      t_previous_(t0),
      y_(std::move(y0)),
      y_previous_(y_),
      dt_(settings.initial_step) {
  if (!(settings_.abs_tolerance > 0) || !(settings_.rel_tolerance > 0) || !(dt_ > 0)) {
    throw std::invalid_argument("adaptive integrator needs positive tolerances and initial step");
  }
}

void AdaptiveIntegrator::step(double t_limit) {
  if (!(t_limit > t_)) throw std::invalid_argument("step limit must lie ahead");
  Controlled controlled(odeint::default_error_checker<double, odeint::range_algebra,
                                                      odeint::default_operations>(
      settings_.abs_tolerance, settings_.rel_tolerance, 1.0, 0.0));
  const auto system = [this](const State& y, State& dydt, double t) { f_(y, dydt, t); };
  State y = y_;
  double t = t_;
  for (int attempt = 0; attempt < 200; ++attempt) {
    double dt = std::min(dt_, t_limit - t_);
    if (settings_.max_step > 0) dt = std::min(dt, settings_.max_step);
    const bool hits_limit = dt >= t_limit - t_;
    if (controlled.try_step(system, y, t, dt) == odeint::success) {
      if (hits_limit) t = t_limit;  // land exactly on the limit
      y_previous_ = y_;
      t_previous_ = t_;
      y_ = std::move(y);
      t_ = t;
      // dt is now odeint's proposal for the next step; keep it unless the step was cut short
      // by the limit.
      dt_ = hits_limit ? std::max(dt_, dt) : dt;
      ++accepted_;
      return;
    }
    ++rejected_;
    dt_ = dt;
    if (!(dt_ > 1e-12 * std::max(1.0, std::abs(t_))) || !std::isfinite(dt_)) break;
  }
  throw std::runtime_error("adaptive integrator cannot meet the tolerance at t = " +
                           std::to_string(t_) + " s (step collapsed)");
}

AdaptiveIntegrator::State AdaptiveIntegrator::dense(double tau) const {
  if (tau <= t_previous_) return y_previous_;
  if (tau >= t_) return y_;
  Stepper stepper;
  State y = y_previous_;
  stepper.do_step([this](const State& x, State& dxdt, double t) { f_(x, dxdt, t); }, y,
                  t_previous_, tau - t_previous_);
  return y;
}

std::optional<Event> locate_sign_change(const AdaptiveIntegrator& integrator, const EventFunction& g,
                                        double time_tolerance) {
  double a = integrator.previous_time(), b = integrator.time();
  double ga = g(a, integrator.dense(a)), gb = g(b, integrator.state());
  if (ga == 0) return Event{a, integrator.dense(a)};
  if (gb == 0) return Event{b, integrator.state()};
  if ((ga > 0) == (gb > 0)) return std::nullopt;
  int stuck_side = 0;
  for (int iteration = 0; iteration < 200 && b - a > time_tolerance; ++iteration) {
    const double c = b - gb * (b - a) / (gb - ga);
    const double gc = g(c, integrator.dense(c));
    if (gc == 0) return Event{c, integrator.dense(c)};
    if ((gc > 0) == (gb > 0)) {
      b = c, gb = gc;
      if (stuck_side == -1) ga *= 0.5;  // Illinois: halve the retained end's value
      stuck_side = -1;
    } else {
      a = c, ga = gc;
      if (stuck_side == 1) gb *= 0.5;
      stuck_side = 1;
    }
  }
  const double t = std::abs(ga) < std::abs(gb) ? a : b;
  return Event{t, integrator.dense(t)};
}

}  // namespace orbitlab::integrate
