#include "server/api/grpc_service.h"

#include <spdlog/spdlog.h>

#include "server/api/result_export.h"
#include "server/jobs/job_watch.h"
#include "server/jobs/scenario_runner.h"

namespace orbitlab::server {

namespace {

grpc::StatusCode grpc_code(JobError::Code code) {
  switch (code) {
    case JobError::Code::kInvalidArgument:
      return grpc::StatusCode::INVALID_ARGUMENT;
    case JobError::Code::kNotFound:
      return grpc::StatusCode::NOT_FOUND;
    case JobError::Code::kQueueFull:
      return grpc::StatusCode::RESOURCE_EXHAUSTED;
    case JobError::Code::kFailedPrecondition:
      return grpc::StatusCode::FAILED_PRECONDITION;
    case JobError::Code::kUnavailable:
      return grpc::StatusCode::UNAVAILABLE;
  }
  return grpc::StatusCode::UNKNOWN;
}

const char* code_name(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK: return "OK";
    case grpc::StatusCode::INVALID_ARGUMENT: return "INVALID_ARGUMENT";
    case grpc::StatusCode::NOT_FOUND: return "NOT_FOUND";
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION: return "FAILED_PRECONDITION";
    case grpc::StatusCode::UNAVAILABLE: return "UNAVAILABLE";
    case grpc::StatusCode::CANCELLED: return "CANCELLED";
    case grpc::StatusCode::UNAUTHENTICATED: return "UNAUTHENTICATED";
    default: return "INTERNAL";
  }
}

// google.rpc.Status carrying google.rpc.BadRequest (in our wire-compatible messages), serialized
// for the trailer grpc-status-details-bin: the rejected fields with their paths.
std::string field_error_details(const JobError& e) {
  v1::FieldErrors fields;
  for (const auto& f : e.fields()) {
    auto* violation = fields.add_field_violations();
    violation->set_field(f.path);
    violation->set_description(f.message);
  }
  v1::ErrorStatus status;
  status.set_code(static_cast<int>(grpc_code(e.code())));
  status.set_message(e.what());
  v1::ErrorDetail* detail = status.add_details();
  detail->set_type_url("type.googleapis.com/google.rpc.BadRequest");
  detail->set_value(fields.SerializeAsString());
  return status.SerializeAsString();
}

}  // namespace

GrpcJobService::GrpcJobService(JobManager& manager, const PresetCatalog& presets,
                               Metrics& metrics, Authenticator& auth, WatchLimits limits)
    : manager_(manager), presets_(presets), metrics_(metrics), auth_(auth), limits_(limits) {
  metrics_.describe("orbitlab_grpc_requests_total", Metrics::Type::kCounter,
                    "gRPC calls, by method and status code.");
  metrics_.describe_histogram("orbitlab_grpc_request_seconds",
                              "gRPC call latency (streams: whole stream), by method.",
                              kRequestLatencyBuckets);
  watchdog_ = std::thread([this] { watchdog(); });
}

GrpcJobService::~GrpcJobService() {
  {
    std::lock_guard lock(watches_mutex_);
    stopping_ = true;
  }
  watchdog_wake_.notify_all();
  watchdog_.join();
}

// The address of a peer such as "ipv4:127.0.0.1:53412" or "ipv6:[::1]:53412", without its port.
static std::string peer_address(const std::string& peer) {
  const std::size_t colon = peer.rfind(':');
  return colon == std::string::npos || colon < peer.find(':') + 1 ? peer : peer.substr(0, colon);
}

std::optional<GrpcJobService::WatchSlot> GrpcJobService::open_watch(grpc::ServerContext* context,
                                                                    std::string& refusal) {
  const std::string peer = peer_address(context->peer());
  std::lock_guard lock(watches_mutex_);
  if (watches_.size() >= limits_.max_watchers) {
    refusal = "the server holds its maximum of " + std::to_string(limits_.max_watchers) + " watchers";
    return std::nullopt;
  }
  std::size_t& mine = watches_per_peer_[peer];
  if (mine >= limits_.max_watchers_per_peer) {
    refusal = peer + " holds " + std::to_string(mine) +
              " watchers, the most one client may (--max-connections-per-client)";
    return std::nullopt;
  }
  ++mine;
  return watches_.insert(watches_.end(), ActiveWatch{context, peer, std::nullopt});
}

