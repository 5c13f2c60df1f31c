#include "server/api/openapi.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <set>
#include <stdexcept>

namespace orbitlab::server {

namespace {

using google::protobuf::Descriptor;
using google::protobuf::EnumDescriptor;
using google::protobuf::FieldDescriptor;
using nlohmann::json;

std::string trimmed(std::string text) {
  // Comment lines keep their leading space ("// text" gives " text\n"): fold them into one paragraph.
  std::string out;
  bool space = false;
  for (const char c : text) {
    if (c == '\n' || c == ' ' || c == '\t') {
      space = !out.empty();
      continue;
    }
    if (space) out += ' ';
    space = false;
    out += c;
  }
  return out;
}

template <typename D>
std::string comment_of(const D* descriptor) {
  google::protobuf::SourceLocation location;
  if (!descriptor->GetSourceLocation(&location)) return "";
  std::string text = trimmed(location.leading_comments);
  const std::string trailing = trimmed(location.trailing_comments);
  if (!trailing.empty()) text += (text.empty() ? "" : " ") + trailing;
  return text;
}

std::string schema_ref(const std::string& full_name) { return "#/components/schemas/" + full_name; }

// The JSON mapping of the well-known types, which are not objects of their fields.
const std::map<std::string, json>& well_known_schemas() {
  static const std::map<std::string, json> schemas = {
      {"google.protobuf.Timestamp", {{"type", "string"}, {"format", "date-time"}}},
      {"google.protobuf.Duration", {{"type", "string"}, {"example", "1.5s"}}},
      {"google.protobuf.Struct", {{"type", "object"}, {"additionalProperties", true}}},
      {"google.protobuf.Value", json::object()},
      {"google.protobuf.ListValue", {{"type", "array"}, {"items", json::object()}}},
      {"google.protobuf.Empty", {{"type", "object"}}},
      {"google.protobuf.FieldMask", {{"type", "string"}}},
      {"google.protobuf.DoubleValue", {{"type", "number"}, {"format", "double"}}},
      {"google.protobuf.FloatValue", {{"type", "number"}, {"format", "float"}}},
      {"google.protobuf.Int64Value", {{"type", "string"}, {"format", "int64"}}},
      {"google.protobuf.UInt64Value", {{"type", "string"}, {"format", "int64"}}},
      {"google.protobuf.Int32Value", {{"type", "integer"}, {"format", "int32"}}},
      {"google.protobuf.UInt32Value", {{"type", "integer"}, {"format", "int64"}, {"minimum", 0}}},
      {"google.protobuf.BoolValue", {{"type", "boolean"}}},
      {"google.protobuf.StringValue", {{"type", "string"}}},
      {"google.protobuf.BytesValue", {{"type", "string"}, {"format", "byte"}}},
  };
  return schemas;
}

class SchemaBuilder {
 public:
  explicit SchemaBuilder(const google::protobuf::DescriptorPool& pool) : pool_(pool) {}

  // A $ref to the named message's schema, adding it (and all it reaches) to the components.
  json message_ref(const std::string& full_name) {
    const Descriptor* message = pool_.FindMessageTypeByName(full_name);
    if (!message) throw std::runtime_error("openapi: no message " + full_name + " in the descriptors");
    return reference(message);
  }

  json enum_ref(const std::string& full_name) {
    const EnumDescriptor* type = pool_.FindEnumTypeByName(full_name);
    if (!type) throw std::runtime_error("openapi: no enum " + full_name + " in the descriptors");
    return reference(type);
  }

  json take_components() { return std::move(components_); }

 private:
  json reference(const Descriptor* message) {
    if (const auto it = well_known_schemas().find(message->full_name()); it != well_known_schemas().end()) {
      return it->second;
    }
    if (!components_.contains(message->full_name())) {
      components_[message->full_name()] = json::object();  // placeholder: a message may reach itself
      components_[message->full_name()] = message_schema(message);
    }
    return {{"$ref", schema_ref(message->full_name())}};
  }

