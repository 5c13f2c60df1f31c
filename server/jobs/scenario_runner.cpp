#include "server/jobs/scenario_runner.h"

#include <algorithm>
#include <optional>
#include <stdexcept>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/unknown_field_set.h>

#include "server/jobs/job_kinds.h"

namespace orbitlab::server {

namespace {
constexpr std::size_t kMaxNameLength = 200;
constexpr std::size_t kMaxDescriptionLength = 4000;

using google::protobuf::FieldDescriptor;
using google::protobuf::Message;

// What protobuf itself lets through and the kinds would misread: field numbers this server's
// proto does not have (over gRPC they would be dropped silently — a client built from another
// orbitlab.proto — and the spec run as something else than was meant; JSON never gets here with
// one, json_mapping refuses it), and enum values the enum does not name (proto3 keeps them as
// numbers, on both transports, and a mapping would read them as its default). The first found.
std::optional<scenario::FieldError> first_unreadable_field(const Message& m, const std::string& path) {
  const auto& unknown = m.GetReflection()->GetUnknownFields(m);
  if (!unknown.empty()) {
    const int number = unknown.field(0).number();
    const std::string where = path.empty() ? "spec" : path;
    if (m.GetDescriptor()->IsReservedNumber(number)) {
      return scenario::FieldError{where, "field " + std::to_string(number) +
                                             " is no longer part of the API (README, API changelog): "
                                             "regenerate the client from today's orbitlab.proto"};
    }
    return scenario::FieldError{where, "field " + std::to_string(number) +
                                           " is not known to this server: was the client built from another orbitlab.proto?"};
  }
  const auto* reflection = m.GetReflection();
  std::vector<const FieldDescriptor*> fields;
  reflection->ListFields(m, &fields);
  for (const FieldDescriptor* f : fields) {
    const std::string here = path.empty() ? f->name() : path + "." + f->name();
    const int count = f->is_repeated() ? reflection->FieldSize(m, f) : 1;
    for (int k = 0; k < count; ++k) {
      const std::string at = f->is_repeated() ? here + "[" + std::to_string(k) + "]" : here;
      if (f->cpp_type() == FieldDescriptor::CPPTYPE_ENUM) {
        const int value = f->is_repeated() ? reflection->GetRepeatedEnumValue(m, f, k) : reflection->GetEnumValue(m, f);
        if (!f->enum_type()->FindValueByNumber(value)) return scenario::FieldError{at, unknown_enum_value(*f->enum_type(), value)};
      } else if (f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
        const Message& child = f->is_repeated() ? reflection->GetRepeatedMessage(m, f, k) : reflection->GetMessage(m, f);
        if (auto found = first_unreadable_field(child, at)) return found;
      }
    }
  }
  return std::nullopt;
}

}  // namespace

std::string scenario_kind(const v1::JobSpec& spec) {
  const JobKind* kind = find_job_kind(spec.scenario_case());
  return kind ? kind->name : "";
}

std::vector<scenario::FieldError> validate_spec(const v1::JobSpec& spec, const scenario::JobLimits& limits) {
  std::vector<scenario::FieldError> errors;
  if (auto unreadable = first_unreadable_field(spec, "")) return {*unreadable};
  if (spec.name().size() > kMaxNameLength) {
    errors.push_back({"name", "longer than " + std::to_string(kMaxNameLength) + " characters"});
  }
  if (spec.object_id().size() > 64 ||
      !std::all_of(spec.object_id().begin(), spec.object_id().end(), [](char c) { return c >= 0x20 && c <= 0x7e; })) {
    errors.push_back({"object_id", "at most 64 printable ASCII characters (an international designator such as 1998-067A)"});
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

std::unique_ptr<scenario::UnitPlan> plan_spec(const v1::JobSpec& spec) {
  const JobKind* kind = find_job_kind(spec.scenario_case());
  return kind && kind->plan ? kind->plan(spec) : nullptr;
}

std::string unknown_enum_value(const google::protobuf::EnumDescriptor& type, int value) {
  std::string names;
  for (int k = 0; k < type.value_count(); ++k) names += (k ? ", " : "") + type.value(k)->name();
  return std::to_string(value) + " is not a value of " + type.name() + " (" + names + ")";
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
