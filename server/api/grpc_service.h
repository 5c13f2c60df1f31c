#pragma once
// gRPC JobService over the JobManager. Maps JobError codes to gRPC status codes
// (INVALID_ARGUMENT, NOT_FOUND, RESOURCE_EXHAUSTED, FAILED_PRECONDITION, UNAVAILABLE) with the
// same messages the REST gateway returns.
//
// WatchJob streams hold a synchronous-server thread each, so they are bounded like the REST
// watchers (#14 item 13): at most `max_watchers` at once and `max_watchers_per_peer` from one
// address (more: RESOURCE_EXHAUSTED), and a watcher whose Write has not completed for
// `send_timeout` (it stopped reading and flow control stopped the server) is cancelled by a
// watchdog thread, which gives its thread back.

#include <chrono>
#include <condition_variable>
#include <list>
#include <map>
#include <mutex>
#include <string>
#include <optional>
#include <thread>

#include "orbitlab/v1/orbitlab.grpc.pb.h"
#include "server/auth/access_tokens.h"
#include "server/jobs/job_manager.h"
#include "server/presets.h"
#include "server/util/metrics.h"

namespace orbitlab::server {

class GrpcJobService final : public v1::JobService::Service {
 public:
  struct WatchLimits {
    std::size_t max_lag_samples = 100000;
    std::size_t max_watchers = 512;
    std::size_t max_watchers_per_peer = 64;
    std::chrono::milliseconds send_timeout{30000};
  };
  GrpcJobService(JobManager& manager, const PresetCatalog& presets, Metrics& metrics, Authenticator& auth,
                 WatchLimits limits);
  ~GrpcJobService() override;

  grpc::Status SubmitJob(grpc::ServerContext*, const v1::SubmitJobRequest*, v1::Job*) override;
  grpc::Status GetJob(grpc::ServerContext*, const v1::GetJobRequest*, v1::Job*) override;
  grpc::Status ListJobs(grpc::ServerContext*, const v1::ListJobsRequest*,
                        v1::ListJobsResponse*) override;
  grpc::Status CancelJob(grpc::ServerContext*, const v1::CancelJobRequest*, v1::Job*) override;
  grpc::Status DeleteJob(grpc::ServerContext*, const v1::DeleteJobRequest*, v1::DeleteJobResponse*) override;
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

  // One open WatchJob; `writing_since` is set while a Write is in progress.
  struct ActiveWatch {
    grpc::ServerContext* context;
    std::string peer;
    std::optional<std::chrono::steady_clock::time_point> writing_since;
    bool cancelled = false;
  };
  using WatchSlot = std::list<ActiveWatch>::iterator;
  std::optional<WatchSlot> open_watch(grpc::ServerContext* context, std::string& refusal);
  void close_watch(WatchSlot slot);
  void watchdog();

  JobManager& manager_;
  const PresetCatalog& presets_;
  Metrics& metrics_;
  Authenticator& auth_;
  WatchLimits limits_;
  std::mutex watches_mutex_;
  std::condition_variable watchdog_wake_;
  std::list<ActiveWatch> watches_;
  std::map<std::string, std::size_t> watches_per_peer_;
  bool stopping_ = false;
  std::thread watchdog_;
};

}  // namespace orbitlab::server
