#include "server/api/result_export.h"

#include <array>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <map>

#include <nlohmann/json.hpp>

#include <Eigen/Geometry>

#include "engine/core/constants.h"
#include "engine/core/frames.h"
#include "engine/core/inertial_frames.h"
#include "engine/core/time.h"
#include "engine/scenario/orbit_scenario.h"
#include "server/jobs/job_kinds.h"
#include "server/jobs/job_manager.h"
#include "server/jobs/kinds/orbit_kind.h"

namespace orbitlab::server {

namespace {

std::string number(double v) {
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, v);
  return ec == std::errc() ? std::string(buffer, end) : std::string("nan");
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

// The job's epoch (UTC; unset: the engine's default).
time::JulianDate job_epoch(const std::string& epoch_utc) {
  return time::julian_date(time::parse_iso8601(epoch_utc.empty() ? scenario::kDefaultEpochUtc : epoch_utc));
}

// A formatter of "epoch + t" in UTC with milliseconds.
auto epoch_formatter(const std::string& epoch_utc) {
  return [epoch = job_epoch(epoch_utc)](double t_s) { return time::format_iso8601(epoch.plus_seconds(t_s), 3); };
}

// The header's note on a partial result (a run that failed or was cancelled).
std::string partial_comment(const v1::Job& job, const v1::Result& result) {
  if (!result.partial()) return "";
  std::string state = v1::JobState_Name(job.state());
  if (state.rfind("JOB_STATE_", 0) == 0) state = state.substr(10);
  return "COMMENT partial: the job " + (state == "CANCELLED" ? std::string("was cancelled") : "failed") +
         " while it ran; these are its samples up to where it stopped\n";
}

std::string object_name(const v1::Job& job) { return job.spec().name().empty() ? job.id() : job.spec().name(); }

}  // namespace

std::string csv_unit_token(const std::string& unit) {
  if (unit.empty() || unit == "1") return "nd";
  std::string out;
  for (const char c : unit) {
    if (c == '/') {
      out += "_per_";
    } else if (c != ' ' && c != '^') {  // factors written together, powers as digits
      out += c;
    }
  }
  return out;
}

CsvWriter::CsvWriter(const v1::Result& header, const std::string& epoch_utc) {
  head_ = header.has_abscissa() ? header.abscissa().name() + "_" + csv_unit_token(header.abscissa().unit()) : "t_s";
  // A result by abscissa (theta0, x0, trial) has no instants to place in calendar time.
  if (!header.has_abscissa() && !epoch_utc.empty()) {
    epoch_ = job_epoch(epoch_utc);
    head_ += ",utc_iso8601";
  }
  for (const auto& c : header.columns()) head_ += ',' + c.name() + "_" + csv_unit_token(c.unit());
  head_ += '\n';
}

void CsvWriter::append_row(std::string& out, const v1::Sample& sample) const {
  out += number(sample.t_s());
  if (epoch_) out += ',' + time::format_iso8601(epoch_->plus_seconds(sample.t_s()), 3) + 'Z';
  for (double v : sample.values()) out += ',' + number(v);
  out += '\n';
}

std::string result_csv(const v1::Result& result, const std::string& epoch_utc) {
  const CsvWriter writer(result, epoch_utc);
  std::string out = writer.header();
  for (const auto& s : result.samples()) writer.append_row(out, s);
  return out;
}

namespace {

// A CSV field as RFC 4180 wants it: quoted when it holds a comma, a quote or a line break.
std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace

std::string result_summary_csv(const v1::Result& result) {
  std::string out = "name,value,unit,group,quantity,series,index,value_name,value_kind,at,at_unit\n";
  for (const v1::Metric& m : result.summary()) {
    const char* kind = m.value_kind() == v1::METRIC_VALUE_KIND_FLAG          ? "flag"
                       : m.value_kind() == v1::METRIC_VALUE_KIND_LOWER_BOUND ? "lower_bound"
                                                                              : "number";
    out += csv_field(m.name()) + ',' + number(m.value()) + ',' + csv_field(m.unit()) + ',' + csv_field(m.group()) + ',' +
           csv_field(m.quantity()) + ',' + csv_field(m.series()) + ',' + (m.has_index() ? std::to_string(m.index()) : "") +
           ',' + csv_field(m.value_name()) + ',' + kind + ',' + (m.has_at() ? number(m.at()) : "") + ',' +
           csv_field(m.at_unit()) + '\n';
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

namespace {

// One data field of a KVN line, fixed decimals.
void append_fixed(std::string& out, double v, int decimals) {
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, " %.*f", decimals, v);
  out += buffer;
}

// KVN values are one line: control characters of a free-text name become spaces.
std::string kvn_value(std::string text) {
  for (char& c : text) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = ' ';
  }
  return text;
}

std::string object_id(const v1::Job& job) { return job.spec().object_id().empty() ? job.id() : job.spec().object_id(); }

std::string orbit_propagation(const v1::OrbitScenario& o) {
  const scenario::OrbitScenarioInput in = kinds::orbit_input(o);
  std::string text = in.adaptive ? "RKF7(8) at relative tolerance " + number(in.rel_tolerance.value_or(scenario::kDefaultRelTolerance))
                                 : "RK4 at " + number(in.step_s.value_or(scenario::kDefaultOrbitStep_s)) + " s";
  switch (in.gravity) {
    case scenario::OrbitGravity::kPointMass: text += ", point-mass Earth"; break;
    case scenario::OrbitGravity::kJ2: text += ", J2"; break;
    default: {
      const int degree = in.gravity_degree.value_or(scenario::kDefaultGravityDegree);
      text += ", EGM96 " + std::to_string(degree) + "x" + std::to_string(in.gravity_order.value_or(degree));
    }
  }
  if (in.drag) {
    switch (in.drag->atmosphere) {
      case environment::AtmosphereKind::kExponential: text += ", drag (exponential atmosphere)"; break;
      case environment::AtmosphereKind::kNrlmsise00: text += ", drag (NRLMSISE-00)"; break;
      default: text += ", drag (GOST R 25645.166-2004)";
    }
  }
  if (in.sun_gravity) text += ", Sun";
  if (in.moon_gravity) text += in.moon_two_body_s1 ? ", Moon (S1 two-body)" : ", Moon";
  return text;
}

// The metadata comment that says how REF_FRAME relates to the engine's frame.
std::string frame_comment(ExportFrame frame, const std::string& epoch) {
  const std::string own = "COMMENT orbitlab integrates in the mean equator and equinox of " + epoch +
                          " UTC (no nutation; the precession during the job is not modelled)";
  switch (frame) {
    case ExportFrame::kMod: return own + "; REF_FRAME_EPOCH is that epoch\n";
    case ExportFrame::kGcrf:
      return own + "\nCOMMENT to EME2000 by the IAU 1976 precession (Lieske 1977) from J2000 to that epoch, then to GCRF\n"
                   "COMMENT by the IERS frame bias (dalpha0 -14.6 mas, xi0 -16.617 mas, eta0 -6.8192 mas)\n";
    case ExportFrame::kEme2000:
    default: return own + "\nCOMMENT to EME2000 by the IAU 1976 precession (Lieske 1977) from J2000 to that epoch\n";
  }
}

// What the first and last sample say about the span; CCSDS needs both.
void require_samples(const v1::Job& job, const v1::Result& result) {
  if (result.samples_size() == 0) {
    throw JobError(JobError::Code::kFailedPrecondition, "job " + job.id() + " has no samples to export");
  }
}

}  // namespace

std::optional<ExportFrame> parse_export_frame(std::string_view name) {
  if (name.empty() || name == "EME2000") return ExportFrame::kEme2000;
  if (name == "GCRF") return ExportFrame::kGcrf;
  if (name == "MOD") return ExportFrame::kMod;
  return std::nullopt;
}

const char* export_frame_name(ExportFrame frame) {
  switch (frame) {
    case ExportFrame::kGcrf: return "GCRF";
    case ExportFrame::kMod: return "MOD";
    case ExportFrame::kEme2000:
    default: return "EME2000";
  }
}

Eigen::Matrix3d engine_frame_to(ExportFrame frame, const std::string& epoch_utc) {
  if (frame == ExportFrame::kMod) return Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d to_eme2000 = frames::eme2000_to_mean_of_date(time::utc_to_tt(job_epoch(epoch_utc))).transpose();
  return frame == ExportFrame::kGcrf ? Eigen::Matrix3d(frames::gcrf_to_eme2000().transpose() * to_eme2000) : to_eme2000;
}

// CCSDS 502.0-B-3 (OEM 3.0, KVN): header, one metadata block, data lines; comments only at the
// start of each (3.2.4, 3.2.5, 7.8).
std::string result_oem(const v1::Job& job, const v1::Result& result, const std::string& creation_date_utc, ExportFrame frame) {
  if (!offers_format(job.spec(), "oem")) {
    throw JobError(JobError::Code::kFailedPrecondition,
                   "format oem applies to orbit jobs; job " + job.id() + " is " + job.kind());
  }
  static constexpr const char* kNames[] = {"x", "y", "z", "vx", "vy", "vz"};
  const auto columns = column_indices(result, kNames);
  require_samples(job, result);
  const std::string& epoch_utc = job.spec().orbit().epoch_utc();
  const auto at = epoch_formatter(epoch_utc);
  const Eigen::Matrix3d rotation = engine_frame_to(frame, epoch_utc);
  const std::string epoch = at(0);

  std::string out;
  out += "CCSDS_OEM_VERS = 3.0\n";
  out += "COMMENT orbitlab job " + job.id() + ": " + orbit_propagation(job.spec().orbit()) + "\n";
  out += partial_comment(job, result);
  out += "CREATION_DATE = " + creation_date_utc + "\n";
  out += "ORIGINATOR = orbitlab\n\n";
  out += "META_START\n";
  out += frame_comment(frame, epoch);
  out += "OBJECT_NAME = " + kvn_value(object_name(job)) + "\n";
  out += "OBJECT_ID = " + object_id(job) + "\n";
  out += "CENTER_NAME = EARTH\n";
  out += std::string("REF_FRAME = ") + export_frame_name(frame) + "\n";
  if (frame == ExportFrame::kMod) out += "REF_FRAME_EPOCH = " + epoch + "\n";
  out += "TIME_SYSTEM = UTC\n";
  out += "START_TIME = " + at(result.samples(0).t_s()) + "\n";
  out += "STOP_TIME = " + at(result.samples(result.samples_size() - 1).t_s()) + "\n";
  out += "INTERPOLATION = HERMITE\n";
  out += "INTERPOLATION_DEGREE = 7\n";
  out += "META_STOP\n\n";
  out += "COMMENT position km, velocity km/s\n";
  for (const auto& s : result.samples()) {
    const Eigen::Vector3d r = rotation * Eigen::Vector3d(s.values(columns[0]), s.values(columns[1]), s.values(columns[2]));
    const Eigen::Vector3d v = rotation * Eigen::Vector3d(s.values(columns[3]), s.values(columns[4]), s.values(columns[5]));
    out += at(s.t_s());
    for (int k = 0; k < 3; ++k) append_fixed(out, r[k], 9);
    for (int k = 0; k < 3; ++k) append_fixed(out, v[k], 12);
    out += '\n';
  }
  return out;
}

// CCSDS 504.0-B-2 (AEM 2.0, KVN): the rotation is from REF_FRAME_A to REF_FRAME_B (ADM 2 has no
// ATTITUDE_DIR) and the quaternion is Q1 Q2 Q3 QC, scalar last (no QUATERNION_TYPE).
std::string result_aem(const v1::Job& job, const v1::Result& result, const std::string& creation_date_utc, ExportFrame frame) {
  if (!offers_format(job.spec(), "aem")) {
    throw JobError(JobError::Code::kFailedPrecondition,
                   "format aem applies to attitude jobs of the full model (the simplified model has "
                   "no inertial orbit); job " + job.id() + " is " + job.kind());
  }
  static constexpr const char* kNames[] = {"q1", "q2", "q3", "q4"};
  const auto columns = column_indices(result, kNames);
  require_samples(job, result);
  const v1::OrbitScenario& orbit = job.spec().attitude().orbit();
  const auto at = epoch_formatter(orbit.epoch_utc());
  const std::string epoch = at(0);
  // x_A = M x_engine and x_engine = R(q) x_body, so R(q_A) = M R(q): q_A = q_M q.
  const Eigen::Quaterniond to_frame(engine_frame_to(frame, orbit.epoch_utc()));

  std::string out;
  out += "CCSDS_AEM_VERS = 2.0\n";
  out += "COMMENT orbitlab job " + job.id() + ": seed 000 full model, " +
         (orbit.integrator() == v1::OrbitScenario::INTEGRATOR_RKF78 ? std::string("the orbit on RKF7(8) steps feeding the attitude's RK4")
                                                                    : std::string("orbit and attitude on one RK4")) +
         "\n";
  out += partial_comment(job, result);
  out += "CREATION_DATE = " + creation_date_utc + "\n";
  out += "ORIGINATOR = orbitlab\n\n";
  out += "META_START\n";
  out += frame_comment(frame, epoch);
  out += "COMMENT quaternion Q1 Q2 Q3 QC (scalar last) of the rotation from REF_FRAME_A to SC_BODY_1:\n";
  out += "COMMENT x_body = R(q)^T x_A, R(q) the rotation matrix of the Hamilton quaternion q\n";
  out += "COMMENT SC_BODY_1: x1 along the cylinder, x2 normal to the panels; at zero angles (gamma = delta\n";
  out += "COMMENT = beta = 0, seed 000's equilibrium (7)) x1 points to nadir, x2 along the orbit normal r x v\n";
  out += "COMMENT and x3 along the orbital velocity\n";
  out += "OBJECT_NAME = " + kvn_value(object_name(job)) + "\n";
  out += "OBJECT_ID = " + object_id(job) + "\n";
  out += "CENTER_NAME = EARTH\n";
  out += std::string("REF_FRAME_A = ") + export_frame_name(frame) + "\n";
  out += "REF_FRAME_B = SC_BODY_1\n";
  out += "TIME_SYSTEM = UTC\n";
  out += "START_TIME = " + at(result.samples(0).t_s()) + "\n";
  out += "STOP_TIME = " + at(result.samples(result.samples_size() - 1).t_s()) + "\n";
  out += "ATTITUDE_TYPE = QUATERNION\n";
  out += "INTERPOLATION_METHOD = LAGRANGE\n";
  out += "INTERPOLATION_DEGREE = 7\n";
  out += "META_STOP\n\n";
  out += "DATA_START\n";
  for (const auto& s : result.samples()) {
    const Eigen::Quaterniond q =
        to_frame * Eigen::Quaterniond(s.values(columns[3]), s.values(columns[0]), s.values(columns[1]), s.values(columns[2]));
    out += at(s.t_s());
    for (const double c : {q.x(), q.y(), q.z(), q.w()}) append_fixed(out, c, 12);
    out += '\n';
  }
  out += "DATA_STOP\n";
  return out;
}

// CZML (Cesium's scene description, https://github.com/AnalyticalGraphicsInc/czml-writer/wiki):
// a document packet with the clock, then the spacecraft: position sampled in "INERTIAL" (ICRF
// for Cesium, so GCRF here), metres; for a full-model attitude job its orientation, which CZML
// takes against the Earth-fixed axes, by the engine's own Earth rotation (GMST(epoch) + w_E t).
std::string result_czml(const v1::Job& job, const v1::Result& result) {
  if (!offers_format(job.spec(), "czml")) {
    throw JobError(JobError::Code::kFailedPrecondition,
                   "format czml applies to orbit jobs and full-model attitude jobs; job " + job.id() + " is " + job.kind());
  }
  static constexpr const char* kNames[] = {"x", "y", "z"};
  const auto position = column_indices(result, kNames);
  require_samples(job, result);
  const bool attitude = job.spec().has_attitude();
  const v1::OrbitScenario& orbit = attitude ? job.spec().attitude().orbit() : job.spec().orbit();
  const time::JulianDate epoch = job_epoch(orbit.epoch_utc());
  const auto at = epoch_formatter(orbit.epoch_utc());
  const auto utc = [&](double t_s) { return at(t_s) + "Z"; };
  const double t0 = result.samples(0).t_s(), t1 = result.samples(result.samples_size() - 1).t_s();
  const std::string start = utc(t0), interval = start + "/" + utc(t1);
  const Eigen::Matrix3d to_gcrf = engine_frame_to(ExportFrame::kGcrf, orbit.epoch_utc());

  nlohmann::json cartesian = nlohmann::json::array();
  for (const auto& s : result.samples()) {
    const Eigen::Vector3d r =
        to_gcrf * Eigen::Vector3d(s.values(position[0]), s.values(position[1]), s.values(position[2])) * 1e3;
    cartesian.insert(cartesian.end(), {s.t_s() - t0, r.x(), r.y(), r.z()});
  }
  const auto& first = result.samples(0);
  const double r0_m = 1e3 * Eigen::Vector3d(first.values(position[0]), first.values(position[1]), first.values(position[2])).norm();
  const double period_s = 2 * constants::kPi * std::sqrt(r0_m * r0_m * r0_m / constants::kEarthMu_m3_s2);

  nlohmann::json craft = {
      {"id", job.id()},
      {"name", object_name(job)},
      {"description", "orbitlab job " + job.id() + (attitude ? std::string(": seed 000 full model") : ": " + orbit_propagation(orbit)) +
                          "; positions in GCRF (the engine's mean equator and equinox of the epoch turned by the IAU 1976 "
                          "precession and the IERS frame bias)"},
      {"availability", interval},
      {"position", {{"referenceFrame", "INERTIAL"}, {"epoch", start}, {"interpolationAlgorithm", "LAGRANGE"},
                    {"interpolationDegree", 5}, {"cartesian", std::move(cartesian)}}},
      {"path", {{"show", true}, {"width", 2}, {"resolution", 60}, {"leadTime", 0}, {"trailTime", period_s},
                {"material", {{"solidColor", {{"color", {{"rgba", {0, 200, 255, 255}}}}}}}}}},
      {"point", {{"pixelSize", 7}, {"color", {{"rgba", {255, 220, 0, 255}}}}}},
      {"label", {{"text", object_name(job)}, {"font", "12px sans-serif"}, {"pixelOffset", {{"cartesian2", {12, 0}}}}}},
  };
  if (attitude) {
    static constexpr const char* kQuaternion[] = {"q1", "q2", "q3", "q4"};
    const auto q_columns = column_indices(result, kQuaternion);
    const double theta0 = time::greenwich_mean_sidereal_angle_rad(epoch);
    nlohmann::json quaternions = nlohmann::json::array();
    Eigen::Quaterniond previous(1, 0, 0, 0);
    for (const auto& s : result.samples()) {
      // Body -> Earth-fixed: R_fixed(q) = E(t) R(q_engine), E the engine's MOD -> Greenwich turn.
      const Eigen::Quaterniond earth(frames::earth_fixed_frame(theta0 + frames::kEarthRotationRate_rad_s * s.t_s()).rotation);
      Eigen::Quaterniond q = earth * Eigen::Quaterniond(s.values(q_columns[3]), s.values(q_columns[0]), s.values(q_columns[1]),
                                                         s.values(q_columns[2]));
      if (q.coeffs().dot(previous.coeffs()) < 0) q.coeffs() = -q.coeffs();  // continuous for the interpolation
      previous = q;
      quaternions.insert(quaternions.end(), {s.t_s() - t0, q.x(), q.y(), q.z(), q.w()});
    }
    craft["orientation"] = {{"epoch", start}, {"interpolationAlgorithm", "LINEAR"}, {"interpolationDegree", 1},
                            {"unitQuaternion", std::move(quaternions)}};
  }
  const nlohmann::json document = nlohmann::json::array({
      {{"id", "document"},
       {"name", object_name(job)},
       {"version", "1.0"},
       {"clock", {{"interval", interval}, {"currentTime", start}, {"multiplier", 60}, {"range", "LOOP_STOP"},
                  {"step", "SYSTEM_CLOCK_MULTIPLIER"}}}},
      std::move(craft),
  });
  return document.dump();
}

std::string export_file_stem(const v1::Job& job, const v1::Result& result) {
  return job.id() + (result.partial() ? "-partial" : "");
}

TextExport export_result(const std::string& format, const v1::Job& job, const v1::Result& result, ExportFrame frame) {
  const std::string stem = export_file_stem(job, result);
  if (format == "oem") return {result_oem(job, result, utc_now_iso8601(), frame), "application/ccsds-oem", stem + ".oem"};
  if (format == "aem") return {result_aem(job, result, utc_now_iso8601(), frame), "application/ccsds-aem", stem + ".aem"};
  if (format == "czml") return {result_czml(job, result), "application/json", stem + ".czml"};
  if (format == "summary_csv") return {result_summary_csv(result), "text/csv", stem + "-summary.csv"};
  return {result_csv(result, result_epoch_utc(job.spec())), "text/csv", stem + ".csv"};
}

}  // namespace orbitlab::server
