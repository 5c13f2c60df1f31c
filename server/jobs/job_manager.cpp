#include "server/jobs/job_manager.h"

#include <spdlog/spdlog.h>

#include <unistd.h>

#include <algorithm>
#include <cstdio>

#include "server/jobs/job_kinds.h"
#include "server/jobs/scenario_runner.h"
#include "server/jobs/unit_codec.h"

namespace orbitlab::server {

namespace {

std::int64_t now_unix_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

v1::Column to_column(const scenario::ColumnInfo& c) {
  v1::Column column;
  column.set_name(c.name);
  column.set_unit(c.unit);
  column.set_group(c.group);
  column.set_quantity(c.quantity);
  return column;
}

// Streams a run's samples: each goes to the live channel at once and, in chunks of
// kSamplesPerChunk, to the store, after which the channel lets it go. The run's columns go to
// the result, which thus never holds the samples themselves.
class StreamingSink final : public scenario::SampleSink {
 public:
  static constexpr std::size_t kSamplesPerChunk = 1024;

  StreamingSink(const std::string& id, std::int64_t token, v1::Result& result, JobChannel& channel,
                JobStore& store, Metrics& metrics)
      : id_(id), token_(token), result_(result), channel_(channel), store_(store), metrics_(metrics) {}
  void on_abscissa(const scenario::ColumnInfo& abscissa) override {
    result_.mutable_abscissa()->set_name(abscissa.name);
    result_.mutable_abscissa()->set_unit(abscissa.unit);
    channel_.set_abscissa(result_.abscissa());
  }
  void on_columns(const std::vector<scenario::ColumnInfo>& columns) override {
    std::vector<v1::Column> proto_columns;
    for (const auto& c : columns) proto_columns.push_back(*result_.add_columns() = to_column(c));
    channel_.set_columns(std::move(proto_columns));
  }
  void on_sample(double t_s, std::span<const double> values) override {
    v1::Sample sample;
    sample.set_t_s(t_s);
    sample.mutable_values()->Add(values.begin(), values.end());
    pending_.push_back(sample);
    channel_.append_sample(std::move(sample));
    if (pending_.size() >= kSamplesPerChunk) flush();
  }
  // Writes the pending samples; a store failure ends the run with the store's reason.
  void flush() {
    if (pending_.empty()) return;
    try {
      store_.append_samples(id_, token_, static_cast<std::int64_t>(flushed_), pending_);
    } catch (const LeaseLost&) {
      throw;
    } catch (const StoreUnavailable&) {
      metrics_.increment("orbitlab_store_errors_total");
      throw;  // the database is away: the run is given back, not failed
    } catch (const StoreError& e) {
      metrics_.increment("orbitlab_store_errors_total");
      throw StoreError(std::string("samples could not be stored: ") + e.what());
    }
    flushed_ += pending_.size();
    pending_.clear();
    channel_.discard_before(flushed_);
  }

 private:
  const std::string& id_;
  std::int64_t token_;
  v1::Result& result_;
  JobChannel& channel_;
  JobStore& store_;
  Metrics& metrics_;
  std::vector<v1::Sample> pending_;
  std::size_t flushed_ = 0;
};

class JobControl final : public scenario::RunControl {
 public:
  struct Flags {
    const std::atomic<bool>& cancel;
    const std::atomic<bool>& abort;
    std::atomic<bool>& lease_lost;
  };
  JobControl(Flags flags, v1::Job& job, std::int64_t token, JobChannel& channel, JobStore& store,
             const JobManagerConfig& config, TaskPool& pool)
      : flags_(flags), job_(job), token_(token), channel_(channel), store_(store), config_(config), pool_(pool) {}
  void parallel_for(int count, const std::function<void(int)>& task) override { pool_.run(count, task); }
  bool stop_requested() const override {
    return flags_.cancel.load(std::memory_order_relaxed) || flags_.abort.load(std::memory_order_relaxed) ||
           flags_.lease_lost.load(std::memory_order_relaxed);
  }
  void on_progress(double fraction) override {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_publish_ < config_.progress_interval) return;
    last_publish_ = now;
    job_.set_progress(fraction);
    channel_.publish_status(job_);
    if (now - last_stored_ < config_.progress_store_interval) return;
    last_stored_ = now;
    // What other replicas' callers see; a failure here costs only that.
    try {
      store_.update_run(job_, token_);
    } catch (const LeaseLost& e) {
      spdlog::warn("job={} {}: the run stops", job_.id(), e.what());
      flags_.lease_lost = true;
    } catch (const StoreError& e) {
      spdlog::warn("job={} progress not stored: {}", job_.id(), e.what());
    }
  }

 private:
  Flags flags_;
  v1::Job& job_;
  std::int64_t token_;
  JobChannel& channel_;
  JobStore& store_;
  const JobManagerConfig& config_;
  std::chrono::steady_clock::time_point last_publish_{};
  std::chrono::steady_clock::time_point last_stored_ = std::chrono::steady_clock::now();
  TaskPool& pool_;
};

std::string default_owner() {
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0) std::snprintf(host, sizeof host, "orbitlab");
  return host + std::string("-") + std::to_string(::getpid());
}

}  // namespace

