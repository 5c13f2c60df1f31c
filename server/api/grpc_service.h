#pragma once
// gRPC JobService over the JobManager. Maps JobError codes to gRPC status codes
// (INVALID_ARGUMENT, NOT_FOUND, RESOURCE_EXHAUSTED, FAILED_PRECONDITION, UNAVAILABLE) with the
// same messages the REST gateway returns.

#include "orbitlab/v1/orbitlab.grpc.pb.h"
#include "server/auth/access_tokens.h"
#include "server/jobs/job_manager.h"
#include "server/presets.h"
#include "server/util/metrics.h"

namespace orbitlab::server {

class GrpcJobService final : public v1::JobService::Service {
 public:
  GrpcJobService(JobManager& manager, const PresetCatalog& presets, Metrics& metrics, Authenticator& auth,
                 std::size_t watch_max_lag_samples);

  grpc::Status SubmitJob(grpc::ServerContext*, const v1::SubmitJobRequest*, v1::Job*) override;
  grpc::Status GetJob(grpc::ServerContext*, const v1::GetJobRequest*, v1::Job*) override;
  grpc::Status ListJobs(grpc::ServerContext*, const v1::ListJobsRequest*,
                        v1::ListJobsResponse*) override;
  grpc::Status CancelJob(grpc::ServerContext*, const v1::CancelJobRequest*, v1::Job*) override;
  grpc::Status WatchJob(grpc::ServerContext*, const v1::WatchJobRequest*,
                        grpc::ServerWriter<v1::JobEvent>*) override;
  grpc::Status GetResult(grpc::ServerContext*, const v1::GetResultRequest*, v1::Result*) override;
  grpc::Status ListPresets(grpc::ServerContext*, const v1::ListPresetsRequest*,
                           v1::ListPresetsResponse*) override;
  grpc::Status ExportResult(grpc::ServerContext*, const v1::ExportResultRequest*,
                            v1::ExportedResult*) override;

 private:
  // Admits the call's caller (`authorization: Bearer <token>` metadata: UNAUTHENTICATED,
  // RESOURCE_EXHAUSTED) and runs body(caller), mapping JobError to status codes.
  template <class F>
  grpc::Status handle(const char* method, grpc::ServerContext* context, F&& body);

  JobManager& manager_;
  const PresetCatalog& presets_;
  Metrics& metrics_;
  Authenticator& auth_;
  std::size_t watch_max_lag_samples_;
};

}  // namespace orbitlab::server