void GrpcJobService::close_watch(WatchSlot slot) {
  std::lock_guard lock(watches_mutex_);
  if (auto it = watches_per_peer_.find(slot->peer); it != watches_per_peer_.end() && --it->second == 0) {
    watches_per_peer_.erase(it);
  }
  watches_.erase(slot);
}

// Cancels the watches whose Write has been stuck for longer than the send timeout: the client
// stopped reading. TryCancel makes the blocked Write return false, and the handler ends.
void GrpcJobService::watchdog() {
  std::unique_lock lock(watches_mutex_);
  while (!stopping_) {
    watchdog_wake_.wait_for(lock, std::chrono::milliseconds(250));
    const auto now = std::chrono::steady_clock::now();
    for (ActiveWatch& watch : watches_) {
      if (watch.cancelled || !watch.writing_since || now - *watch.writing_since < limits_.send_timeout) continue;
      spdlog::info("gRPC watcher {} read nothing for {} ms: cancelled", watch.peer, limits_.send_timeout.count());
      watch.cancelled = true;
      watch.context->TryCancel();
    }
  }
}

template <class F>
grpc::Status GrpcJobService::handle(const char* method, grpc::ServerContext* context, F&& body) {
  const auto t0 = std::chrono::steady_clock::now();
  grpc::Status status;
  try {
    std::optional<std::string_view> authorization;
    const auto& metadata = context->client_metadata();
    if (const auto it = metadata.find("authorization"); it != metadata.end()) {
      authorization = std::string_view(it->second.data(), it->second.size());
    }
    const Authenticator::Admission a = auth_.admit_authorization(authorization);
    if (a.outcome == Authenticator::Outcome::kUnauthenticated) {
      status = grpc::Status(grpc::StatusCode::UNAUTHENTICATED, a.message);
    } else if (a.outcome == Authenticator::Outcome::kRateLimited) {
      metrics_.increment("orbitlab_rate_limited_total", {{"transport", "grpc"}});
      status = grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED, a.message);
    } else {
      status = body(a.caller);
    }
  } catch (const JobError& e) {
    status = e.fields().empty() ? grpc::Status(grpc_code(e.code()), e.what())
                                : grpc::Status(grpc_code(e.code()), e.what(), field_error_details(e));
  } catch (const std::exception& e) {
    spdlog::error("grpc {}: {}", method, e.what());
    status = grpc::Status(grpc::StatusCode::INTERNAL, e.what());
  }
  metrics_.increment("orbitlab_grpc_requests_total",
                     {{"method", method}, {"code", code_name(status.error_code())}});
  metrics_.observe("orbitlab_grpc_request_seconds", {{"method", method}},
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return status;
}

grpc::Status GrpcJobService::SubmitJob(grpc::ServerContext* context, const v1::SubmitJobRequest* request,
                                       v1::Job* response) {
  return handle("SubmitJob", context, [&](const Caller& caller) {
    *response = manager_.submit(request->spec(), caller);
    return grpc::Status::OK;
  });
}

grpc::Status GrpcJobService::GetJob(grpc::ServerContext* context, const v1::GetJobRequest* request,
                                    v1::Job* response) {
  return handle("GetJob", context, [&](const Caller& caller) {
    *response = manager_.get(request->id(), caller);
    return grpc::Status::OK;
  });
}

grpc::Status GrpcJobService::ListJobs(grpc::ServerContext* context, const v1::ListJobsRequest* request,
                                      v1::ListJobsResponse* response) {
  return handle("ListJobs", context, [&](const Caller& caller) {
    if (!v1::JobState_IsValid(request->state())) {
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                          "state: " + unknown_enum_value(*v1::JobState_descriptor(), request->state()));
    }
    JobFilter filter;
    filter.state = request->state();
    filter.kind = request->kind();
    filter.name_prefix = request->name_prefix();
    JobPage page = manager_.list(filter, request->page_size(), request->page_token(), caller);
    for (auto& job : page.jobs) *response->add_jobs() = std::move(job);
    response->set_next_page_token(page.next_page_token);
    return grpc::Status::OK;
  });
}

