#include "server/jobs/job_kinds.h"

#include <algorithm>

namespace orbitlab::server {

const std::vector<JobKind>& job_kinds() {
  static const std::vector<JobKind> table = {
      kinds::orbit(),
      kinds::attitude(),
      kinds::attitude_analysis(),
      kinds::inspection(),
  };
  return table;
}

const JobKind* find_job_kind(v1::JobSpec::ScenarioCase scenario_case) {
  for (const JobKind& kind : job_kinds()) {
    if (kind.scenario_case == scenario_case) return &kind;
  }
  return nullptr;
}

std::vector<std::string> result_formats(const v1::JobSpec& spec) {
  const JobKind* kind = find_job_kind(spec.scenario_case());
  if (!kind) return {};
  std::vector<std::string> formats = {"json", "csv", "summary_csv", "protobuf"};
  if (kind->summary_only) formats.erase(formats.begin() + 1);  // a CSV of no samples is a header
  for (auto& format : kind->exports(spec)) formats.push_back(std::move(format));
  return formats;
}

bool offers_format(const v1::JobSpec& spec, const std::string& format) {
  const auto formats = result_formats(spec);
  return std::find(formats.begin(), formats.end(), format) != formats.end();
}

std::string result_epoch_utc(const v1::JobSpec& spec) {
  const JobKind* kind = find_job_kind(spec.scenario_case());
  return kind && kind->epoch_utc ? kind->epoch_utc(spec) : std::string();
}

}  // namespace orbitlab::server
