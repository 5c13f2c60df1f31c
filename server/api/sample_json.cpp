#include "server/api/sample_json.h"

#include <charconv>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "server/api/json_mapping.h"

namespace orbitlab::server {

namespace {

// printf's "%.{precision}g" of a number given by its significant digits (no trailing zeros) and
// decimal exponent: fixed notation unless the exponent is below -4 or not below the precision.
void append_general(std::string& out, bool negative, std::string_view digits, int exponent, int precision) {
  if (negative) out += '-';
  if (exponent < -4 || exponent >= precision) {
    out += digits[0];
    if (digits.size() > 1) {
      out += '.';
      out.append(digits.substr(1));
    }
    out += exponent < 0 ? "e-" : "e+";
    const int magnitude = exponent < 0 ? -exponent : exponent;
    if (magnitude < 10) out += '0';
    out += std::to_string(magnitude);
  } else if (exponent < 0) {
    out += "0.";
    out.append(static_cast<std::size_t>(-exponent - 1), '0');
    out.append(digits);
  } else {
    const std::size_t integer_digits = static_cast<std::size_t>(exponent) + 1;
    if (digits.size() <= integer_digits) {
      out.append(digits);
      out.append(integer_digits - digits.size(), '0');
    } else {
      out.append(digits.substr(0, integer_digits));
      out += '.';
      out.append(digits.substr(integer_digits));
    }
  }
}

// Splits std::to_chars' scientific form "-d.ddde-XX" into sign, digits without trailing zeros
// and exponent.
void split_scientific(std::string_view text, bool& negative, std::string& digits, int& exponent) {
  negative = text.front() == '-';
  if (negative) text.remove_prefix(1);
  const std::size_t e = text.find('e');
  digits.clear();
  for (const char c : text.substr(0, e)) {
    if (c != '.') digits += c;
  }
  while (digits.size() > 1 && digits.back() == '0') digits.pop_back();
  std::from_chars(text.data() + e + (text[e + 1] == '+' ? 2 : 1), text.data() + text.size(), exponent);
}

}  // namespace

// protobuf prints "%.15g", or "%.17g" when that does not read back as the same double. The
// shortest round-trip digits (std::to_chars, fast) decide which: with at most 15 of them they
// are exactly what %.15g prints (a double's half-ulp is below half a unit of its 15th digit);
// with more, %.17g is needed and printed by to_chars with that precision. (Subnormals aside.)
void append_json_double(std::string& out, double value) {
  if (std::isnan(value)) {
    out += "\"NaN\"";
    return;
  }
  if (std::isinf(value)) {
    out += value > 0 ? "\"Infinity\"" : "\"-Infinity\"";
    return;
  }
  char buffer[40];
  auto printed = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::scientific);
  bool negative = false;
  thread_local std::string digits;
  int exponent = 0;
  split_scientific(std::string_view(buffer, static_cast<std::size_t>(printed.ptr - buffer)), negative, digits, exponent);
  int precision = 15;
  if (value != 0 && std::fabs(value) < std::numeric_limits<double>::min()) {
    // Subnormals have fewer bits than the argument above needs: print %.15g and check it.
    printed = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::scientific, 14);
    double read_back = 0;
    std::from_chars(buffer, printed.ptr, read_back);
    if (read_back != value) {
      precision = 17;
      printed = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::scientific, 16);
    }
    split_scientific(std::string_view(buffer, static_cast<std::size_t>(printed.ptr - buffer)), negative, digits, exponent);
  } else if (digits.size() > 15) {
    precision = 17;
    printed = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::scientific, 16);
    split_scientific(std::string_view(buffer, static_cast<std::size_t>(printed.ptr - buffer)), negative, digits, exponent);
  }
  append_general(out, negative, digits, exponent, precision);
}

void append_sample_json(std::string& out, const v1::Sample& sample) {
  out += "{\"t_s\":";
  append_json_double(out, sample.t_s());
  out += ",\"values\":[";
  for (int k = 0; k < sample.values_size(); ++k) {
    if (k > 0) out += ',';
    append_json_double(out, sample.values(k));
  }
  out += "]}";
}

JsonAroundSamples json_around_samples(const google::protobuf::Message& message_without_samples) {
  const std::string whole = to_json(message_without_samples);
  // Unescaped quotes cannot occur inside a JSON string, so this is the field itself.
  constexpr std::string_view kEmpty = "\"samples\":[]";
  const std::size_t at = whole.find(kEmpty);
  if (at == std::string::npos) throw std::logic_error("json_around_samples: no empty samples field");
  const std::size_t split = at + kEmpty.size() - 1;
  return {whole.substr(0, split), whole.substr(split)};
}

std::string sample_batch_json(const v1::SampleBatch& batch) {
  // The frame is every field but the samples (copying the samples only to drop them would cost
  // an allocation each). Most batches have no header: their frame is known without protobuf.
  JsonAroundSamples around;
  if (batch.columns_size() == 0 && !batch.has_abscissa()) {
    around = {"{\"columns\":[],\"samples\":[", "],\"dropped\":\"" + std::to_string(batch.dropped()) + "\"}"};
  } else {
    v1::SampleBatch frame;
    *frame.mutable_columns() = batch.columns();
    if (batch.has_abscissa()) *frame.mutable_abscissa() = batch.abscissa();
    frame.set_dropped(batch.dropped());
    around = json_around_samples(frame);
  }
  std::string out;
  out.reserve(around.before.size() + around.after.size() + 256 * static_cast<std::size_t>(batch.samples_size()));
  out += around.before;
  for (int k = 0; k < batch.samples_size(); ++k) {
    if (k > 0) out += ',';
    append_sample_json(out, batch.samples(k));
  }
  out += around.after;
  return out;
}

std::string job_event_json(const v1::JobEvent& event,
                           const std::function<std::string(const v1::Job&)>& job_json) {
  std::string out = "{\"sequence\":\"" + std::to_string(event.sequence()) + "\"";
  if (event.has_samples()) {
    out += ",\"samples\":" + sample_batch_json(event.samples());
  } else if (event.has_status()) {
    out += ",\"status\":" + job_json(event.status());
  } else if (event.has_unit_rows()) {
    out += ",\"unit_rows\":" + to_json(event.unit_rows());
  }
  out += '}';
  return out;
}

}  // namespace orbitlab::server
