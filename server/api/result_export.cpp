#include "server/api/result_export.h"

#include <charconv>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <map>

#include "engine/core/time.h"
#include "engine/scenario/orbit_scenario.h"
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

}  // namespace

std::string result_csv(const v1::Result& result) {
  std::string out = "t_s";
  for (const auto& c : result.columns()) out += ',' + c.name() + unit_suffix(c.unit());
  out += '\n';
  for (const auto& s : result.samples()) {
    out += number(s.t_s());
    for (double v : s.values()) out += ',' + number(v);
    out += '\n';
  }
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
  if (job.kind() != "orbit") {
    throw JobError(JobError::Code::kFailedPrecondition,
                   "format oem applies to orbit jobs; job " + job.id() + " is " + job.kind());
  }
  std::map<std::string, int> index;
  for (int k = 0; k < result.columns_size(); ++k) index[result.columns(k).name()] = k;
  const char* names[] = {"x", "y", "z", "vx", "vy", "vz"};
  int columns[6];
  for (int k = 0; k < 6; ++k) {
    const auto it = index.find(names[k]);
    if (it == index.end()) {
      throw JobError(JobError::Code::kFailedPrecondition, "result has no column " + std::string(names[k]));
    }
    columns[k] = it->second;
  }
  const std::string epoch_text =
      job.spec().orbit().epoch_utc().empty() ? scenario::kDefaultEpochUtc : job.spec().orbit().epoch_utc();
  const time::JulianDate epoch = time::julian_date(time::parse_iso8601(epoch_text));
  const auto at = [&](double t_s) { return time::format_iso8601(epoch.plus_seconds(t_s), 3); };
  const std::string object = job.spec().name().empty() ? job.id() : job.spec().name();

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

}  // namespace orbitlab::server