JobManager::JobManager(JobStore& store, Metrics& metrics, JobManagerConfig config)
    : store_(store), metrics_(metrics), config_(std::move(config)), id_random_(std::random_device{}()) {
  if (config_.workers == 0) config_.workers = std::max(1u, std::thread::hardware_concurrency());
  // A name per process lifetime, even when the operator names the replica (a pod restarted under
  // its old name must not renew the leases of the runs its predecessor held).
  {
    char suffix[16];
    std::snprintf(suffix, sizeof suffix, "/%06x", static_cast<unsigned>(id_random_() & 0xffffff));
    config_.owner = (config_.owner.empty() ? default_owner() : config_.owner) + suffix;
  }
  // Helpers for jobs that split into independent tasks: with the job's own worker, one thread
  // per worker slot.
  tasks_ = std::make_unique<TaskPool>(std::max(1u, config_.workers - 1));
  metrics_.describe("orbitlab_jobs_submitted_total", Metrics::Type::kCounter,
                    "Jobs accepted, by scenario kind.");
  metrics_.describe("orbitlab_jobs_rejected_total", Metrics::Type::kCounter,
                    "Submissions refused, by reason.");
  metrics_.describe("orbitlab_jobs_finished_total", Metrics::Type::kCounter,
                    "Runs that ended, by kind and final state.");
  metrics_.describe_histogram("orbitlab_job_run_seconds", "Wall time of job runs, by kind.",
                              {0.01, 0.1, 0.5, 1, 5, 10, 30, 60, 300, 1800, 3600, 14400});
  metrics_.describe("orbitlab_store_errors_total", Metrics::Type::kCounter,
                    "Job store operations that failed.");
  metrics_.describe("orbitlab_leases_lost_total", Metrics::Type::kCounter,
                    "Runs abandoned because their lease expired or passed to another run.");
  metrics_.describe("orbitlab_jobs_reaped_total", Metrics::Type::kCounter,
                    "Jobs of expired leases put back in the queue or failed, by this replica.");
  metrics_.describe("orbitlab_jobs_deleted_total", Metrics::Type::kCounter,
                    "Finished jobs deleted with their results, by reason (request, retention), by this replica.");
  metrics_.describe("orbitlab_units_finished_total", Metrics::Type::kCounter,
                    "Units of campaigns run here, by outcome (committed, failed, released, abandoned).");
  metrics_.describe_histogram("orbitlab_unit_run_seconds", "Wall time of units run here, store writes included.",
                              {0.01, 0.05, 0.1, 0.25, 0.5, 1, 2, 5, 10, 30, 60});
  metrics_.describe_histogram("orbitlab_unit_store_seconds",
                              "Per unit run here, the time of its claim and its commit in the store.",
                              {0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.5});
}

JobManager::~JobManager() { shutdown(std::chrono::milliseconds(0)); }

std::string JobManager::new_job_id() {
  char buffer[20];
  std::snprintf(buffer, sizeof buffer, "j%016llx",
                static_cast<unsigned long long>(id_random_()));
  return buffer;
}

void JobManager::reap() {
  for (const ReapedJob& job : store_.reap_expired(config_.max_attempts)) {
    metrics_.increment("orbitlab_jobs_reaped_total");
    if (job.unit >= 0) {
      if (job.state == v1::JOB_STATE_QUEUED) {
        spdlog::info("job={} unit={} attempt {} was interrupted (its lease expired), queued again", job.id, job.unit,
                     job.attempt);
      } else {
        spdlog::warn("job={} unit={} lease expired after attempt {}: the job is {}", job.id, job.unit, job.attempt,
                     v1::JobState_Name(job.state));
        keep_partial_units(job.id);
      }
    } else if (job.state == v1::JOB_STATE_QUEUED) {
      spdlog::info("job={} attempt {} was interrupted (its lease expired), queued again", job.id, job.attempt);
    } else {
      spdlog::warn("job={} lease expired after attempt {}: {}", job.id, job.attempt,
                   v1::JobState_Name(job.state));
    }
  }
}

void JobManager::start() {
  // Takes over the work of claimers that are gone: in a SQLite store every earlier lease is
  // (one process per file), in a shared store only the expired ones.
  reap();
  last_queue_depth_ = static_cast<std::size_t>(store_.count_queued(std::nullopt));
  if (last_queue_depth_ > 0) spdlog::info("recovery: {} queued jobs", last_queue_depth_.load());
  {
    std::lock_guard lock(mutex_);
    work_hint_ = true;
  }
  for (unsigned k = 0; k < config_.workers; ++k) workers_.emplace_back([this] { worker_loop(); });
  keeper_ = std::thread([this] { keeper_loop(); });
  queue_watch_ = std::thread([this] { queue_watch_loop(); });
  if (config_.retain_finished.count() > 0) retention_ = std::thread([this] { retention_loop(); });
  accepting_ = true;
  spdlog::info("job manager {}: {} workers, lease {} ms, heartbeat {} ms", config_.owner, config_.workers,
               config_.lease.count(), config_.heartbeat.count());
}

void JobManager::shutdown(std::chrono::milliseconds drain) {
  accepting_ = false;
  {
    std::unique_lock lock(mutex_);
    if (stopping_.exchange(true) && workers_.empty()) return;
    queue_changed_.notify_all();
    if (!running_changed_.wait_for(lock, drain, [this] { return running_.empty() && unit_runs_.empty(); })) {
      spdlog::info("shutdown: {} running jobs and {} units did not finish within {} ms; they will run again "
                   "at the next start or elsewhere",
                   running_.size(), unit_runs_.size(), drain.count());
    }
    aborting_ = true;
  }
  for (auto& worker : workers_) {
    if (worker.joinable()) worker.join();
  }
  workers_.clear();
  if (queue_watch_.joinable()) queue_watch_.join();
  {
    // After the workers: a run they gave back still needed its lease until its last write.
    std::lock_guard lock(mutex_);
    keeper_stop_ = true;
  }
  keeper_wake_.notify_all();
  if (keeper_.joinable()) keeper_.join();
  if (retention_.joinable()) retention_.join();
}

