#pragma once
// Small helpers the kinds' input mappings share: proto3 presence and repeated fields to the
// engine's optional and vector inputs.

#include <algorithm>
#include <cstdint>
#include <optional>
#include <vector>

#include <google/protobuf/repeated_field.h>

namespace orbitlab::server::kinds {

template <class T>
std::optional<double> optional_field(bool present, T value) {
  return present ? std::optional<double>(value) : std::nullopt;
}

inline std::vector<double> list(const google::protobuf::RepeatedField<double>& field) {
  return std::vector<double>(field.begin(), field.end());
}

// An unsigned count as the engine's int, saturated at `cap` (validation then names the field).
inline int bounded_count(std::uint32_t value, std::uint32_t cap) { return static_cast<int>(std::min(value, cap)); }

}  // namespace orbitlab::server::kinds
