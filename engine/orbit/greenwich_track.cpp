#include "engine/orbit/greenwich_track.h"

#include <limits>
#include <stdexcept>

namespace orbitlab::orbit {

GreenwichTrack::GreenwichTrack(const ForceModel& forces, const Vector6& state0,
                               const integrate::EmbeddedRk78Settings& settings)
    : integrator_(Derivative{&forces}, 0.0, state0, settings) {}

void GreenwichTrack::at(double t, Eigen::Vector3d& r, Eigen::Vector3d& v) {
  if (t < integrator_.previous_time()) throw std::logic_error("GreenwichTrack asked for an instant it has passed");
  while (integrator_.time() < t) {
    // No limit of its own: the step control alone decides (a limit would shorten steps).
    integrator_.step(std::numeric_limits<double>::max());
    const Vector6& y0 = integrator_.previous_state();
    const Vector6& d0 = integrator_.previous_derivative();
    const Vector6& y1 = integrator_.state();
    const Vector6& d1 = integrator_.derivative();
    segment_ = {integrator_.previous_time(), integrator_.time() - integrator_.previous_time(),
                y0.head<3>(), y0.tail<3>(), d0.tail<3>(), y1.head<3>(), y1.tail<3>(), d1.tail<3>()};
  }
  if (t == integrator_.time()) {
    r = integrator_.state().head<3>();
    v = integrator_.state().tail<3>();
    return;
  }
  segment_.at(t, r, v);
}

}  // namespace orbitlab::orbit