v1::Job JobManager::submit(const v1::JobSpec& spec, const Caller& caller) {
  if (!accepting_) throw JobError(JobError::Code::kUnavailable, "server is shutting down");
  const auto errors = validate_spec(spec, config_.limits);
  if (!errors.empty()) {
    metrics_.increment("orbitlab_jobs_rejected_total", {{"reason", "invalid"}});
    throw JobError(JobError::Code::kInvalidArgument, describe_errors(errors), errors);
  }
  v1::Job job;
  *job.mutable_spec() = spec;
  job.set_state(v1::JOB_STATE_QUEUED);
  job.set_kind(scenario_kind(spec));
  for (auto& format : result_formats(spec)) job.add_result_formats(std::move(format));
  job.set_tenant(caller.tenant);
  job.set_created_unix_ms(now_unix_ms());

  try {
    // Counted in the store, over every replica's submissions. Two replicas counting at once may
    // both admit one more: the caps are a guard against floods, not exact quotas.
    const auto queued = static_cast<std::size_t>(store_.count_queued(std::nullopt));
    last_queue_depth_ = queued;
    if (queued >= config_.queue_capacity) {
      metrics_.increment("orbitlab_jobs_rejected_total", {{"reason", "queue_full"}});
      throw JobError(JobError::Code::kQueueFull,
                     "queue is full (" + std::to_string(config_.queue_capacity) +
                         " jobs waiting); retry later");
    }
    if (config_.max_queued_per_tenant > 0 &&
        static_cast<std::size_t>(store_.count_queued(caller.tenant)) >= config_.max_queued_per_tenant) {
      metrics_.increment("orbitlab_jobs_rejected_total", {{"reason", "tenant_queue_full"}});
      throw JobError(JobError::Code::kQueueFull,
                     "this tenant has " + std::to_string(config_.max_queued_per_tenant) +
                         " jobs waiting, the most one tenant may (--max-queued-per-tenant); retry later");
    }
    {
      std::lock_guard lock(mutex_);
      job.set_id(new_job_id());
    }
    // A campaign goes in as its units, for every worker of every replica to claim.
    std::vector<double> unit_weights;
    if (auto plan = config_.run ? nullptr : plan_spec(spec)) {  // an injected runner runs jobs whole
      for (int k = 0; k < plan->unit_count(); ++k) unit_weights.push_back(plan->unit_weight(k));
      job.set_units_total(static_cast<std::uint32_t>(unit_weights.size()));
    }
    if (unit_weights.empty()) {
      store_.insert_job(job);
    } else {
      store_.insert_job_as_units(job, unit_weights);
    }
    store_failing_ = false;
  } catch (const StoreError& e) {
    store_failed("submit", job.id(), e);
    throw JobError(JobError::Code::kUnavailable, std::string("job store unavailable: ") + e.what());
  }
  ++last_queue_depth_;
  {
    std::lock_guard lock(mutex_);
    work_hint_ = true;
  }
  if (job.units_total() > 1) {
    queue_changed_.notify_all();  // work for every worker here
  } else {
    queue_changed_.notify_one();
  }
  metrics_.increment("orbitlab_jobs_submitted_total", {{"kind", job.kind()}});
  spdlog::info("job={} tenant={} submitted kind={} name=\"{}\" duration_s={}", job.id(),
               job.tenant().empty() ? "-" : job.tenant(), job.kind(), spec.name(), spec.duration_s());
  return job;
}

void JobManager::present_locked(v1::Job& job) const {
  if (auto it = unsaved_.find(job.id()); it != unsaved_.end()) job = it->second.job;
  // Jobs stored before the field existed learn their formats from their spec.
  if (job.result_formats().empty()) {
    for (auto& format : result_formats(job.spec())) job.add_result_formats(std::move(format));
  }
}

std::optional<v1::Job> JobManager::find(const std::string& id, const Caller& caller) {
  std::optional<v1::Job> job;
  if (auto live = channel(id)) {
    job = live->latest_status();
  } else {
    try {
      job = store_.get_job(id);
    } catch (const StoreError& e) {
      throw JobError(JobError::Code::kUnavailable, std::string("job store unavailable: ") + e.what());
    }
  }
  if (!job) return std::nullopt;
  {
    std::lock_guard lock(mutex_);
    present_locked(*job);
  }
  if (!caller.may_see(*job)) return std::nullopt;
  return job;
}

v1::Job JobManager::get(const std::string& id, const Caller& caller) {
  if (auto job = find(id, caller)) return *job;
  throw JobError(JobError::Code::kNotFound, "no job " + id);
}

JobPage JobManager::list(JobFilter filter, int page_size, const std::string& page_token, const Caller& caller) {
  if (page_size <= 0) page_size = 50;
  page_size = std::min(page_size, 500);
  if (!filter.kind.empty()) {
    const auto& kinds = job_kinds();
    if (std::none_of(kinds.begin(), kinds.end(), [&](const JobKind& k) { return k.name == filter.kind; })) {
      std::string known;
      for (const JobKind& k : kinds) known += (known.empty() ? "" : ", ") + std::string(k.name);
      throw JobError(JobError::Code::kInvalidArgument, "kind: no job kind \"" + filter.kind + "\" (kinds: " + known + ")");
    }
  }
  filter.tenant = caller.admin ? std::nullopt : std::optional<std::string>(caller.tenant);
  JobPage page;
  try {
    page = store_.list_jobs(filter, page_size, page_token);
  } catch (const std::invalid_argument& e) {
    throw JobError(JobError::Code::kInvalidArgument, e.what());
  } catch (const StoreError& e) {
    throw JobError(JobError::Code::kUnavailable, std::string("job store unavailable: ") + e.what());
  }
  // Running jobs carry live progress in their channel; unsaved final states win over the disk.
  for (v1::Job& job : page.jobs) {
    if (auto live = channel(job.id())) job = live->latest_status();
  }
  std::lock_guard lock(mutex_);
  for (v1::Job& job : page.jobs) present_locked(job);
  return page;
}

void JobManager::remove(const std::string& id, const Caller& caller) {
  const std::optional<v1::Job> current = find(id, caller);
  if (!current) throw JobError(JobError::Code::kNotFound, "no job " + id);
  DeleteOutcome outcome;
  try {
    outcome = store_.delete_job(id);
  } catch (const StoreError& e) {
    throw JobError(JobError::Code::kUnavailable, std::string("job store unavailable: ") + e.what());
  }
  if (outcome == DeleteOutcome::kNotFound) throw JobError(JobError::Code::kNotFound, "no job " + id);
  if (outcome == DeleteOutcome::kNotFinished) {
    throw JobError(JobError::Code::kFailedPrecondition,
                   "job " + id + " is " + v1::JobState_Name(current->state()) + ": cancel it before deleting it");
  }
  metrics_.increment("orbitlab_jobs_deleted_total", {{"reason", "request"}});
  spdlog::info("job={} deleted", id);
  try {
    store_.reclaim_space();
  } catch (const StoreError& e) {  // the job is gone; its space comes back at the next reclaim
    spdlog::warn("job={} deleted, but its space was not reclaimed yet: {}", id, e.what());
  }
}

