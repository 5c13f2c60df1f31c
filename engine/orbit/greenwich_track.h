#pragma once
// The centre of mass in the rotating Greenwich frame (S0 section 1) on its own adaptive
// RKF7(8) step, readable at any instant between steps by quintic Hermite interpolation: the
// orbit half of a multi-rate run, which the rotational motion reads at its own RK4 instants
// (scenario/attitude_scenario.cpp). The orbit does not depend on the attitude in S0's model
// (drag uses a fixed C_D A / m), so it can run ahead of it.

#include <cstddef>

#include <Eigen/Core>

#include "engine/integrate/embedded_rk78.h"
#include "engine/orbit/force_model.h"

namespace orbitlab::orbit {

using Vector6 = Eigen::Matrix<double, 6, 1>;

class GreenwichTrack {
 public:
  // state0: Greenwich position and velocity (m, m/s) at t = 0.
  GreenwichTrack(const ForceModel& forces, const Vector6& state0, const integrate::EmbeddedRk78Settings& settings);

  // Position and velocity at t. Times asked must not decrease (the track keeps one step).
  void at(double t, Eigen::Vector3d& r, Eigen::Vector3d& v);
  std::size_t steps() const { return integrator_.accepted_steps(); }
  std::size_t rejected_steps() const { return integrator_.rejected_steps(); }

 private:
  struct Derivative {
    const ForceModel* forces;
    Vector6 operator()(double t, const Vector6& s) const {
      Vector6 d;
      d << s.tail<3>(), forces->greenwich_acceleration(t, s.head<3>(), s.tail<3>());
      return d;
    }
  };
  integrate::EmbeddedRk78<6, Derivative> integrator_;
  integrate::HermiteQuintic segment_{};
};

}  // namespace orbitlab::orbit
