#pragma once
// The job kinds: one entry per `JobSpec.scenario` case, the only place the server names a
// kind. An entry maps the proto to the engine's typed input (in its own file under kinds/),
// validates it with the API's field paths, runs it, and says which exports its result offers.
// Adding a kind = the proto's oneof member, the engine scenario, kinds/<kind>_kind.cpp, and
// one line in job_kinds.cpp.

#include <memory>
#include <string>
#include <vector>

#include "engine/scenario/run.h"
#include "engine/scenario/units.h"
#include "orbitlab/v1/orbitlab.pb.h"

namespace orbitlab::server {

struct JobKind {
  const char* name;  // Job.kind, e.g. "orbit"
  v1::JobSpec::ScenarioCase scenario_case;
  // The scenario's (and, as the kind needs, the timing's) errors.
  std::vector<scenario::FieldError> (*validate)(const v1::JobSpec& spec, const scenario::JobLimits& limits);
  // Runs a validated spec; exceptions from the engine propagate.
  scenario::RunOutcome (*run)(const v1::JobSpec& spec, scenario::SampleSink& sink, scenario::RunControl& control);
  // The text exports beyond json/csv/protobuf that this spec's result offers ("oem", "aem").
  std::vector<std::string> (*exports)(const v1::JobSpec& spec);
  // A validated spec's independent units (units.h), which `run` runs in process; nullptr (or a
  // null function) when the job runs as one stream. The seam a distributed run uses.
  std::unique_ptr<scenario::UnitPlan> (*plan)(const v1::JobSpec& spec) = nullptr;
  // The UTC instant (ISO 8601) of t = 0 when the kind's samples are instants of calendar time
  // (the CSV's utc_iso8601 column); nullptr or "" when they are not (a model without an epoch).
  std::string (*epoch_utc)(const v1::JobSpec& spec) = nullptr;
  // The result is its summary alone (no columns, no samples): no CSV of samples is offered.
  bool summary_only = false;
};

const std::vector<JobKind>& job_kinds();
// nullptr for SCENARIO_NOT_SET.
const JobKind* find_job_kind(v1::JobSpec::ScenarioCase scenario_case);

// Every format GET /v1/jobs/{id}/result and ExportResult serve for this spec: json, csv (not
// for a summary-only kind), summary_csv, protobuf, then the kind's exports. Empty for a spec without a scenario.
std::vector<std::string> result_formats(const v1::JobSpec& spec);
bool offers_format(const v1::JobSpec& spec, const std::string& format);
// The kind's epoch_utc (defaults filled in), or "" for samples that are not calendar instants.
std::string result_epoch_utc(const v1::JobSpec& spec);

namespace kinds {
// Each defined in kinds/<name>_kind.cpp.
JobKind orbit();
JobKind attitude();
JobKind attitude_analysis();
JobKind inspection();
}  // namespace kinds

}  // namespace orbitlab::server
