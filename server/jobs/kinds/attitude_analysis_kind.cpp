// The `attitude_analysis` job kind: seed 000's analyses without simulated time — linearisation,
// the passive search, a0 by averaging (engine/scenario/attitude_analysis.h).
#include "engine/scenario/attitude_analysis.h"
#include "server/jobs/job_kinds.h"
#include "server/jobs/kinds/orbit_kind.h"
#include "server/jobs/kinds/proto_fields.h"

namespace orbitlab::server::kinds {

namespace {

scenario::AttitudeAnalysisInput attitude_analysis_input(const v1::AttitudeAnalysisScenario& a) {
  scenario::AttitudeAnalysisInput in;
  if (a.law() == v1::AttitudeAnalysisScenario::LAW_17) in.law = attitude::ControlLaw::kLaw17;
  if (a.law() == v1::AttitudeAnalysisScenario::LAW_19) in.law = attitude::ControlLaw::kLaw19;
  in.inertia_kg_m2.assign(a.inertia_kg_m2().begin(), a.inertia_kg_m2().end());
  if (a.has_orbit_rate_rad_s()) in.orbit_rate_rad_s = a.orbit_rate_rad_s();
  in.k_omega.assign(a.k_omega().begin(), a.k_omega().end());
  in.k_h.assign(a.k_h().begin(), a.k_h().end());
  in.k_a.assign(a.k_a().begin(), a.k_a().end());
  if (a.has_alpha()) in.alpha = a.alpha();
  in.keep_given_gains = a.keep_given_gains();
  switch (a.analysis()) {
    case v1::AttitudeAnalysisScenario::ANALYSIS_PASSIVE_SEARCH:
      in.analysis = scenario::AttitudeAnalysisInput::Analysis::kPassiveSearch;
      break;
    case v1::AttitudeAnalysisScenario::ANALYSIS_A0_AVERAGING:
      in.analysis = scenario::AttitudeAnalysisInput::Analysis::kA0Averaging;
      break;
    default:
      in.analysis = scenario::AttitudeAnalysisInput::Analysis::kLinearisation;
  }
  if (a.has_orbit()) in.orbit = orbit_input(a.orbit());
  in.initial_angles_deg.assign(a.initial_angles_deg().begin(), a.initial_angles_deg().end());
  in.initial_rates_deg_s.assign(a.initial_rates_deg_s().begin(), a.initial_rates_deg_s().end());
  if (a.has_averaging_span_s()) in.averaging_span_s = a.averaging_span_s();
  using Partials = attitude::PassiveSearchSettings::Partials;
  switch (a.search_partials()) {
    case v1::AttitudeAnalysisScenario::SEARCH_PARTIALS_MOTION_WITHOUT_AERO: in.search_partials = Partials::kMotionWithoutAero; break;
    case v1::AttitudeAnalysisScenario::SEARCH_PARTIALS_FULL_MOTION_WITHOUT_AERO_TERMS:
      in.search_partials = Partials::kFullMotionWithoutAeroTerms;
      break;
    case v1::AttitudeAnalysisScenario::SEARCH_PARTIALS_EXACT: in.search_partials = Partials::kExact; break;
    default: break;
  }
  return in;
}

}  // namespace

JobKind attitude_analysis() {
  return {"attitude_analysis", v1::JobSpec::kAttitudeAnalysis,
          [](const v1::JobSpec& spec, const scenario::JobLimits&) {
            std::vector<scenario::FieldError> errors;
            // An analysis has no simulated time: duration and sampling must stay unset.
            if (spec.duration_s() != 0 || spec.sample_interval_s() != 0) {
              errors.push_back({"duration_s", "an attitude_analysis job has no duration or sampling; leave "
                                              "duration_s and sample_interval_s unset"});
            }
            auto more = scenario::validate_attitude_analysis(attitude_analysis_input(spec.attitude_analysis()));
            errors.insert(errors.end(), more.begin(), more.end());
            return errors;
          },
          [](const v1::JobSpec& spec, scenario::SampleSink& sink, scenario::RunControl& control) {
            return scenario::run_attitude_analysis(attitude_analysis_input(spec.attitude_analysis()), sink, control);
          },
          [](const v1::JobSpec&) { return std::vector<std::string>{}; },
          nullptr,
          nullptr,
          /*summary_only=*/true};
}

}  // namespace orbitlab::server::kinds