namespace {
// A retention sweep is due every tenth of the retention time, at least every 10 min and at most
// every second.
std::chrono::milliseconds retention_period(std::chrono::milliseconds retain) {
  return std::clamp(retain / 10, std::chrono::milliseconds(1000), std::chrono::milliseconds(600000));
}
}  // namespace

std::size_t JobManager::sweep_retention() {
  if (config_.retain_finished.count() <= 0) return 0;
  if (!store_.claim_periodic_task("retention", config_.owner, retention_period(config_.retain_finished))) return 0;
  const std::int64_t before = store_rules::now_ms() - config_.retain_finished.count();
  std::size_t deleted = 0;
  for (;;) {
    const std::vector<std::string> ids = store_.delete_finished_before(before, store_rules::kRetentionBatch);
    deleted += ids.size();
    // A first sweep over a long backlog gives way to a shutdown between its batches.
    if (static_cast<int>(ids.size()) < store_rules::kRetentionBatch || stopping_) break;
  }
  if (deleted > 0) {
    metrics_.increment("orbitlab_jobs_deleted_total", {{"reason", "retention"}}, static_cast<double>(deleted));
    store_.reclaim_space();
    spdlog::info("retention: deleted {} jobs finished more than {} s ago", deleted,
                 config_.retain_finished.count() / 1000.0);
  }
  return deleted;
}

void JobManager::retention_loop() {
  for (;;) {
    try {
      sweep_retention();
    } catch (const StoreError& e) {
      spdlog::warn("retention sweep: store failed: {}", e.what());
    }
    std::unique_lock lock(mutex_);
    keeper_wake_.wait_for(lock, retention_period(config_.retain_finished), [this] { return keeper_stop_; });
    if (keeper_stop_) return;
  }
}

v1::Job JobManager::cancel(const std::string& id, const Caller& caller) {
  const std::optional<v1::Job> current = find(id, caller);
  if (!current) throw JobError(JobError::Code::kNotFound, "no job " + id);
  // A run whose final state is written but which has not yet left running_ is finished for
  // every reader (find() says so); a cancel must not be told otherwise.
  const v1::JobState seen = current->state();
  if (seen == v1::JOB_STATE_SUCCEEDED || seen == v1::JOB_STATE_FAILED || seen == v1::JOB_STATE_CANCELLED) {
    throw JobError(JobError::Code::kFailedPrecondition,
                   "job " + id + " already finished as " + v1::JobState_Name(seen));
  }
  {
    std::lock_guard lock(mutex_);
    if (auto it = running_.find(id); it != running_.end()) {
      it->second->cancel_requested = true;
      spdlog::info("job={} cancel requested while running", id);
      return channels_.at(id)->latest_status();
    }
  }
  std::optional<CancelRequest> request;
  try {
    request = store_.request_cancel(id, "cancelled by request before it started");
  } catch (const StoreError& e) {
    throw JobError(JobError::Code::kUnavailable, std::string("job store unavailable: ") + e.what());
  }
  if (!request) throw JobError(JobError::Code::kNotFound, "no job " + id);
  v1::Job& job = request->job;
  {
    std::lock_guard lock(mutex_);
    present_locked(job);
  }
  switch (request->outcome) {
    case CancelRequest::Outcome::kFlagged: {
      // Claimed here a moment ago (its run registers just after the claim, and looks at the
      // store's flag once registered), or running on another replica, whose runner sees the
      // request at its next cancel poll.
      std::lock_guard lock(mutex_);
      if (auto it = running_.find(id); it != running_.end()) {
        it->second->cancel_requested = true;
        spdlog::info("job={} cancel requested while running", id);
      } else {
        spdlog::info("job={} cancel requested; it runs elsewhere", id);
      }
      return job;
    }
    case CancelRequest::Outcome::kCancelled:
      if (last_queue_depth_ > 0) --last_queue_depth_;
      if (job.units_done() > 0) {
        spdlog::info("job={} cancelled while its units ran", id);
        keep_partial_units(id);
      } else {
        spdlog::info("job={} cancelled while queued", id);
      }
      return job;
    case CancelRequest::Outcome::kAlreadyFinished:
      break;
  }
  throw JobError(JobError::Code::kFailedPrecondition,
                 "job " + id + " already finished as " + v1::JobState_Name(job.state()));
}

namespace {
// A read from the store, its failures reported as the API's UNAVAILABLE.
template <typename Read>
auto read_or_unavailable(Read&& read) {
  try {
    return read();
  } catch (const StoreError& e) {
    throw JobError(JobError::Code::kUnavailable, std::string("job store unavailable: ") + e.what());
  }
}
}  // namespace

v1::Result JobManager::result(const std::string& id, const Caller& caller) {
  get(id, caller);  // kNotFound for another tenant's job
  if (auto result = read_or_unavailable([&] { return store_.get_result(id); })) return *result;
  throw_no_result(id, caller);
}

v1::Result JobManager::result_header(const std::string& id) {
  if (auto result = read_or_unavailable([&] { return store_.get_result_header(id); })) return *result;
  throw_no_result(id, Caller::operator_of(""));
}

std::vector<v1::Sample> JobManager::stored_samples(const std::string& id, std::size_t from,
                                                   std::size_t max_count) {
  return read_or_unavailable([&] {
    return store_.read_samples(id, static_cast<std::int64_t>(from), static_cast<std::int64_t>(max_count));
  });
}

std::size_t JobManager::stored_sample_count(const std::string& id) {
  return read_or_unavailable([&] { return static_cast<std::size_t>(store_.count_samples(id)); });
}