  json reference(const EnumDescriptor* type) {
    if (!components_.contains(type->full_name())) {
      json names = json::array();
      for (int k = 0; k < type->value_count(); ++k) names.push_back(type->value(k)->name());
      json schema = {{"type", "string"}, {"enum", names}};
      if (const std::string text = comment_of(type); !text.empty()) schema["description"] = text;
      components_[type->full_name()] = schema;
    }
    return {{"$ref", schema_ref(type->full_name())}};
  }

  json message_schema(const Descriptor* message) {
    json schema = {{"type", "object"}, {"additionalProperties", false}};
    std::string text = comment_of(message);
    json properties = json::object();
    for (int k = 0; k < message->field_count(); ++k) {
      const FieldDescriptor* field = message->field(k);
      properties[field->name()] = field_schema(field);
    }
    // A oneof's members are alternatives: at most one is set.
    json oneofs = json::object();
    for (int k = 0; k < message->real_oneof_decl_count(); ++k) {
      const auto* oneof = message->oneof_decl(k);  // real oneofs come before the synthetic ones
      json members = json::array();
      for (int f = 0; f < oneof->field_count(); ++f) members.push_back(oneof->field(f)->name());
      oneofs[oneof->name()] = members;
      std::string list;
      for (const auto& m : members) list += (list.empty() ? "" : ", ") + m.get<std::string>();
      text += (text.empty() ? "" : " ") + std::string("At most one of: ") + list + ".";
    }
    if (!text.empty()) schema["description"] = text;
    schema["properties"] = properties;
    if (!oneofs.empty()) schema["x-oneof"] = oneofs;
    return schema;
  }

  json value_schema(const FieldDescriptor* field) {
    switch (field->type()) {
      case FieldDescriptor::TYPE_DOUBLE: return {{"type", "number"}, {"format", "double"}};
      case FieldDescriptor::TYPE_FLOAT: return {{"type", "number"}, {"format", "float"}};
      case FieldDescriptor::TYPE_INT64:
      case FieldDescriptor::TYPE_SINT64:
      case FieldDescriptor::TYPE_SFIXED64: return {{"type", "string"}, {"format", "int64"}};
      case FieldDescriptor::TYPE_UINT64:
      case FieldDescriptor::TYPE_FIXED64:
        return {{"type", "string"}, {"format", "int64"}, {"pattern", "^[0-9]+$"}};
      case FieldDescriptor::TYPE_INT32:
      case FieldDescriptor::TYPE_SINT32:
      case FieldDescriptor::TYPE_SFIXED32: return {{"type", "integer"}, {"format", "int32"}};
      case FieldDescriptor::TYPE_UINT32:
      case FieldDescriptor::TYPE_FIXED32:
        return {{"type", "integer"}, {"format", "int64"}, {"minimum", 0}, {"maximum", 4294967295LL}};
      case FieldDescriptor::TYPE_BOOL: return {{"type", "boolean"}};
      case FieldDescriptor::TYPE_STRING: return {{"type", "string"}};
      case FieldDescriptor::TYPE_BYTES: return {{"type", "string"}, {"format", "byte"}};
      case FieldDescriptor::TYPE_ENUM: return reference(field->enum_type());
      case FieldDescriptor::TYPE_MESSAGE:
      case FieldDescriptor::TYPE_GROUP: return reference(field->message_type());
    }
    throw std::runtime_error("openapi: field " + field->full_name() + " of an unknown type");
  }

  json field_schema(const FieldDescriptor* field) {
    json schema;
    if (field->is_map()) {
      schema = {{"type", "object"}, {"additionalProperties", value_schema(field->message_type()->map_value())}};
    } else if (field->is_repeated()) {
      schema = {{"type", "array"}, {"items", value_schema(field)}};
    } else {
      schema = value_schema(field);
    }
    std::string text = comment_of(field);
    if (field->has_optional_keyword()) text += (text.empty() ? "" : " ") + std::string("Optional: absent means unset.");
    if (text.empty()) return schema;
    // A $ref takes no siblings in OpenAPI 3.0: a described reference is wrapped.
    if (schema.contains("$ref")) return {{"allOf", json::array({schema})}, {"description", text}};
    schema["description"] = text;
    return schema;
  }