grpc::Status GrpcJobService::CancelJob(grpc::ServerContext* context, const v1::CancelJobRequest* request,
                                       v1::Job* response) {
  return handle("CancelJob", context, [&](const Caller& caller) {
    *response = manager_.cancel(request->id(), caller);
    return grpc::Status::OK;
  });
}

grpc::Status GrpcJobService::DeleteJob(grpc::ServerContext* context, const v1::DeleteJobRequest* request,
                                       v1::DeleteJobResponse*) {
  return handle("DeleteJob", context, [&](const Caller& caller) {
    manager_.remove(request->id(), caller);
    return grpc::Status::OK;
  });
}

grpc::Status GrpcJobService::WatchJob(grpc::ServerContext* context,
                                      const v1::WatchJobRequest* request,
                                      grpc::ServerWriter<v1::JobEvent>* writer) {
  return handle("WatchJob", context, [&](const Caller& caller) {
    std::string refusal;
    const auto slot = open_watch(context, refusal);
    if (!slot) return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED, refusal);
    struct Close {
      GrpcJobService* service;
      WatchSlot slot;
      ~Close() { service->close_watch(slot); }
    } close{this, *slot};
    JobWatch watch(manager_, request->id(), caller);
    watch.set_max_lag(limits_.max_lag_samples);
    const auto writing = [&](bool now_writing) {
      std::lock_guard lock(watches_mutex_);
      (*slot)->writing_since = now_writing ? std::optional(std::chrono::steady_clock::now()) : std::nullopt;
    };
    while (!watch.finished()) {
      if (context->IsCancelled()) return grpc::Status(grpc::StatusCode::CANCELLED, "client left");
      if (auto event = watch.next(std::chrono::milliseconds(500))) {
        writing(true);
        const bool written = writer->Write(*event);
        writing(false);
        if (!written) return grpc::Status(grpc::StatusCode::CANCELLED, "client left or stopped reading");
      }
    }
    return grpc::Status::OK;
  });
}

grpc::Status GrpcJobService::GetResult(grpc::ServerContext* context, const v1::GetResultRequest* request,
                                       v1::Result* response) {
  return handle("GetResult", context, [&](const Caller& caller) {
    *response = manager_.result(request->id(), caller);
    return grpc::Status::OK;
  });
}

grpc::Status GrpcJobService::ListPresets(grpc::ServerContext* context, const v1::ListPresetsRequest*,
                                         v1::ListPresetsResponse* response) {
  return handle("ListPresets", context, [&](const Caller&) {
    for (const auto& preset : presets_.all()) *response->add_presets() = preset;
    return grpc::Status::OK;
  });
}

grpc::Status GrpcJobService::ExportResult(grpc::ServerContext* context,
                                          const v1::ExportResultRequest* request,
                                          v1::ExportedResult* response) {
  return handle("ExportResult", context, [&](const Caller& caller) {
    if (!v1::ExportFormat_IsValid(request->format())) {
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                          "format: " + unknown_enum_value(*v1::ExportFormat_descriptor(), request->format()));
    }
    if (!v1::ExportFrame_IsValid(request->frame())) {
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                          "frame: " + unknown_enum_value(*v1::ExportFrame_descriptor(), request->frame()));
    }
    const ExportFrame frame = request->frame() == v1::EXPORT_FRAME_GCRF ? ExportFrame::kGcrf
                              : request->frame() == v1::EXPORT_FRAME_MOD ? ExportFrame::kMod
                                                                          : ExportFrame::kEme2000;
    const v1::Result result = manager_.result(request->id(), caller);
    const char* format = request->format() == v1::EXPORT_FORMAT_OEM    ? "oem"
                         : request->format() == v1::EXPORT_FORMAT_AEM  ? "aem"
                         : request->format() == v1::EXPORT_FORMAT_CZML ? "czml"
                         : request->format() == v1::EXPORT_FORMAT_SUMMARY_CSV ? "summary_csv"
                                                                       : "csv";
    TextExport text = export_result(format, manager_.get(request->id(), caller), result, frame);
    response->set_content(std::move(text.content));
    response->set_content_type(std::move(text.content_type));
    response->set_filename(std::move(text.filename));
    return grpc::Status::OK;
  });
}

}  // namespace orbitlab::server