void JobManager::throw_no_result(const std::string& id, const Caller& caller) {
  const v1::Job job = get(id, caller);
  throw JobError(JobError::Code::kFailedPrecondition,
                 "job " + id + " has no result: it is " + v1::JobState_Name(job.state()) +
                     (job.error().empty() ? "" : " (" + job.error() + ")"));
}

std::shared_ptr<const JobChannel> JobManager::channel(const std::string& id) const {
  std::lock_guard lock(mutex_);
  auto it = channels_.find(id);
  return it == channels_.end() ? nullptr : it->second;
}

std::shared_ptr<const JobChannel> JobManager::wait_channel(const std::string& id,
                                                          std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  std::shared_ptr<const JobChannel> found;
  channel_added_.wait_for(lock, timeout, [&] {
    auto it = channels_.find(id);
    if (it != channels_.end()) found = it->second;
    return found != nullptr || stopping_.load();
  });
  return found;
}

double JobManager::busy_seconds() const {
  std::lock_guard lock(mutex_);
  double total = finished_busy_seconds_;
  const auto now = std::chrono::steady_clock::now();
  for (const auto& [id, running] : running_) total += std::chrono::duration<double>(now - running->started).count();
  for (const auto& [token, unit] : unit_runs_) total += std::chrono::duration<double>(now - unit.running->started).count();
  return total;
}

std::size_t JobManager::queue_depth() const {
  try {
    last_queue_depth_ = static_cast<std::size_t>(store_.count_queued(std::nullopt));
  } catch (const StoreError&) {
    // The last count: metrics and /readyz keep answering while the store is away.
  }
  return last_queue_depth_;
}

void JobManager::worker_loop() {
  for (;;) {
    {
      // Woken by a submission here or a run ending; otherwise looks in the store every
      // queue_poll for work submitted to other replicas.
      std::unique_lock lock(mutex_);
      queue_changed_.wait_for(lock, config_.queue_poll, [this] { return stopping_ || work_hint_; });
      if (stopping_) return;
      work_hint_ = false;
    }
    store_unsaved();
    std::optional<ClaimedJob> claimed;
    const auto claim_started = std::chrono::steady_clock::now();
    try {
      ClaimRules rules;
      rules.owner = config_.owner;
      rules.lease = config_.lease;
      rules.max_running_per_tenant = config_.max_running_per_tenant;
      claimed = store_.claim_job(rules);
      store_failing_ = false;
    } catch (const StoreError& e) {
      // Nothing changed in the store: the job stays QUEUED. Wait before trying again, not spin.
      store_failed("claim", "-", e);
      std::unique_lock lock(mutex_);
      queue_changed_.wait_for(lock, config_.store_retry_interval, [this] { return stopping_.load(); });
      continue;
    }
    if (!claimed) continue;
    {
      // One claim may reveal more work: let another idle worker look at once.
      std::lock_guard lock(mutex_);
      work_hint_ = true;
    }
    queue_changed_.notify_one();
    ++busy_;
    const std::string id = claimed->job.id();
    try {
      if (claimed->unit >= 0) {
        run_unit(std::move(*claimed), std::chrono::steady_clock::now() - claim_started);
      } else {
        run_job(std::move(*claimed));
      }
    } catch (const std::exception& e) {
      // The worker survives anything a job does; the job itself was marked in run_job.
      spdlog::error("job={} worker caught: {}", id, e.what());
    }
    --busy_;
    {
      std::lock_guard lock(mutex_);
      work_hint_ = true;  // the tenant may start another job now
    }
    queue_changed_.notify_all();
  }
}

void JobManager::queue_watch_loop() {
  std::uint64_t seen = store_.change_version(JobStore::kQueue);
  while (!stopping_) {
    const std::uint64_t now = store_.wait_for_change(JobStore::kQueue, seen, std::chrono::milliseconds(200));
    if (now == seen) continue;
    seen = now;
    {
      std::lock_guard lock(mutex_);
      work_hint_ = true;
    }
    queue_changed_.notify_all();
  }
}

void JobManager::keeper_loop() {
  auto next_heartbeat = std::chrono::steady_clock::now() + config_.heartbeat;
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      keeper_wake_.wait_for(lock, std::min(config_.cancel_poll, config_.heartbeat), [this] { return keeper_stop_; });
      if (keeper_stop_) return;
    }
    const bool heartbeat = std::chrono::steady_clock::now() >= next_heartbeat;
    // The runs carried out here (and final states still to be written): only their leases are
    // renewed, so one this process lost track of runs out and is reaped.
    std::vector<std::int64_t> tokens;
    {
      std::lock_guard lock(mutex_);
      for (const auto& [id, running] : running_) tokens.push_back(running->token);
      for (const auto& [token, unit] : unit_runs_) tokens.push_back(token);
      for (const auto& [id, unsaved] : unsaved_) tokens.push_back(unsaved.token);
    }
    if (!heartbeat && tokens.empty()) continue;
    try {
      // The renewal is due at the heartbeat; between heartbeats the same statement with no
      // extension (no write) polls for cancels and lost leases while runs are held.
      const LeaseStatus status =
          store_.renew_leases(config_.owner, tokens, heartbeat ? config_.lease : std::chrono::milliseconds(0));
      const auto listed = [](const std::vector<std::int64_t>& list, std::int64_t token) {
        return std::find(list.begin(), list.end(), token) != list.end();
      };
      {
        std::lock_guard lock(mutex_);
        for (auto& [id, running] : running_) {
          if (!listed(status.held, running->token) && !running->finishing && !running->lease_lost.exchange(true)) {
            metrics_.increment("orbitlab_leases_lost_total");
            spdlog::warn("job={} lease lost (expired or taken over): the run stops and writes nothing more", id);
          }
          if (listed(status.cancel_requested, running->token) && !running->cancel_requested.exchange(true)) {
            spdlog::info("job={} cancel requested through the store", id);
          }
        }
        for (auto& [token, unit] : unit_runs_) {
          if (!listed(status.held, token) && !unit.running->finishing && !unit.running->lease_lost.exchange(true)) {
            spdlog::info("job={} unit={} no longer held (cancelled, failed, or its lease expired): it stops",
                         unit.job_id, unit.unit);
          }
        }
      }
      if (heartbeat) {
        next_heartbeat = std::chrono::steady_clock::now() + config_.heartbeat;
        reap();
        std::lock_guard lock(mutex_);
        work_hint_ = true;
        queue_changed_.notify_one();
      }
      store_failing_ = false;
    } catch (const StoreError& e) {
      store_failed("heartbeat", "-", e);
      if (heartbeat) next_heartbeat = std::chrono::steady_clock::now() + config_.store_retry_interval;
    }
  }
}

