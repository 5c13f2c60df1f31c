#pragma once
// Text exports of a stored result, shared by the REST gateway and the gRPC ExportResult call so
// that both give the same bytes:
//  - CSV (CsvWriter): t_s or the abscissa, a UTC column for instants, <name>_<unit>...;
//  - CCSDS OEM 3.0 (CCSDS 502.0-B-3, KVN text) for orbit jobs: epochs in UTC from the job's
//    epoch_utc, position/velocity in km and km/s;
//  - CCSDS AEM 2.0 (CCSDS 504.0-B-2, KVN text) for full-model attitude jobs: the quaternion
//    (Q1 Q2 Q3 QC) from the inertial frame to the body frame;
// both in EME2000 by default, or GCRF, or the engine's own frame (MOD: the mean equator and
// equinox of the job's epoch). The CSV keeps the engine's frame.

#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "engine/core/time.h"

#include "orbitlab/v1/orbitlab.pb.h"

namespace orbitlab::server {

// A unit as it ends a CSV column name (README "Results"): "/" is "_per_", factors are written
// together and powers as digits, a dimensionless quantity ("" or "1") is "nd": "km/s" ->
// "km_per_s", "N m s" -> "Nms", "m/s^2" -> "m_per_s2".
std::string csv_unit_token(const std::string& unit);

// The samples as CSV: a header t_s (or the abscissa, e.g. theta0_deg), then utc_iso8601 (the
// instant in UTC, ms, "Z") when the samples are instants after `epoch_utc` (empty: none), then
// one name_unit column a quantity; one row a sample, shortest round-trip numbers.
class CsvWriter {
 public:
  CsvWriter(const v1::Result& header, const std::string& epoch_utc);
  const std::string& header() const { return head_; }
  void append_row(std::string& out, const v1::Sample& sample) const;

 private:
  std::string head_;
  std::optional<time::JulianDate> epoch_;
};
std::string result_csv(const v1::Result& result, const std::string& epoch_utc = "");
// The summary as CSV, one metric a row:
// name,value,unit,group,quantity,series,index,value_name,value_kind,at,at_unit
// (value_kind: number, flag (1 = yes) or lower_bound (the run's cap cut the quantity short))
// (RFC 4180 quoting where a field needs it; index empty when unset).
std::string result_summary_csv(const v1::Result& result);

enum class ExportFrame { kEme2000, kGcrf, kMod };
// "EME2000" (also the empty string), "GCRF" or "MOD"; nullopt for anything else.
std::optional<ExportFrame> parse_export_frame(std::string_view name);
const char* export_frame_name(ExportFrame frame);
// x_frame = M x_engine for a job whose epoch is `epoch_utc` (empty: the engine's default).
Eigen::Matrix3d engine_frame_to(ExportFrame frame, const std::string& epoch_utc);

// Throws JobError(kFailedPrecondition) for jobs that are not of the orbit kind or have no samples.
std::string result_oem(const v1::Job& job, const v1::Result& result, const std::string& creation_date_utc,
                       ExportFrame frame = ExportFrame::kEme2000);

// Throws JobError(kFailedPrecondition) unless the job is a full-model attitude job with samples.
std::string result_aem(const v1::Job& job, const v1::Result& result, const std::string& creation_date_utc,
                       ExportFrame frame = ExportFrame::kEme2000);

// CZML for CesiumJS: the position in "INERTIAL" (GCRF), a full-model job's orientation against
// the Earth-fixed axes. Throws JobError(kFailedPrecondition) for other jobs.
std::string result_czml(const v1::Job& job, const v1::Result& result);

// "<job id>" or, for a partial result, "<job id>-partial": the stem of every export's file name.
std::string export_file_stem(const v1::Job& job, const v1::Result& result);

// One text export as both transports serve it.
struct TextExport {
  std::string content;
  std::string content_type;  // text/csv, application/ccsds-oem, application/ccsds-aem, application/json
  std::string filename;      // <job id>.<format>, <job id>-partial.<format> for a partial result
};
// format: "csv", "summary_csv", "oem", "aem" or "czml" (anything else is the caller's error to report); `frame`
// applies to oem and aem.
TextExport export_result(const std::string& format, const v1::Job& job, const v1::Result& result,
                         ExportFrame frame = ExportFrame::kEme2000);

// Now, UTC, as the OEM header wants it.
std::string utc_now_iso8601();

}  // namespace orbitlab::server
