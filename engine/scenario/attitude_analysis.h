#pragma once
// The `attitude_analysis` job kind: S0's linear analysis of laws (17) and (19) (sections 5-6)
// as a job whose result is a set of summary metrics.

#include <optional>
#include <vector>

#include "engine/attitude/control_law.h"
#include "engine/attitude/gyrostat.h"
#include "engine/attitude/passive_search.h"
#include "engine/scenario/orbit_scenario.h"
#include "engine/scenario/run.h"

namespace orbitlab::scenario {

struct AttitudeAnalysisInput {
  std::optional<attitude::ControlLaw> law;  // required: kLaw17 or kLaw19 (sections 5 and 6)
  std::vector<double> inertia_kg_m2;  // empty = S0's
  std::optional<double> orbit_rate_rad_s;
  std::vector<double> k_omega, k_h, k_a;  // empty = S0's
  std::optional<double> alpha;
  bool keep_given_gains = false;
  enum class Analysis { kLinearisation, kPassiveSearch, kA0Averaging };
  Analysis analysis = Analysis::kLinearisation;
  std::optional<OrbitScenarioInput> orbit;     // passive search, A0 averaging
  std::vector<double> initial_angles_deg;      // A0 averaging
  std::vector<double> initial_rates_deg_s;
  std::optional<double> averaging_span_s;
  // Passive search: where its Gauss-Newton partials come from (S0's wording reads two ways).
  std::optional<attitude::PassiveSearchSettings::Partials> search_partials;  // unset = the motion without aerodynamics
};

std::vector<FieldError> validate_attitude_analysis(const AttitudeAnalysisInput& input);

// Summary: the gains used, the synthesised triple root, stability degrees, all roots of Q1 and
// Q2, and how far the numerical Jacobian is from the closed form and from decoupling.
RunOutcome run_attitude_analysis(const AttitudeAnalysisInput& input, SampleSink& sink,
                                 RunControl& control);

}  // namespace orbitlab::scenario
