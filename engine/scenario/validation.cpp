#include "engine/scenario/validation.h"

#include <stdexcept>

#include "engine/core/time.h"

namespace orbitlab::scenario {

void require_epoch_utc(std::vector<FieldError>& errors, const std::string& path, const std::string& epoch_utc) {
  if (epoch_utc.empty()) return;
  try {
    const auto date = time::parse_iso8601(epoch_utc);
    if (date.year < 1972 || date.year > 2199) errors.push_back({path, "must lie between 1972 (UTC leap seconds) and 2199"});
  } catch (const std::invalid_argument& e) {
    errors.push_back({path, e.what()});
  }
}

}  // namespace orbitlab::scenario