void JobManager::store_failed(const char* what, const std::string& id, const std::exception& e) {
  store_failing_ = true;
  metrics_.increment("orbitlab_store_errors_total");
  spdlog::error("job={} {}: store failed: {}", id, what, e.what());
}

void JobManager::store_unsaved() {
  std::map<std::string, Unsaved> pending;
  {
    std::lock_guard lock(mutex_);
    if (unsaved_.empty()) return;
    pending = unsaved_;
  }
  store_.release_space();
  for (const auto& [id, unsaved] : pending) {
    try {
      store_.finish_run(unsaved.job, unsaved.token, unsaved.result.get());
      std::lock_guard lock(mutex_);
      unsaved_.erase(id);
      spdlog::info("job={} final state {} stored at last", id, v1::JobState_Name(unsaved.job.state()));
    } catch (const LeaseLost&) {
      // Expired meanwhile: the reaper re-runs the job, as after a crash.
      std::lock_guard lock(mutex_);
      unsaved_.erase(id);
    } catch (const StoreError&) {
      metrics_.increment("orbitlab_store_errors_total");
    }
  }
}

std::shared_ptr<const scenario::UnitPlan> JobManager::plan_for(const v1::Job& job) {
  {
    std::lock_guard lock(plans_mutex_);
    if (auto it = plans_.find(job.id()); it != plans_.end()) return it->second;
  }
  std::shared_ptr<const scenario::UnitPlan> plan = plan_spec(job.spec());
  if (!plan) throw std::invalid_argument("job " + job.id() + " has units but its spec plans none");
  std::lock_guard lock(plans_mutex_);
  // A few jobs' plans: units of one job mostly follow each other.
  constexpr std::size_t kPlansKept = 8;
  if (plans_.size() >= kPlansKept) plans_.erase(plans_.begin());
  plans_[job.id()] = plan;
  return plan;
}

scenario::RunOutcome JobManager::merge_job(const v1::Job& job, scenario::SampleSink& sink) {
  const std::shared_ptr<const scenario::UnitPlan> plan = plan_for(job);
  std::vector<scenario::UnitOutput> outputs;
  for (const std::string& bytes : store_.unit_outputs(job.id())) {
    store::UnitOutput record;
    if (!record.ParseFromString(bytes)) throw StoreError("job store holds an unreadable unit output of " + job.id());
    if (record.unit() != outputs.size()) {
      throw StoreError("job " + job.id() + " lacks the output of unit " + std::to_string(outputs.size()));
    }
    outputs.push_back(decode_unit_output(record));
  }
  scenario::RunOutcome outcome = scenario::merge_units(*plan, outputs, sink);
  std::lock_guard lock(plans_mutex_);
  plans_.erase(job.id());
  return outcome;
}

// The rows of the units committed before the end, in unit order, without a summary: the merge
// never ran. Their outputs stay readable for a minute after the end (kUnitOutputsKept), and the
// end was just now. Best effort: if this process dies first, the job stays without them.
void JobManager::keep_partial_units(const std::string& id) {
  try {
    const std::optional<v1::Job> job = store_.get_job(id);
    if (!job || job->units_total() == 0 || job->units_done() == 0) return;
    if (job->state() != v1::JOB_STATE_FAILED && job->state() != v1::JOB_STATE_CANCELLED) return;
    std::vector<store::UnitOutput> records;
    for (const std::string& bytes : store_.unit_outputs(id)) {
      if (!records.emplace_back().ParseFromString(bytes)) throw StoreError("an unreadable unit output");
    }
    std::sort(records.begin(), records.end(), [](const auto& a, const auto& b) { return a.unit() < b.unit(); });
    v1::UnitRows header;
    describe_rows(*job, header);
    v1::Result result;
    result.set_job_id(id);
    result.set_partial(true);
    *result.mutable_columns() = header.columns();
    if (header.has_abscissa()) *result.mutable_abscissa() = header.abscissa();
    for (const store::UnitOutput& record : records) {
      for (const auto& row : record.rows()) {
        v1::Sample* sample = result.add_samples();
        sample->set_t_s(row.abscissa());
        *sample->mutable_values() = row.values();
      }
    }
    {
      std::lock_guard lock(plans_mutex_);
      plans_.erase(id);
    }
    if (result.samples_size() == 0) return;
    if (store_.keep_partial_result(id, result)) {
      spdlog::info("job={} kept the rows of its {} committed units as its partial result", id, records.size());
    }
  } catch (const std::exception& e) {
    spdlog::warn("job={} the rows of its committed units were not kept: {}", id, e.what());
  }
}

std::vector<std::pair<std::int64_t, v1::UnitRows>> JobManager::committed_units(const v1::Job& job, std::int64_t after,
                                                                               int max_count) {
  std::vector<std::pair<std::int64_t, v1::UnitRows>> events;
  for (const CommittedUnit& unit : read_or_unavailable([&] { return store_.committed_units(job.id(), after, max_count); })) {
    store::UnitOutput record;
    if (!record.ParseFromString(unit.output)) throw StoreError("job store holds an unreadable unit output of " + job.id());
    v1::UnitRows rows;
    rows.set_unit(static_cast<std::uint32_t>(unit.unit));
    for (const auto& row : record.rows()) {
      v1::Sample* sample = rows.add_samples();
      sample->set_t_s(row.abscissa());
      *sample->mutable_values() = row.values();
    }
    events.emplace_back(unit.ordinal, std::move(rows));
  }
  return events;
}

