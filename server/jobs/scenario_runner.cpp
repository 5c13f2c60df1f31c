#include "server/jobs/scenario_runner.h"

#include <stdexcept>

#include "server/jobs/job_kinds.h"

namespace orbitlab::server {

namespace {
constexpr std::size_t kMaxNameLength = 200;
constexpr std::size_t kMaxDescriptionLength = 4000;
}  // namespace

std::string scenario_kind(const v1::JobSpec& spec) {
  const JobKind* kind = find_job_kind(spec.scenario_case());
  return kind ? kind->name : "";
}

std::vector<scenario::FieldError> validate_spec(const v1::JobSpec& spec, const scenario::JobLimits& limits) {
  std::vector<scenario::FieldError> errors;
  if (spec.name().size() > kMaxNameLength) {
    errors.push_back({"name", "longer than " + std::to_string(kMaxNameLength) + " characters"});
  }
  if (spec.description().size() > kMaxDescriptionLength) {
    errors.push_back({"description", "longer than " + std::to_string(kMaxDescriptionLength) + " characters"});
  }
  if (const JobKind* kind = find_job_kind(spec.scenario_case())) {
    auto more = kind->validate(spec, limits);
    errors.insert(errors.end(), more.begin(), more.end());
    return errors;
  }
  scenario::validate_timing({spec.duration_s(), spec.sample_interval_s()}, limits, errors);
  std::string names;
  for (const JobKind& kind : job_kinds()) names += (names.empty() ? "" : ", ") + std::string(kind.name);
  errors.push_back({"scenario", "required: set one scenario kind (" + names + ")"});
  return errors;
}

scenario::RunOutcome run_spec(const v1::JobSpec& spec, scenario::SampleSink& sink, scenario::RunControl& control) {
  if (const JobKind* kind = find_job_kind(spec.scenario_case())) return kind->run(spec, sink, control);
  throw std::invalid_argument("job spec has no scenario");
}

std::string describe_errors(const std::vector<scenario::FieldError>& errors) {
  std::string text;
  for (const auto& e : errors) {
    if (!text.empty()) text += "; ";
    text += e.path + ": " + e.message;
  }
  return text;
}

}  // namespace orbitlab::server
