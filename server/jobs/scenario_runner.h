#pragma once
// The seam between the API's job spec (protobuf) and the engine's typed scenario inputs:
// maps fields one to one, validates with the API's field paths, and runs the chosen kind.
// Each is a look-up in the registry of job kinds (job_kinds.h).

#include <memory>
#include <string>
#include <vector>

#include <google/protobuf/descriptor.h>

#include "engine/scenario/run.h"
#include "engine/scenario/units.h"
#include "orbitlab/v1/orbitlab.pb.h"

namespace orbitlab::server {

// "orbit", ...; empty when no scenario is set.
std::string scenario_kind(const v1::JobSpec& spec);

std::vector<scenario::FieldError> validate_spec(const v1::JobSpec& spec,
                                                const scenario::JobLimits& limits);

// Runs a validated spec; exceptions from the engine propagate.
scenario::RunOutcome run_spec(const v1::JobSpec& spec, scenario::SampleSink& sink,
                              scenario::RunControl& control);

// A validated spec's independent units (engine/scenario/units.h), which the server runs as
// units in the store; nullptr for a job run as one stream.
std::unique_ptr<scenario::UnitPlan> plan_spec(const v1::JobSpec& spec);

// "77 is not a value of JobState (JOB_STATE_UNSPECIFIED, ...)": an enum value a request carries
// as a number that the enum does not name (proto3 lets it through on both transports).
std::string unknown_enum_value(const google::protobuf::EnumDescriptor& type, int value);

// "path: message; path: message" — the text of INVALID_ARGUMENT errors.
std::string describe_errors(const std::vector<scenario::FieldError>& errors);

}  // namespace orbitlab::server