namespace {
// What a plan's begin() declares, as the API's columns.
class HeaderSink final : public scenario::SampleSink {
 public:
  explicit HeaderSink(v1::UnitRows& rows) : rows_(rows) {}
  void on_abscissa(const scenario::ColumnInfo& a) override {
    rows_.mutable_abscissa()->set_name(a.name);
    rows_.mutable_abscissa()->set_unit(a.unit);
  }
  void on_columns(const std::vector<scenario::ColumnInfo>& columns) override {
    for (const auto& c : columns) *rows_.add_columns() = to_column(c);
  }
  void on_sample(double, std::span<const double>) override {}

 private:
  v1::UnitRows& rows_;
};
}  // namespace

void JobManager::describe_rows(const v1::Job& job, v1::UnitRows& rows) {
  HeaderSink sink(rows);
  plan_for(job)->begin(sink);
}

void JobManager::run_unit(ClaimedJob claimed, std::chrono::steady_clock::duration claim_time) {
  const std::string id = claimed.job.id();
  const int unit = claimed.unit;
  auto running = std::make_shared<Running>();
  running->token = claimed.token;
  {
    std::lock_guard lock(mutex_);
    unit_runs_[claimed.token] = {id, unit, running};
  }
  const char* outcome = "abandoned";  // its job ended, its lease expired, or the store failed
  const auto forget = [&] {
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - running->started).count();
    metrics_.increment("orbitlab_units_finished_total", {{"outcome", outcome}});
    metrics_.observe("orbitlab_unit_run_seconds", {}, seconds);
    {
      std::lock_guard lock(mutex_);
      finished_busy_seconds_ += seconds;
      unit_runs_.erase(claimed.token);
    }
    running_changed_.notify_all();
  };
  spdlog::debug("job={} unit={} running attempt={} token={}", id, unit, claimed.unit_attempt, claimed.token);
  const std::function<bool()> stop = [&] {
    return running->cancel_requested.load(std::memory_order_relaxed) ||
           running->lease_lost.load(std::memory_order_relaxed) || aborting_.load(std::memory_order_relaxed);
  };
  std::optional<scenario::UnitOutput> output;
  std::string failure;
  try {
    scenario::UnitOutput out = plan_for(claimed.job)->run_unit(unit, stop);
    if (!stop()) output = std::move(out);
  } catch (const std::exception& e) {
    failure = e.what();
  }
  std::optional<ClaimedJob> merge;
  try {
    if (running->lease_lost || running->cancel_requested) {
      // Its job ended (cancelled, failed) or another run has the unit: nothing to write.
    } else if (!failure.empty()) {
      spdlog::error("job={} unit={} failed: {}", id, unit, failure);
      store_.fail_unit(claimed, "unit " + std::to_string(unit) + " failed: " + failure);
      outcome = "failed";
      keep_partial_units(id);
    } else if (!output) {
      store_.release_unit(claimed);  // shutting down: another worker takes it
      outcome = "released";
    } else {
      std::string bytes;
      if (!encode_unit_output(id, unit, *output).SerializeToString(&bytes)) {
        throw StoreError("cannot serialize the output of unit " + std::to_string(unit));
      }
      running->finishing = true;
      ClaimRules rules;
      rules.owner = config_.owner;
      rules.lease = config_.lease;
      const auto commit_started = std::chrono::steady_clock::now();
      merge = store_.commit_unit(claimed, bytes, rules);
      outcome = "committed";
      metrics_.observe("orbitlab_unit_store_seconds", {},
                       std::chrono::duration<double>(claim_time + (std::chrono::steady_clock::now() - commit_started)).count());
      store_failing_ = false;
    }
  } catch (const LeaseLost& e) {
    spdlog::info("job={} unit={} not committed: {}", id, unit, e.what());
  } catch (const StoreError& e) {
    // Not written: its lease runs out and the unit is run again, as after a crash.
    store_failed("unit", id, e);
  }
  forget();
  if (merge) {
    spdlog::info("job={} all {} units in: merging here", id, merge->job.units_total());
    run_job(std::move(*merge));
  }
}

void JobManager::finish_channel(const std::string& id, const v1::Job& final_status) {
  std::lock_guard lock(mutex_);
  if (auto it = channels_.find(id); it != channels_.end()) {
    it->second->close(final_status);
    channels_.erase(it);
  }
  if (auto it = running_.find(id); it != running_.end()) {
    finished_busy_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - it->second->started).count();
    running_.erase(it);
  }
  running_changed_.notify_all();
}

