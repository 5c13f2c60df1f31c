#pragma once
// Reading the engine's embedded CSV tables (engine/environment/data): lines of comma-separated
// fields. Lines starting with '#' are comments and empty lines are skipped; a CR before the LF
// is dropped. The fields are views into the text.

#include <string_view>
#include <vector>

namespace orbitlab::environment {

// Every data line split at commas; with `has_header`, the first data line is the header and left out.
std::vector<std::vector<std::string_view>> csv_fields(std::string_view text, bool has_header);

// The whole field as a number; throws std::invalid_argument naming `table` otherwise.
double csv_number(std::string_view field, std::string_view table);

}  // namespace orbitlab::environment
