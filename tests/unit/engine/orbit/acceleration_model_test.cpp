#include "engine/orbit/acceleration_model.h"

#include <gtest/gtest.h>

#include "engine/core/constants.h"
#include "engine/core/frames.h"
#include "engine/environment/ephemeris.h"
#include "engine/orbit/force_model.h"

namespace orbitlab::orbit {
namespace {

using Eigen::Vector3d;

const Vector3d kR(6771e3, 0, 0), kV(0, 7670, 0), kSun(1.496e11, 0, 0), kMoon(0, 3.844e8, 0);

TEST(AccelerationModel, ThirdBodiesReadTheirOwnPositionOnly) {
  const AccelerationContext context{0, kR, kV, kSun, kMoon, 0};
  const ThirdBodyAttraction sun(ThirdBodyAttraction::Body::kSun), moon(ThirdBodyAttraction::Body::kMoon);
  EXPECT_TRUE(sun.needs().sun && !sun.needs().moon && !sun.needs().density);
  EXPECT_TRUE(moon.needs().moon && !moon.needs().sun);
  EXPECT_EQ(sun.acceleration(context), environment::third_body_acceleration(environment::kSunMu_m3_s2, kSun, kR));
  EXPECT_EQ(moon.acceleration(context), environment::third_body_acceleration(environment::kMoonMu_m3_s2, kMoon, kR));
  // The tide along the Sun line pulls outward, about 2 mu r / d^3 (5e-7 m/s^2 at LEO).
  EXPECT_NEAR(sun.acceleration(context).x(), 2 * environment::kSunMu_m3_s2 * kR.x() / std::pow(kSun.x(), 3), 1e-9);
}

TEST(AccelerationModel, DragOpposesTheVelocityRelativeToTheRotatingAtmosphere) {
  const double rho = 3e-12, b = 0.01;
  const AccelerationContext context{0, kR, kV, kSun, kMoon, rho};
  const AtmosphericDrag drag(b);
  EXPECT_TRUE(drag.needs().density);
  const Vector3d a = drag.acceleration(context);
  const double v_rel = kV.y() - frames::kEarthRotationRate_rad_s * kR.x();
  EXPECT_NEAR(a.y(), -0.5 * rho * b * v_rel * v_rel, 1e-18);
  EXPECT_EQ(a.x(), 0.0);
  const AccelerationContext vacuum{0, kR, kV, kSun, kMoon, 0};
  EXPECT_EQ(drag.acceleration(vacuum), Vector3d::Zero());
}

TEST(AccelerationModel, TheFactoryListsWhatTheSettingsAskFor) {
  ForceModelSettings s;
  EXPECT_TRUE(make_perturbations(s).empty());
  s.sun = s.moon = true;
  s.drag = DragSettings{{}, 0.01};
  const auto models = make_perturbations(s);
  ASSERT_EQ(models.size(), 3u);
  EXPECT_TRUE(models[0]->needs().sun);
  EXPECT_TRUE(models[1]->needs().moon);
  EXPECT_TRUE(models[2]->needs().density);
}

// The force model is central gravity plus the list: with everything on, its acceleration minus
// the point of the central field is the sum of the models' at the same context.
TEST(AccelerationModel, ForceModelSumsItsList) {
  ForceModelSettings s;
  s.sun = s.moon = true;
  const ForceModel forces(s);
  ForceModelSettings central_only;
  const ForceModel central(central_only);
  const ForceModel::ThirdBodies bodies = forces.third_bodies(1000);
  EXPECT_NE(bodies.sun_eci, Vector3d::Zero());
  EXPECT_NE(bodies.moon_eci, Vector3d::Zero());
  const AccelerationContext context{1000, kR, kV, bodies.sun_eci, bodies.moon_eci, 0};
  const Vector3d expected = central.acceleration(1000, kR, kV) +
                            ThirdBodyAttraction(ThirdBodyAttraction::Body::kSun).acceleration(context) +
                            ThirdBodyAttraction(ThirdBodyAttraction::Body::kMoon).acceleration(context);
  EXPECT_LT((forces.acceleration(1000, kR, kV) - expected).norm(), 1e-15);
  EXPECT_EQ(central.third_bodies(1000).sun_eci, Vector3d::Zero());  // nothing needs it
}

}  // namespace
}  // namespace orbitlab::orbit