void JobManager::run_job(ClaimedJob claimed) {
  v1::Job job = std::move(claimed.job);
  const std::string id = job.id();
  const std::int64_t token = claimed.token;
  auto channel = std::make_shared<JobChannel>(job);
  auto running = std::make_shared<Running>();
  running->token = token;
  {
    std::lock_guard lock(mutex_);
    channels_[id] = channel;
    running_[id] = running;
  }
  channel_added_.notify_all();
  store_.note_change(id);  // a watcher following the job through the store attaches here
  // A cancel that reached the store between the claim and the registration above.
  try {
    const LeaseStatus status = store_.renew_leases(config_.owner, {token}, std::chrono::milliseconds(0));
    if (std::find(status.cancel_requested.begin(), status.cancel_requested.end(), token) != status.cancel_requested.end()) {
      running->cancel_requested = true;
    }
  } catch (const StoreError&) {
    // The keeper's next poll sees it.
  }
  const std::string tenant = job.tenant().empty() ? "-" : job.tenant();
  spdlog::info("job={} tenant={} running attempt={} token={}", id, tenant, job.attempt(), token);

  const auto t0 = std::chrono::steady_clock::now();
  v1::Result result;
  result.set_job_id(id);
  StreamingSink sink(id, token, result, *channel, store_, metrics_);
  JobControl control({running->cancel_requested, aborting_, running->lease_lost}, job, token, *channel, store_,
                     config_, *tasks_);
  std::optional<scenario::RunOutcome> outcome;
  std::string failure;
  bool store_away = false;
  bool store_refused = false;
  try {
    if (claimed.merge) {
      outcome = merge_job(job, sink);
    } else {
      outcome = config_.run ? config_.run(job.spec(), sink, control) : run_spec(job.spec(), sink, control);
    }
    if (outcome->status == scenario::RunStatus::kCompleted) sink.flush();
  } catch (const LeaseLost&) {
    running->lease_lost = true;
  } catch (const StoreUnavailable& e) {
    store_away = true;
    store_failed("run", id, e);
  } catch (const StoreError& e) {
    // The store refused the samples (a full disk): what it holds of them is not kept.
    store_refused = true;
    outcome.reset();
    failure = e.what();
  } catch (const std::exception& e) {
    outcome.reset();
    failure = e.what();
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  if (running->lease_lost) {
    // Another run holds the job now (or will, once it is reaped): nothing of this one is
    // written. Watchers here see the store's view of the job.
    metrics_.increment("orbitlab_jobs_finished_total", {{"kind", job.kind()}, {"state", "LEASE_LOST"}});
    std::optional<v1::Job> now;
    try {
      now = store_.get_job(id);
    } catch (const StoreError&) {
    }
    finish_channel(id, now ? *now : job);
    spdlog::warn("job={} tenant={} abandoned after {:.3f} s: lease lost", id, tenant, seconds);
    return;
  }
  if (store_away) {
    // Not the job's fault: back to the queue (or, if the database stays away past the lease,
    // re-queued by whichever replica reaps it).
    job.set_state(v1::JOB_STATE_QUEUED);
    job.set_progress(0);
  } else if (!outcome) {
    job.set_state(v1::JOB_STATE_FAILED);
    job.set_error("run failed: " + failure);
  } else if (outcome->status == scenario::RunStatus::kCompleted) {
    job.set_state(v1::JOB_STATE_SUCCEEDED);
    job.set_progress(1.0);
    for (const auto& m : outcome->summary) {
      v1::Metric* metric = result.add_summary();
      metric->set_name(m.name);
      metric->set_value(m.value);
      metric->set_unit(m.unit);
      metric->set_group(m.group);
      metric->set_quantity(m.quantity);
      metric->set_value_name(m.value_name);
      metric->set_series(m.series);
      if (m.index) metric->set_index(static_cast<std::uint32_t>(*m.index));
      metric->set_value_kind(m.kind == scenario::SummaryMetric::Kind::kFlag         ? v1::METRIC_VALUE_KIND_FLAG
                             : m.kind == scenario::SummaryMetric::Kind::kLowerBound ? v1::METRIC_VALUE_KIND_LOWER_BOUND
                                                                                      : v1::METRIC_VALUE_KIND_NUMBER);
      if (m.at) metric->set_at(*m.at);
      metric->set_at_unit(m.at_unit);
    }
  } else if (running->cancel_requested) {
    job.set_state(v1::JOB_STATE_CANCELLED);
    job.set_error("cancelled by request while running");
  } else {
    // Server shutdown: back to the queue, to run again at the next start or on another replica.
    job.set_state(v1::JOB_STATE_QUEUED);
    job.set_progress(0);
  }
  if (job.state() != v1::JOB_STATE_QUEUED) job.set_finished_unix_ms(now_unix_ms());
  // A run that failed or was cancelled keeps what it produced (#18 item 6): its samples up to
  // where it stopped, marked partial, without a summary. What the sink holds is flushed first;
  // a store that refuses it leaves the chunks already written.
  const bool partial = (job.state() == v1::JOB_STATE_FAILED || job.state() == v1::JOB_STATE_CANCELLED) &&
                       result.columns_size() > 0 && !store_refused;
  if (partial) {
    try {
      sink.flush();
    } catch (const std::exception& e) {
      spdlog::warn("job={} last samples of the partial result not stored: {}", id, e.what());
    }
    result.set_partial(true);
  }
  const v1::Result* kept = job.state() == v1::JOB_STATE_SUCCEEDED || partial ? &result : nullptr;

  bool lost = false;
  running->finishing = true;
  try {
    store_.finish_run(job, token, kept);
  } catch (const LeaseLost& e) {
    lost = true;
    metrics_.increment("orbitlab_leases_lost_total");
    spdlog::warn("job={} final state not written: {}", id, e.what());
  } catch (const StoreUnavailable& e) {
    // Kept until the store answers again (store_unsaved); if the lease expires meanwhile the job
    // is re-run elsewhere, as after a crash.
    store_failed("finish", id, e);
    std::lock_guard lock(mutex_);
    unsaved_[id] = {job, token, kept ? std::make_shared<const v1::Result>(result) : nullptr};
  } catch (const StoreError& e) {
    store_failed("finish", id, e);
    job.set_state(v1::JOB_STATE_FAILED);
    job.set_error(std::string("result could not be stored: ") + e.what());
    store_.release_space();
    try {
      store_.finish_run(job, token, nullptr);  // the FAILED state fits once the samples are gone
      store_failing_ = false;
    } catch (const LeaseLost&) {
      lost = true;
    } catch (const StoreError& again) {
      store_failed("finish (FAILED)", id, again);
      spdlog::error("job={} store failed again: {}; FAILED is kept in memory", id, again.what());
      std::lock_guard lock(mutex_);
      unsaved_[id] = {job, token, nullptr};
    }
  }
  if (lost) {
    std::optional<v1::Job> now;
    try {
      now = store_.get_job(id);
    } catch (const StoreError&) {
    }
    if (now) job = *now;
  }
  finish_channel(id, job);
  metrics_.observe("orbitlab_job_run_seconds", {{"kind", job.kind()}}, seconds);
  metrics_.increment("orbitlab_jobs_finished_total",
                     {{"kind", job.kind()}, {"state", v1::JobState_Name(job.state())}});
  spdlog::info("job={} tenant={} {} in {:.3f} s{}{}", id, tenant, v1::JobState_Name(job.state()), seconds,
               job.error().empty() ? "" : ": ", job.error());
}

}  // namespace orbitlab::server
