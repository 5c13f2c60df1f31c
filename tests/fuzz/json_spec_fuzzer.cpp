// libFuzzer target: the JSON job-spec parser (server/api/json_mapping) and the validation of what
// it accepts (server/jobs/scenario_runner). Properties beyond "no crash, no sanitizer report":
// a spec that parses prints back to JSON that parses to the same message (values compared with
// ==, so -0 equals 0, which protobuf's JSON parser does not keep; NaN equals NaN), and validation
// of it never throws.
#include <cstddef>
#include <cstdint>
#include <string>

#include <google/protobuf/util/field_comparator.h>
#include <google/protobuf/util/message_differencer.h>

#include "orbitlab/v1/orbitlab.pb.h"
#include "server/api/json_mapping.h"
#include "server/jobs/scenario_runner.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  orbitlab::v1::JobSpec spec;
  orbitlab::server::JsonError error;
  if (!orbitlab::server::from_json(text, spec, error)) {
    if (error.text().empty()) __builtin_trap();  // a refusal always says why
    return 0;
  }
  orbitlab::v1::JobSpec again;
  if (!orbitlab::server::from_json(orbitlab::server::to_json(spec), again, error)) __builtin_trap();
  google::protobuf::util::DefaultFieldComparator comparator;
  comparator.set_treat_nan_as_equal(true);
  google::protobuf::util::MessageDifferencer differencer;
  differencer.set_field_comparator(&comparator);
  if (!differencer.Compare(spec, again)) __builtin_trap();
  orbitlab::scenario::JobLimits limits;
  (void)orbitlab::server::validate_spec(spec, limits);
  (void)orbitlab::server::scenario_kind(spec);
  return 0;
}
