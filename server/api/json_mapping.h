#pragma once
// JSON <-> protobuf through protobuf's own JSON mapping, so REST and gRPC share one schema.
// Output uses the proto field names (snake_case) and prints default values, so every field a
// client looks for (`id`, `state`, `progress`) is always present.

#include <string>

#include <google/protobuf/message.h>

namespace orbitlab::server {

std::string to_json(const google::protobuf::Message& message);

struct JsonError {
  std::string path;     // field path such as "orbit.foo"; empty when the document is unreadable
  std::string message;  // the reason, without the path
  std::string text() const { return path.empty() ? message : path + ": " + message; }
};

// Parses `json` into `message`; unknown fields and wrong JSON types are rejected with the field
// path. Returns false and fills `error` on failure.
bool from_json(const std::string& json, google::protobuf::Message& message, JsonError& error);

}  // namespace orbitlab::server
