#pragma once
// Text exports of a stored result, shared by the REST gateway and the gRPC ExportResult call so
// that both give the same bytes:
//  - CSV: header t_s,<name>_<unit>..., one row per sample, shortest round-trip numbers;
//  - CCSDS OEM 2.0 (CCSDS 502.0-B-2, KVN text) for orbit jobs: epochs in UTC from the job's
//    epoch_utc, position/velocity in km and km/s in the engine's mean-of-date inertial frame.

#include <string>

#include "orbitlab/v1/orbitlab.pb.h"

namespace orbitlab::server {

std::string result_csv(const v1::Result& result);

// Throws JobError(kFailedPrecondition) for jobs that are not of the orbit kind.
std::string result_oem(const v1::Job& job, const v1::Result& result,
                       const std::string& creation_date_utc);

// Now, UTC, as the OEM header wants it.
std::string utc_now_iso8601();

}  // namespace orbitlab::server
