#include "server/api/json_mapping.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/util/json_util.h>
#include <nlohmann/json.hpp>

namespace orbitlab::server {

namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;

constexpr int kMaxJsonDepth = 32;

const FieldDescriptor* find_field(const Descriptor* d, const std::string& key) {
  if (const FieldDescriptor* f = d->FindFieldByName(key)) return f;
  for (int k = 0; k < d->field_count(); ++k) {
    if (d->field(k)->json_name() == key) return d->field(k);
  }
  return nullptr;
}

std::string join(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

// Finds the first field the message type does not have, or a value of the wrong JSON type,
// walking the parsed document along the descriptor. protobuf's own parser rejects the same
// documents, but its messages do not name the full path.
JsonError first_schema_error(const nlohmann::json& value, const Descriptor* d,
                             const std::string& path) {
  if (!value.is_object()) return {path.empty() ? "body" : path, "expected a JSON object"};
  for (const auto& [key, item] : value.items()) {
    const FieldDescriptor* f = find_field(d, key);
    const std::string here = join(path, key);
    if (!f && d->IsReservedName(key)) {
      return {here, "no longer a field here: the API moved it (README, API changelog; `orbitlab upgrade-spec` rewrites a spec)"};
    }
    if (!f) return {here, "unknown field"};
    if (item.is_null()) continue;
    if (f->is_repeated() && !f->is_map()) {
      if (!item.is_array()) return {here, "expected an array"};
      continue;
    }
    switch (f->cpp_type()) {
      case FieldDescriptor::CPPTYPE_MESSAGE:
        if (f->message_type()->file()->package() == "orbitlab.v1") {
          if (JsonError error = first_schema_error(item, f->message_type(), here);
              !error.message.empty()) {
            return error;
          }
        }
        break;
      case FieldDescriptor::CPPTYPE_DOUBLE:
      case FieldDescriptor::CPPTYPE_FLOAT:
        if (!item.is_number() && !item.is_string()) return {here, "expected a number"};
        break;
      case FieldDescriptor::CPPTYPE_INT32:
      case FieldDescriptor::CPPTYPE_INT64:
      case FieldDescriptor::CPPTYPE_UINT32:
      case FieldDescriptor::CPPTYPE_UINT64:
        if (!item.is_number_integer() && !item.is_string()) return {here, "expected an integer"};
        break;
      case FieldDescriptor::CPPTYPE_BOOL:
        if (!item.is_boolean()) return {here, "expected true or false"};
        break;
      case FieldDescriptor::CPPTYPE_STRING:
        if (!item.is_string()) return {here, "expected a string"};
        break;
      case FieldDescriptor::CPPTYPE_ENUM:
        if (item.is_string() && !f->enum_type()->FindValueByName(item.get<std::string>())) {
          return {here, "unknown value \"" + item.get<std::string>() + "\""};
        }
        if (!item.is_string() && !item.is_number_integer()) {
          return {here, "expected an enum name"};
        }
        break;
    }
  }
  return {};
}

}  // namespace

std::string to_json(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  std::string out;
  (void)google::protobuf::util::MessageToJsonString(message, &out, options);
  return out;
}

bool from_json(const std::string& json, google::protobuf::Message& message, JsonError& error) {
  int depth_exceeded = 0;
  const auto limit_depth = [&](int depth, nlohmann::json::parse_event_t, nlohmann::json&) {
    if (depth > kMaxJsonDepth) depth_exceeded = depth;
    return depth <= kMaxJsonDepth;
  };
  nlohmann::json document;
  try {
    document = nlohmann::json::parse(json, limit_depth);
  } catch (const nlohmann::json::exception& e) {
    // parse_error, and out_of_range for numbers past a double (1e400): found by the fuzzer.
    error = {"", std::string("malformed JSON: ") + e.what()};
    return false;
  }
  if (depth_exceeded) {
    error = {"", "JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels"};
    return false;
  }
  if (JsonError schema_error = first_schema_error(document, message.GetDescriptor(), "");
      !schema_error.message.empty()) {
    error = schema_error;
    return false;
  }
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(json, &message, options);
  if (!status.ok()) {
    error = {"", "invalid job spec: " + std::string(status.message())};
    return false;
  }
  return true;
}

}  // namespace orbitlab::server
