#include "engine/relative/continuous_control.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "engine/core/constants.h"
#include "engine/integrate/embedded_rk78.h"
#include "engine/integrate/rk4.h"
#include "engine/relative/inspection.h"

namespace orbitlab::relative {

namespace {

using Eigen::Matrix4d;
using Eigen::Vector2d;
using Eigen::Vector4d;
using InputMatrix = Eigen::Matrix<double, 4, 2>;

// B of (4.2) in ΔX order; a channel the spacecraft lacks is a zero column (its u is then 0).
InputMatrix input_matrix(ControlChannels channels) {
  InputMatrix b = InputMatrix::Zero();
  if (channels != ControlChannels::kYOnly) b(0, 0) = 1;
  if (channels != ControlChannels::kXOnly) b(1, 1) = 1;
  return b;
}

// B of the Riccati equation: the law's own, or both channels for a single-channel law that drops
// the other input of the two-channel gain.
InputMatrix riccati_input_matrix(const ContinuousControlSettings& s) {
  return s.single_channel_gain == SingleChannelGain::kTwoChannelDropped ? input_matrix(ControlChannels::kBoth)
                                                                        : input_matrix(s.channels);
}

// ΔX = (Δx', Δy', Δx, Δy) from two (x, y, x', y') states.
Vector4d deviation(const Vector4d& flight, const Vector4d& nominal) {
  const Vector4d d = flight - nominal;
  return {d[2], d[3], d[0], d[1]};
}

// (4.6), (4.11) with R = I: dk/dt = -kA - A^T k + k B B^T k (k symmetric). A has the six entries
// of (4.2) and (4.7') — (0,1), (0,2), (1,0), (1,3), (2,0), (3,1) — and B selects channels, so
// every entry of kA and of kB B^T k is a sum of at most two products: written out, the dense
// products' numbers exactly (the zeros they add change nothing) at a quarter of the work.
Matrix4d riccati_rate(const Matrix4d& k, const Matrix4d& a, const InputMatrix& b) {
  Matrix4d ka;
  for (int i = 0; i < 4; ++i) {
    ka(i, 0) = k(i, 1) * a(1, 0) + k(i, 2) * a(2, 0);
    ka(i, 1) = k(i, 0) * a(0, 1) + k(i, 3) * a(3, 1);
    ka(i, 2) = k(i, 0) * a(0, 2);
    ka(i, 3) = k(i, 1) * a(1, 3);
  }
  const double bx = b(0, 0), by = b(1, 1);
  Matrix4d rate;
  for (int j = 0; j < 4; ++j) {
    const double kbx_j = k(j, 0) * bx, kby_j = k(j, 1) * by;
    for (int i = j; i < 4; ++i) {
      rate(i, j) = -ka(i, j) - ka(j, i) + ((k(i, 0) * bx) * kbx_j + (k(i, 1) * by) * kby_j);
      rate(j, i) = rate(i, j);
    }
  }
  return rate;
}

// One RK4 step of the Riccati equation backward, from k(t) to k(t - h); A at t and at t - h, at
// the half step their mean.
Matrix4d riccati_step_back(const Matrix4d& k, const Matrix4d& a_end, const Matrix4d& a_start, const InputMatrix& b,
                           double h) {
  const Matrix4d a_mid = 0.5 * (a_end + a_start);
  const Matrix4d k1 = riccati_rate(k, a_end, b);
  const Matrix4d k2 = riccati_rate(k - 0.5 * h * k1, a_mid, b);
  const Matrix4d k3 = riccati_rate(k - 0.5 * h * k2, a_mid, b);
  const Matrix4d k4 = riccati_rate(k - h * k3, a_start, b);
  return k - (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4);
}

// SDRE's prediction step when the Riccati equation is solved adaptively: RK4 on (1.3) is then
// accurate to micrometres over t_k, and cubic Hermite between nodes to ~1e-7 m.
constexpr double kSdrePredictionStep_s = 10;

}  // namespace

std::span<const Thruster> thruster_catalogue() {
  static constexpr Thruster kTable413[] = {
      {"HT", 10e-3, 2.2e-3},    {"RIT 10 EVO", 5e-3, 1.1e-3}, {"BIT-3", 1.15e-3, 0.25e-3},
      {"CHT", 1e-3, 0.22e-3},   {"U-M1", 0.78e-3, 0.17e-3},  {"BET-1mN", 0.7e-3, 0.02e-3},
  };
  return kTable413;
}

const Thruster* find_thruster(std::string_view name) {
  for (const Thruster& t : thruster_catalogue()) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

Matrix4d lqr_deviation_matrix(double w) {
  Matrix4d a = Matrix4d::Zero();
  a(0, 1) = 2 * w;
  a(0, 2) = 3 * w * w;
  a(1, 0) = -2 * w;
  a(2, 0) = 1;
  a(3, 1) = 1;
  return a;
}

Matrix4d sdre_deviation_matrix(double r, double w, double x, double y) {
  const double c = w * w - w * w * r * r * r / three_halves_power((r + x) * (r + x) + y * y);  // S1 (4.7')
  Matrix4d a = Matrix4d::Zero();
  a(0, 1) = 2 * w;
  a(0, 2) = c;
  a(1, 0) = -2 * w;
  a(1, 3) = c;
  a(2, 0) = 1;
  a(3, 1) = 1;
  return a;
}

namespace {

void check_settings(double r, const ContinuousControlSettings& s) {
  if (!(r > 0) || !(s.horizon_s > 0) || !(s.step_s > 0) || !(s.resolve_interval_s > 0)) {
    throw std::invalid_argument("continuous control needs a positive radius, horizon, step and re-solve interval");
  }
  if (s.controlled && s.thrust_model != ThrustModel::kThrottled && !(s.max_accel_m_s2 && *s.max_accel_m_s2 > 0)) {
    throw std::invalid_argument("an on/off thruster needs its acceleration limit");
  }
}

// What the thruster gives for the law's u in one channel (0 when the law asks for none).
double thrust_given(double asked, const ContinuousControlSettings& s) {
  if (!s.max_accel_m_s2) return asked;
  const double limit = *s.max_accel_m_s2;
  switch (s.thrust_model) {
    case ThrustModel::kThrottled: return std::clamp(asked, -limit, limit);
    case ThrustModel::kOnOff: return asked == 0 ? 0 : std::copysign(limit, asked);
    case ThrustModel::kOnOffNearest: return std::abs(asked) < 0.5 * limit ? 0 : std::copysign(limit, asked);
  }
  return asked;
}

// 0, step, 2 step, ..., the horizon (a last step shorter than the others, never a tiny one).
std::vector<double> time_grid(const ContinuousControlSettings& s) {
  std::vector<double> grid = {0};
  while (grid.back() < s.horizon_s) grid.push_back(std::min(s.horizon_s, grid.back() + s.step_s));
  if (s.horizon_s - grid[grid.size() - 2] < 1e-9 * s.step_s) grid.erase(grid.end() - 2);
  return grid;
}

Matrix4d terminal_weight(const ContinuousControlSettings& s) {
  Matrix4d terminal = Matrix4d::Zero();
  terminal.diagonal() << s.velocity_weight, s.velocity_weight, 1, 1;
  return s.terminal_weight * terminal;  // k(t_k) = K F
}

}  // namespace

namespace {

// SDRE's k(t0) with settings.riccati_rel_tolerance: the flight without control predicted from
// `from` at t0 to t_end, then (4.11) integrated backward by RKF7(8) in τ = t_end - t.
Matrix4d adaptive_sdre_gain(double r, double n, const Vector4d& from, double t0, double t_end, double drag,
                            const InputMatrix& b, const Matrix4d& terminal, double rel_tolerance) {
  const auto free_rate = [&](double, const Vector4d& y) { return planar_drag_derivative(y, r, n, drag, Vector2d::Zero()); };
  const int steps = std::max(1, static_cast<int>(std::ceil((t_end - t0) / kSdrePredictionStep_s - 1e-9)));
  const double h = (t_end - t0) / steps;
  std::vector<Vector4d> nodes(static_cast<std::size_t>(steps) + 1, from);
  for (int m = 0; m < steps; ++m) nodes[m + 1] = integrate::rk4_step(free_rate, t0 + m * h, nodes[m], h);
  // A(ΔX*) at any instant: the predicted (x, y) by cubic Hermite with (x', y') as slopes.
  const auto a_at = [&](double t) {
    const double u = (t - t0) / h;
    const int m = std::clamp(static_cast<int>(std::floor(u)), 0, steps - 1);
    const double s = u - m, s2 = s * s, s3 = s2 * s;
    const double h00 = 2 * s3 - 3 * s2 + 1, h10 = (s3 - 2 * s2 + s) * h, h01 = 3 * s2 - 2 * s3, h11 = (s3 - s2) * h;
    const Vector4d& p = nodes[m];
    const Vector4d& q = nodes[m + 1];
    return sdre_deviation_matrix(r, n, h00 * p[0] + h10 * p[2] + h01 * q[0] + h11 * q[2],
                                 h00 * p[1] + h10 * p[3] + h01 * q[1] + h11 * q[3]);
  };
  using Flat = Eigen::Matrix<double, 16, 1>;
  const auto backward = [&](double tau, const Flat& k) -> Flat {
    const Matrix4d rate = -riccati_rate(Eigen::Map<const Matrix4d>(k.data()), a_at(t_end - tau), b);
    return Eigen::Map<const Flat>(rate.data());
  };
  integrate::EmbeddedRk78Settings settings;
  settings.rel_tolerance = rel_tolerance;
  settings.abs_tolerance = rel_tolerance * 1e-6 * terminal.cwiseAbs().maxCoeff();  // entries a millionth of K F's
  settings.initial_step = 1;
  integrate::EmbeddedRk78<16, decltype(backward)> riccati(backward, 0, Eigen::Map<const Flat>(terminal.data()), settings);
  while (riccati.time() < t_end - t0) riccati.step(t_end - t0);
  return Eigen::Map<const Matrix4d>(riccati.state().data());
}

}  // namespace

std::vector<Matrix4d> lqr_gain_schedule(double r, double mu, const ContinuousControlSettings& s) {
  check_settings(r, s);
  const std::vector<double> grid = time_grid(s);
  const InputMatrix b = riccati_input_matrix(s);
  const Matrix4d a = lqr_deviation_matrix(std::sqrt(mu / (r * r * r)));
  std::vector<Matrix4d> gains(grid.size(), terminal_weight(s));
  for (std::size_t j = grid.size() - 1; j > 0; --j) gains[j - 1] = riccati_step_back(gains[j], a, a, b, grid[j] - grid[j - 1]);
  return gains;
}

namespace {

// The flight and its nominal side by side, (x, y, x', y') of each: one adaptive integration of
// both keeps their steps, and so their interpolants' errors, the same.
using FlightPair = Eigen::Matrix<double, 8, 1>;

// Steps of the dense flight at most 1/48 of the target's period: the quintic Hermite between
// step ends is then within ~1e-6 m of the flight 5 km off the target (its error grows as
// (θ' h)^6), far inside what the tables print; RKF7(8) itself would take steps ~5x longer.
constexpr int kDenseStepsPerRevolution = 48;

// Both motions over one step as one quintic Hermite of the "position" (x, y, x_nominal,
// y_nominal): the basis is evaluated once an instant.
using PairMotion = integrate::HermiteQuinticOf<Vector4d>;

Vector4d positions(const FlightPair& p) { return {p[0], p[1], p[4], p[5]}; }
Vector4d velocities(const FlightPair& p) { return {p[2], p[3], p[6], p[7]}; }

PairMotion pair_motion(double t0, double t1, const FlightPair& y0, const FlightPair& d0, const FlightPair& y1,
                       const FlightPair& d1) {
  return {t0, t1 - t0, positions(y0), velocities(y0), velocities(d0), positions(y1), velocities(y1), velocities(d1)};
}

}  // namespace

ContinuousControlResult run_continuous_control(double r, double mu, const Vector4d& start,
                                               const ContinuousControlSettings& s,
                                               const std::function<bool(const ControlSample&)>& on_step,
                                               const std::function<Vector4d(int)>& estimate_error,
                                               const std::vector<Matrix4d>* lqr_schedule,
                                               const Vector4d* nominal_start) {
  check_settings(r, s);
  if (s.flight_rel_tolerance && !s.hold_control) {
    throw std::invalid_argument("continuous feedback changes u at every step: the flight needs RK4 at step_s");
  }
  const double n = std::sqrt(mu / (r * r * r));
  const std::vector<double> grid = time_grid(s);
  const int last = static_cast<int>(grid.size()) - 1;

  const InputMatrix b = riccati_input_matrix(s), b_law = input_matrix(s.channels);
  const Matrix4d terminal = terminal_weight(s);
  // LQR's k(t) is the same on every [t_i, t_k] (A is constant): one backward pass serves all.
  std::vector<Matrix4d> own_schedule;
  const std::vector<Matrix4d>* lqr_gain = lqr_schedule;
  if (s.controlled && s.law == ControlLaw::kLqr && !lqr_gain) {
    own_schedule = lqr_gain_schedule(r, mu, s);
    lqr_gain = &own_schedule;
  }
  if (lqr_gain && lqr_gain->size() != grid.size()) throw std::invalid_argument("LQR gain schedule is for another time grid");

  const auto free_flight = [&](double drag) {
    return [&, drag](double, const Vector4d& y) { return planar_drag_derivative(y, r, n, drag, Vector2d::Zero()); };
  };
  const auto nominal_rate = free_flight(0);
  const auto uncontrolled_rate = free_flight(s.drag_m_s2);

  ContinuousControlResult result;
  Vector4d flight = start, nominal = nominal_start ? *nominal_start : start;
  Vector2d u = Vector2d::Zero();
  int next_resolve = 0;
  Matrix4d gain = Matrix4d::Zero();
  const auto law_output = [&](const Vector4d& dx) {
    Vector2d out = -b_law.transpose() * gain * dx;  // (4.5), (4.10)
    if (s.nadir_only) out[0] = std::min(out[0], 0.0);
    return Vector2d(thrust_given(out[0], s), thrust_given(out[1], s));
  };
  const auto track = [&](const Vector4d& d) {
    result.max_deviation = result.max_deviation.cwiseMax(d.cwiseAbs());
  };
  // Re-solve at the first step boundary at or after i Δt; u is held until the next one.
  const auto resolve_due = [&](int j) {
    return s.controlled && grid[j] >= next_resolve * s.resolve_interval_s - 1e-9 * s.step_s;
  };
  const auto resolve = [&](int j) {
    Vector4d estimate = deviation(flight, nominal);
    // SDRE's prediction starts from the flight as it is, or as the estimate has it.
    Vector4d known = flight;
    if (estimate_error) {
      const Vector4d error = estimate_error(next_resolve);
      estimate += error;
      if (s.predict_from_estimate) known += Vector4d(error[2], error[3], error[0], error[1]);
    }
    Matrix4d k;
    if (s.law == ControlLaw::kLqr) {
      k = (*lqr_gain)[j];
    } else if (s.riccati_rel_tolerance) {
      k = adaptive_sdre_gain(r, n, known, grid[j], grid[last], s.drag_m_s2, b, terminal, *s.riccati_rel_tolerance);
    } else {
      // SDRE: the flight predicted without control from now to t_k gives A(ΔX*) on the grid.
      std::vector<Matrix4d> a(grid.size(), Matrix4d::Zero());
      Vector4d predicted = known;
      a[j] = sdre_deviation_matrix(r, n, predicted[0], predicted[1]);
      for (int m = j; m < last; ++m) {
        predicted = integrate::rk4_step(uncontrolled_rate, grid[m], predicted, grid[m + 1] - grid[m]);
        a[m + 1] = sdre_deviation_matrix(r, n, predicted[0], predicted[1]);
      }
      k = terminal;
      for (int m = last; m > j; --m) k = riccati_step_back(k, a[m], a[m - 1], b, grid[m] - grid[m - 1]);
    }
    gain = k;
    u = law_output(estimate);
    ++result.resolves;
    ++next_resolve;
    while (next_resolve * s.resolve_interval_s <= grid[j] + 1e-9 * s.step_s) ++next_resolve;
  };
  // What every grid step adds, after the flight has reached grid[j + 1].
  const auto account = [&](int j) {
    result.delta_v_m_s += u.norm() * (grid[j + 1] - grid[j]);
    result.max_control = result.max_control.cwiseMax(u.cwiseAbs());
    track(deviation(flight, nominal));
    return !on_step || on_step({grid[j + 1], flight, nominal, u});
  };
  track(deviation(flight, nominal));
  if (!s.flight_rel_tolerance) {
    for (int j = 0; j < last; ++j) {
      if (resolve_due(j)) resolve(j);
      if (s.controlled && !s.hold_control && result.resolves > 0) u = law_output(deviation(flight, nominal));
      if (on_step && j == 0 && !on_step({grid[0], flight, nominal, u})) return result;
      const double h = grid[j + 1] - grid[j];
      const auto controlled_rate = [&](double, const Vector4d& y) { return planar_drag_derivative(y, r, n, s.drag_m_s2, u); };
      flight = integrate::rk4_step(controlled_rate, grid[j], flight, h);
      nominal = integrate::rk4_step(nominal_rate, grid[j], nominal, h);
      if (!flight.allFinite()) throw std::runtime_error("continuous control: the state became non-finite");
      if (!account(j)) return result;
    }
  } else {
    // u is constant from one re-solve to the next, so (1.3) is smooth there: RKF7(8) restarted at
    // each re-solve, the grid instants (the maxima, the samples) read from the interpolant.
    integrate::EmbeddedRk78Settings flight_settings;
    flight_settings.rel_tolerance = *s.flight_rel_tolerance;
    flight_settings.abs_tolerance = *s.flight_rel_tolerance * 1e-3;  // a micrometre (per second) at 1e-9
    flight_settings.initial_step = s.step_s;
    flight_settings.max_step = 2 * constants::kPi / n / kDenseStepsPerRevolution;
    for (int j = 0; j < last;) {
      if (resolve_due(j)) resolve(j);
      if (on_step && j == 0 && !on_step({grid[0], flight, nominal, u})) return result;
      int end = j + 1;
      while (end < last && !resolve_due(end)) ++end;
      const Vector2d held = u;
      const auto pair_rate = [&](double, const FlightPair& p) {
        FlightPair rate;
        rate << planar_drag_derivative(p.head<4>(), r, n, s.drag_m_s2, held),
            planar_drag_derivative(p.tail<4>(), r, n, 0, Vector2d::Zero());
        return rate;
      };
      FlightPair pair;
      pair << flight, nominal;
      integrate::EmbeddedRk78<8, decltype(pair_rate)> integrator(pair_rate, grid[j], pair, flight_settings);
      for (int instant = j + 1; instant <= end;) {
        integrator.step(grid[end]);
        const double t0 = integrator.previous_time(), t1 = integrator.time();
        const FlightPair &y0 = integrator.previous_state(), &d0 = integrator.previous_derivative();
        const FlightPair &y1 = integrator.state(), &d1 = integrator.derivative();
        if (!y1.allFinite()) throw std::runtime_error("continuous control: the state became non-finite");
        const PairMotion motion = pair_motion(t0, t1, y0, d0, y1, d1);
        for (; instant <= end && (instant == end ? t1 == grid[end] : grid[instant] <= t1); ++instant) {
          if (instant == end || grid[instant] == t1) {
            flight = y1.head<4>();
            nominal = y1.tail<4>();
          } else {
            Vector4d position, velocity;
            motion.at(grid[instant], position, velocity);
            flight << position.head<2>(), velocity.head<2>();
            nominal << position.tail<2>(), velocity.tail<2>();
          }
          if (!account(instant - 1)) return result;
        }
      }
      j = end;
    }
  }
  result.terminal_deviation = deviation(flight, nominal).cwiseAbs();
  const TargetPolar target{r, 0, 0, n};
  const RelativeState final_state{Eigen::Vector3d(flight[0], flight[1], 0), Eigen::Vector3d(flight[2], flight[3], 0)};
  result.energy_difference = inspector_energy(target, final_state, mu) - target_energy(target, mu);
  result.energy_difference_proxy = 2 * (mu / (r * r)) * result.terminal_deviation[2];
  return result;
}

}  // namespace orbitlab::relative
