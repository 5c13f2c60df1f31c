#pragma once
// The orbit block's mapping to the engine, shared by the kinds that carry an orbit (orbit,
// attitude, attitude_analysis).

#include "engine/scenario/orbit_scenario.h"
#include "orbitlab/v1/orbitlab.pb.h"

namespace orbitlab::server::kinds {

scenario::OrbitScenarioInput orbit_input(const v1::OrbitScenario& o);

}  // namespace orbitlab::server::kinds
