#include "engine/environment/csv_text.h"

#include <charconv>
#include <stdexcept>
#include <string>

namespace orbitlab::environment {

std::vector<std::vector<std::string_view>> csv_fields(std::string_view text, bool has_header) {
  std::vector<std::vector<std::string_view>> rows;
  bool header_seen = !has_header;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    start = end + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty() || line.front() == '#') continue;
    if (!header_seen) {
      header_seen = true;
      continue;
    }
    std::vector<std::string_view> fields;
    std::size_t from = 0;
    for (;;) {
      const std::size_t comma = line.find(',', from);
      fields.push_back(line.substr(from, comma == std::string_view::npos ? std::string_view::npos : comma - from));
      if (comma == std::string_view::npos) break;
      from = comma + 1;
    }
    rows.push_back(std::move(fields));
  }
  return rows;
}

double csv_number(std::string_view field, std::string_view table) {
  double value = 0;
  const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), value);
  if (ec != std::errc() || end != field.data() + field.size()) {
    throw std::invalid_argument(std::string(table) + ": not a number: " + std::string(field));
  }
  return value;
}

}  // namespace orbitlab::environment
