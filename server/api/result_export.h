#pragma once
// Text exports of a stored result, shared by the REST gateway and the gRPC ExportResult call so
// that both give the same bytes:
//  - CSV: header t_s (or the abscissa, e.g. theta0_deg),<name>_<unit>..., one row per sample,
//    shortest round-trip numbers;
//  - CCSDS OEM 2.0 (CCSDS 502.0-B-2, KVN text) for orbit jobs: epochs in UTC from the job's
//    epoch_utc, position/velocity in km and km/s in the engine's mean-of-date inertial frame;
//  - CCSDS AEM 1.0 (CCSDS 504.0-B-1, KVN text) for full-model attitude jobs: the quaternion
//    (scalar last, A2B) from the mean-of-date inertial frame to the body frame.

#include <string>

#include "orbitlab/v1/orbitlab.pb.h"

namespace orbitlab::server {

std::string result_csv(const v1::Result& result);
// The same in parts, for a result streamed page by page: the header line, then one row a sample.
std::string result_csv_header(const v1::Result& result);
void append_csv_row(std::string& out, const v1::Sample& sample);

// Throws JobError(kFailedPrecondition) for jobs that are not of the orbit kind.
std::string result_oem(const v1::Job& job, const v1::Result& result,
                       const std::string& creation_date_utc);

// Throws JobError(kFailedPrecondition) unless the job is a full-model attitude job.
std::string result_aem(const v1::Job& job, const v1::Result& result,
                       const std::string& creation_date_utc);

// One text export as both transports serve it.
struct TextExport {
  std::string content;
  std::string content_type;  // text/csv, application/ccsds-oem, application/ccsds-aem
  std::string filename;      // <job id>.<format>
};
// format: "csv", "oem" or "aem" (anything else is the caller's error to report).
TextExport export_result(const std::string& format, const v1::Job& job, const v1::Result& result);

// Now, UTC, as the OEM header wants it.
std::string utc_now_iso8601();

}  // namespace orbitlab::server