  const google::protobuf::DescriptorPool& pool_;
  json components_ = json::object();
};

std::string tag_of(const std::string& path) {
  if (path.rfind("/v1/jobs", 0) == 0) return "jobs";
  if (path.rfind("/v1/presets", 0) == 0) return "presets";
  return "server";
}

json parameter_schema(SchemaBuilder& schemas, const QueryParameter& parameter) {
  // A proto enum's names, as its component lists them (the description says what else is taken).
  if (!parameter.enum_message.empty()) return schemas.enum_ref(parameter.enum_message);
  json schema = {{"type", parameter.type}};
  if (!parameter.values.empty()) schema["enum"] = parameter.values;
  if (parameter.minimum) schema["minimum"] = *parameter.minimum;
  return schema;
}

json security_of(RouteAccess access) {
  // {} last: a server started without --tokens takes requests with no token at all.
  switch (access) {
    case RouteAccess::kOpen: return json::array();
    case RouteAccess::kCaller:
    case RouteAccess::kAdmin: return json::array({{{"bearerToken", json::array()}}, json::object()});
    case RouteAccess::kCallerOrQueryToken:
      return json::array({{{"bearerToken", json::array()}}, {{"queryToken", json::array()}}, json::object()});
  }
  return json::array();
}

json answer_schema(SchemaBuilder& schemas, const RouteAnswer& answer) {
  if (answer.event_stream) {
    return {{"type", "string"},
            {"description", "text/event-stream; each event's data line is a " + answer.message + " as JSON"}};
  }
  if (!answer.message.empty()) return schemas.message_ref(answer.message);
  if (!answer.schema_json.empty()) return json::parse(answer.schema_json);
  return {{"type", "string"}};
}

json operation(SchemaBuilder& schemas, const RouteSpec& route, const std::map<std::string, json>& examples) {
  json op = {{"operationId", route.operation_id}, {"summary", route.summary}, {"tags", json::array({tag_of(route.path)})}};
  if (!route.description.empty()) op["description"] = route.description;
  json parameters = json::array();
  for (std::size_t open = route.path.find('{'); open != std::string::npos; open = route.path.find('{', open + 1)) {
    const std::string name = route.path.substr(open + 1, route.path.find('}', open) - open - 1);
    const auto& known = path_parameters();
    const auto it = std::find_if(known.begin(), known.end(), [&](const auto& p) { return p.first == name; });
    if (it == known.end()) throw std::runtime_error("openapi: path parameter {" + name + "} is not described");
    parameters.push_back({{"name", name}, {"in", "path"}, {"required", true}, {"description", it->second},
                          {"schema", {{"type", "string"}}}});
  }
  for (const QueryParameter& parameter : route.query) {
    parameters.push_back({{"name", parameter.name}, {"in", "query"}, {"required", false},
                          {"description", parameter.description}, {"schema", parameter_schema(schemas, parameter)}});
  }
  for (const std::string& header : route.request_headers) {
    parameters.push_back({{"name", header}, {"in", "header"}, {"required", false}, {"schema", {{"type", "string"}}}});
  }
  if (!parameters.empty()) op["parameters"] = parameters;
  if (!route.request_message.empty()) {
    json media = {{"schema", schemas.message_ref(route.request_message)}};
    if (const auto it = examples.find(route.request_example); it != examples.end()) media["example"] = it->second;
    op["requestBody"] = {{"required", true}, {"content", {{"application/json", media}}}};
  }
  json responses = json::object();
  for (const RouteAnswer& answer : route.answers) {
    json& response = responses[std::to_string(answer.status)];
    const std::string before = response.is_object() ? response.value("description", "") : "";
    response["description"] = before.empty() ? answer.description : before + "; " + answer.description;
    if (answer.media_type.empty()) continue;
    json media = {{"schema", answer_schema(schemas, answer)}};
    if (answer.event_stream) media["x-event-data"] = schemas.message_ref(answer.message);
    json& content = response["content"];
    if (content.contains(answer.media_type)) {  // two bodies of one type (a Result or a CZML document)
      json& schema = content[answer.media_type]["schema"];
      if (!schema.contains("oneOf")) schema = {{"oneOf", json::array({schema})}};
      schema["oneOf"].push_back(media["schema"]);
    } else {
      content[answer.media_type] = media;
    }
    if (answer.status == 201 && route.method == "POST") {
      response["headers"]["Location"] = {{"description", "The new job's URL"}, {"schema", {{"type", "string"}}}};
    }
  }
  if (route.access != RouteAccess::kOpen) {
    responses["401"] = {{"$ref", "#/components/responses/Unauthenticated"}};
    responses["429"] = {{"$ref", "#/components/responses/RateLimited"}};
  }
  if (route.access == RouteAccess::kAdmin) responses["403"] = {{"$ref", "#/components/responses/Error"}};
  responses["default"] = {{"$ref", "#/components/responses/Error"}};
  op["responses"] = responses;
  op["security"] = security_of(route.access);
  return op;
}

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
  return text;
}

}  // namespace

