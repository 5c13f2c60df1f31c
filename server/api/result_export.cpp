#include "server/api/result_export.h"

#include <array>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <map>

#include "engine/core/time.h"
#include "engine/scenario/orbit_scenario.h"
#include "server/jobs/job_kinds.h"
#include "server/jobs/job_manager.h"

namespace orbitlab::server {

namespace {

std::string number(double v) {
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, v);
  return ec == std::errc() ? std::string(buffer, end) : std::string("nan");
}

std::string unit_suffix(const std::string& unit) {
  if (unit.empty() || unit == "1") return "";
  std::string out = "_";
  for (char c : unit) {
    if (c == '/') {
      out += "_per_";
    } else {
      out += c;
    }
  }
  return out;
}

// Column positions of `names` in the result; JobError when one is missing.
template <std::size_t N>
std::array<int, N> column_indices(const v1::Result& result, const char* const (&names)[N]) {
  std::map<std::string, int> index;
  for (int k = 0; k < result.columns_size(); ++k) index[result.columns(k).name()] = k;
  std::array<int, N> columns{};
  for (std::size_t k = 0; k < N; ++k) {
    const auto it = index.find(names[k]);
    if (it == index.end()) {
      throw JobError(JobError::Code::kFailedPrecondition, "result has no column " + std::string(names[k]));
    }
    columns[k] = it->second;
  }
  return columns;
}

// The job's epoch and a formatter of "epoch + t" in UTC with milliseconds.
auto epoch_formatter(const std::string& epoch_utc) {
  const time::JulianDate epoch =
      time::julian_date(time::parse_iso8601(epoch_utc.empty() ? scenario::kDefaultEpochUtc : epoch_utc));
  return [epoch](double t_s) { return time::format_iso8601(epoch.plus_seconds(t_s), 3); };
}

std::string object_name(const v1::Job& job) { return job.spec().name().empty() ? job.id() : job.spec().name(); }

}  // namespace

std::string result_csv_header(const v1::Result& result) {
  std::string out = result.has_abscissa() ? result.abscissa().name() + unit_suffix(result.abscissa().unit()) : "t_s";
  for (const auto& c : result.columns()) out += ',' + c.name() + unit_suffix(c.unit());
  out += '\n';
  return out;
}

void append_csv_row(std::string& out, const v1::Sample& sample) {
  out += number(sample.t_s());
  for (double v : sample.values()) out += ',' + number(v);
  out += '\n';
}

std::string result_csv(const v1::Result& result) {
  std::string out = result_csv_header(result);
  for (const auto& s : result.samples()) append_csv_row(out, s);
  return out;
}

std::string utc_now_iso8601() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t seconds = std::chrono::system_clock::to_time_t(now);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%S", &utc);
  return buffer;
}

std::string result_oem(const v1::Job& job, const v1::Result& result,
                       const std::string& creation_date_utc) {
  if (!offers_format(job.spec(), "oem")) {
    throw JobError(JobError::Code::kFailedPrecondition,
                   "format oem applies to orbit jobs; job " + job.id() + " is " + job.kind());
  }
  static constexpr const char* kNames[] = {"x", "y", "z", "vx", "vy", "vz"};
  const auto columns = column_indices(result, kNames);
  const auto at = epoch_formatter(job.spec().orbit().epoch_utc());
  const std::string object = object_name(job);

  std::string out;
  out += "CCSDS_OEM_VERS = 2.0\n";
  out += "CREATION_DATE = " + creation_date_utc + "\n";
  out += "ORIGINATOR = orbitlab\n\n";
  out += "META_START\n";
  out += "OBJECT_NAME = " + object + "\n";
  out += "OBJECT_ID = " + job.id() + "\n";
  out += "CENTER_NAME = EARTH\n";
  out += "REF_FRAME = MOD\n";
  out += "TIME_SYSTEM = UTC\n";
  if (result.samples_size() > 0) {
    out += "START_TIME = " + at(result.samples(0).t_s()) + "\n";
    out += "STOP_TIME = " + at(result.samples(result.samples_size() - 1).t_s()) + "\n";
  }
  out += "META_STOP\n\n";
  out += "COMMENT orbitlab job " + job.id() + ": RK4 propagation, mean equator and equinox of date\n";
  out += "COMMENT (no nutation), units km and km/s\n";
  for (const auto& s : result.samples()) {
    out += at(s.t_s());
    for (int k = 0; k < 6; ++k) {
      char buffer[40];
      std::snprintf(buffer, sizeof buffer, " %.9f", s.values(columns[k]));
      out += buffer;
    }
    out += '\n';
  }
  return out;
}

std::string result_aem(const v1::Job& job, const v1::Result& result,
                       const std::string& creation_date_utc) {
  if (!offers_format(job.spec(), "aem")) {
    throw JobError(JobError::Code::kFailedPrecondition,
                   "format aem applies to attitude jobs of the full model (the simplified model has "
                   "no inertial orbit); job " + job.id() + " is " + job.kind());
  }
  static constexpr const char* kNames[] = {"q1", "q2", "q3", "q4"};
  const auto columns = column_indices(result, kNames);
  const auto at = epoch_formatter(job.spec().attitude().orbit().epoch_utc());

  std::string out;
  out += "CCSDS_AEM_VERS = 1.0\n";
  out += "CREATION_DATE = " + creation_date_utc + "\n";
  out += "ORIGINATOR = orbitlab\n\n";
  out += "META_START\n";
  out += "OBJECT_NAME = " + object_name(job) + "\n";
  out += "OBJECT_ID = " + job.id() + "\n";
  out += "CENTER_NAME = EARTH\n";
  out += "REF_FRAME_A = MOD\n";
  out += "REF_FRAME_B = SC_BODY_1\n";
  out += "ATTITUDE_DIR = A2B\n";
  out += "TIME_SYSTEM = UTC\n";
  if (result.samples_size() > 0) {
    out += "START_TIME = " + at(result.samples(0).t_s()) + "\n";
    out += "STOP_TIME = " + at(result.samples(result.samples_size() - 1).t_s()) + "\n";
  }
  out += "ATTITUDE_TYPE = QUATERNION\n";
  out += "QUATERNION_TYPE = LAST\n";
  out += "META_STOP\n\n";
  out += "COMMENT orbitlab job " + job.id() + ": seed 000 full model; inertial frame = mean equator and\n";
  out += "COMMENT equinox of date (no nutation); body axes x1 along the cylinder, x2 normal to the panels\n";
  out += "DATA_START\n";
  for (const auto& s : result.samples()) {
    out += at(s.t_s());
    for (int k : columns) {
      char buffer[40];
      std::snprintf(buffer, sizeof buffer, " %.12f", s.values(k));
      out += buffer;
    }
    out += '\n';
  }
  out += "DATA_STOP\n";
  return out;
}

TextExport export_result(const std::string& format, const v1::Job& job, const v1::Result& result) {
  if (format == "oem") return {result_oem(job, result, utc_now_iso8601()), "application/ccsds-oem", job.id() + ".oem"};
  if (format == "aem") return {result_aem(job, result, utc_now_iso8601()), "application/ccsds-aem", job.id() + ".aem"};
  return {result_csv(result), "text/csv", job.id() + ".csv"};
}

}  // namespace orbitlab::server
