#pragma once
// PresetCatalog: the named example jobs of GET /v1/presets. Each preset P is the file
// clients/examples/P.json (compiled into the server at build time), whose body is a JobSpec
// accepted unchanged by POST /v1/jobs; its `name` is P and its `description` says what it shows.

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "orbitlab/v1/orbitlab.pb.h"

namespace orbitlab::server {

class PresetCatalog {
 public:
  // (file stem, JSON text) pairs; throws std::runtime_error if a text is not a valid JobSpec or
  // its name differs from its file stem.
  explicit PresetCatalog(const std::vector<std::pair<std::string, std::string>>& sources);
  // The catalogue compiled into this binary.
  static PresetCatalog built_in();

  const std::vector<v1::Preset>& all() const { return presets_; }
  std::optional<v1::Preset> find(std::string_view name) const;

 private:
  std::vector<v1::Preset> presets_;
};

}  // namespace orbitlab::server