json openapi_document(const google::protobuf::DescriptorPool& pool, const std::vector<RouteSpec>& routes,
                      const std::string& version, const std::map<std::string, json>& examples) {
  SchemaBuilder schemas(pool);
  json paths = json::object();
  for (const RouteSpec& route : routes) {
    json& item = paths[route.path];
    const std::string method = lower(route.method);
    if (item.contains(method)) throw std::runtime_error("openapi: two routes " + route.method + " " + route.path);
    item[method] = operation(schemas, route, examples);
  }
  json components = {{"schemas", schemas.take_components()}};
  components["schemas"]["Error"] = json::parse(error_body_schema_json());
  const json error_content = {{"application/json", {{"schema", {{"$ref", "#/components/schemas/Error"}}}}}};
  components["responses"] = {
      {"Error", {{"description", "An error: status and message say which (400 lists the fields by path)"},
                 {"content", error_content}}},
      {"Unauthenticated", {{"description", "No valid token (the server was started with --tokens)"},
                           {"headers", {{"WWW-Authenticate", {{"schema", {{"type", "string"}}}}}}},
                           {"content", error_content}}},
      {"RateLimited", {{"description", "Too many requests for this token; retry after Retry-After seconds"},
                       {"headers", {{"Retry-After", {{"schema", {{"type", "integer"}}}}}}},
                       {"content", error_content}}},
  };
  components["securitySchemes"] = {
      {"bearerToken", {{"type", "http"}, {"scheme", "bearer"},
                       {"description", "An access token of the server's --tokens file (README, Operating orbitlab)"}}},
      {"queryToken", {{"type", "apiKey"}, {"in", "query"}, {"name", "access_token"},
                      {"description", "The same token as a query parameter, for EventSource and download links"}}},
  };
  return {
      {"openapi", "3.0.3"},
      {"info",
       {{"title", "orbitlab"},
        {"version", version},
        {"description",
         "Spacecraft flight dynamics and control jobs: submit a JobSpec, watch its events, fetch its result. "
         "Bodies are protobuf's JSON mapping of proto/orbitlab/v1/orbitlab.proto (proto field names); the same "
         "API is served over gRPC (JobService, with server reflection)."}}},
      {"tags", json::array({{{"name", "jobs"}, {"description", "Submit, watch, cancel and fetch jobs"}},
                            {{"name", "presets"}, {"description", "Example jobs"}},
                            {{"name", "server"}, {"description", "Identity, probes, metrics, this document"}}})},
      {"paths", paths},
      {"components", components},
  };
}

}  // namespace orbitlab::server
