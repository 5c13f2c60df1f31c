#include "server/jobs/job_manager.h"

#include <spdlog/spdlog.h>

#include <cstdio>

#include "server/jobs/job_kinds.h"
#include "server/jobs/scenario_runner.h"

namespace orbitlab::server {

namespace {

std::int64_t now_unix_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

bool is_terminal(v1::JobState s) {
  return s == v1::JOB_STATE_SUCCEEDED || s == v1::JOB_STATE_FAILED ||
         s == v1::JOB_STATE_CANCELLED;
}

// Streams a run's samples: each goes to the live channel at once and, in chunks of
// kSamplesPerChunk, to the store, after which the channel lets it go. The run's columns go to
// the result, which thus never holds the samples themselves.
class StreamingSink final : public scenario::SampleSink {
 public:
  static constexpr std::size_t kSamplesPerChunk = 1024;

  StreamingSink(const std::string& id, v1::Result& result, JobChannel& channel, JobStore& store, Metrics& metrics)
      : id_(id), result_(result), channel_(channel), store_(store), metrics_(metrics) {}
  void on_abscissa(const scenario::ColumnInfo& abscissa) override {
    result_.mutable_abscissa()->set_name(abscissa.name);
    result_.mutable_abscissa()->set_unit(abscissa.unit);
    channel_.set_abscissa(result_.abscissa());
  }
  void on_columns(const std::vector<scenario::ColumnInfo>& columns) override {
    std::vector<v1::Column> proto_columns;
    for (const auto& c : columns) {
      v1::Column* column = result_.add_columns();
      column->set_name(c.name);
      column->set_unit(c.unit);
      column->set_group(c.group);
      column->set_quantity(c.quantity);
      proto_columns.push_back(*column);
    }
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
      store_.append_samples(id_, static_cast<std::int64_t>(flushed_), pending_);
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
  v1::Result& result_;
  JobChannel& channel_;
  JobStore& store_;
  Metrics& metrics_;
  std::vector<v1::Sample> pending_;
  std::size_t flushed_ = 0;
};

class JobControl final : public scenario::RunControl {
 public:
  JobControl(const std::atomic<bool>& cancel, const std::atomic<bool>& abort, v1::Job& job,
             JobChannel& channel, std::chrono::milliseconds interval, TaskPool& pool)
      : cancel_(cancel), abort_(abort), job_(job), channel_(channel), interval_(interval), pool_(pool) {}
  void parallel_for(int count, const std::function<void(int)>& task) override { pool_.run(count, task); }
  bool stop_requested() const override {
    return cancel_.load(std::memory_order_relaxed) || abort_.load(std::memory_order_relaxed);
  }
  void on_progress(double fraction) override {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_publish_ < interval_) return;
    last_publish_ = now;
    job_.set_progress(fraction);
    channel_.publish_status(job_);
  }

 private:
  const std::atomic<bool>& cancel_;
  const std::atomic<bool>& abort_;
  v1::Job& job_;
  JobChannel& channel_;
  std::chrono::milliseconds interval_;
  std::chrono::steady_clock::time_point last_publish_{};
  TaskPool& pool_;
};

}  // namespace

JobManager::JobManager(JobStore& store, Metrics& metrics, JobManagerConfig config)
    : store_(store), metrics_(metrics), config_(std::move(config)), id_random_(std::random_device{}()) {
  if (config_.workers == 0) config_.workers = std::max(1u, std::thread::hardware_concurrency());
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
}

JobManager::~JobManager() { shutdown(std::chrono::milliseconds(0)); }

std::string JobManager::new_job_id() {
  char buffer[20];
  std::snprintf(buffer, sizeof buffer, "j%016llx",
                static_cast<unsigned long long>(id_random_()));
  return buffer;
}

void JobManager::start() {
  std::vector<v1::Job> interrupted = store_.jobs_in_state(v1::JOB_STATE_RUNNING);
  for (v1::Job& job : interrupted) {
    if (job.attempt() >= config_.max_attempts) {
      job.set_state(v1::JOB_STATE_FAILED);
      job.set_error("interrupted by a server stop in " + std::to_string(job.attempt()) +
                    " attempts; not retried again");
      job.set_finished_unix_ms(now_unix_ms());
      spdlog::warn("job={} recovery: failed after {} interrupted attempts", job.id(),
                   job.attempt());
    } else {
      job.set_state(v1::JOB_STATE_QUEUED);
      job.set_progress(0);
      spdlog::info("job={} recovery: attempt {} was interrupted, queued again", job.id(),
                   job.attempt());
    }
    store_.update_job(job);
  }
  std::lock_guard lock(mutex_);
  for (v1::Job& job : store_.jobs_in_state(v1::JOB_STATE_QUEUED)) {
    channels_[job.id()] = std::make_shared<JobChannel>(job);
    queue_.push_back(job.id(), job.tenant());
  }
  if (!queue_.empty()) spdlog::info("recovery: {} queued jobs", queue_.size());
  for (unsigned k = 0; k < config_.workers; ++k) workers_.emplace_back([this] { worker_loop(); });
  accepting_ = true;
}

void JobManager::shutdown(std::chrono::milliseconds drain) {
  accepting_ = false;
  {
    std::unique_lock lock(mutex_);
    if (stopping_.exchange(true) && workers_.empty()) return;
    queue_changed_.notify_all();
    if (!running_changed_.wait_for(lock, drain, [this] { return running_.empty(); })) {
      spdlog::info("shutdown: {} running jobs did not finish within {} ms; they will run again "
                   "at the next start",
                   running_.size(), drain.count());
    }
    aborting_ = true;
  }
  for (auto& worker : workers_) {
    if (worker.joinable()) worker.join();
  }
  workers_.clear();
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

  std::lock_guard lock(mutex_);
  if (queue_.size() >= config_.queue_capacity) {
    metrics_.increment("orbitlab_jobs_rejected_total", {{"reason", "queue_full"}});
    throw JobError(JobError::Code::kQueueFull,
                   "queue is full (" + std::to_string(config_.queue_capacity) +
                       " jobs waiting); retry later");
  }
  if (config_.max_queued_per_tenant > 0 && queue_.size_of(caller.tenant) >= config_.max_queued_per_tenant) {
    metrics_.increment("orbitlab_jobs_rejected_total", {{"reason", "tenant_queue_full"}});
    throw JobError(JobError::Code::kQueueFull,
                   "this tenant has " + std::to_string(config_.max_queued_per_tenant) +
                       " jobs waiting, the most one tenant may (--max-queued-per-tenant); retry later");
  }
  job.set_id(new_job_id());
  try {
    store_.insert_job(job);
    store_failing_ = false;
  } catch (const StoreError& e) {
    store_failed("submit", job.id(), e);
    throw JobError(JobError::Code::kUnavailable, std::string("job store unavailable: ") + e.what());
  }
  channels_[job.id()] = std::make_shared<JobChannel>(job);
  queue_.push_back(job.id(), job.tenant());
  queue_changed_.notify_one();
  metrics_.increment("orbitlab_jobs_submitted_total", {{"kind", job.kind()}});
  spdlog::info("job={} tenant={} submitted kind={} name=\"{}\" duration_s={}", job.id(),
               job.tenant().empty() ? "-" : job.tenant(), job.kind(), spec.name(), spec.duration_s());
  return job;
}

void JobManager::present_locked(v1::Job& job) const {
  if (auto it = unsaved_.find(job.id()); it != unsaved_.end()) job = it->second;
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
    job = store_.get_job(id);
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

JobPage JobManager::list(v1::JobState state, int page_size, const std::string& page_token, const Caller& caller) {
  if (page_size <= 0) page_size = 50;
  page_size = std::min(page_size, 500);
  JobPage page;
  try {
    page = store_.list_jobs(state, page_size, page_token,
                            caller.admin ? std::nullopt : std::optional<std::string>(caller.tenant));
  } catch (const std::invalid_argument& e) {
    throw JobError(JobError::Code::kInvalidArgument, e.what());
  }
  // Running jobs carry live progress in their channel; unsaved final states win over the disk.
  for (v1::Job& job : page.jobs) {
    if (auto live = channel(job.id())) job = live->latest_status();
  }
  std::lock_guard lock(mutex_);
  for (v1::Job& job : page.jobs) present_locked(job);
  return page;
}

v1::Job JobManager::cancel(const std::string& id, const Caller& caller) {
  if (!find(id, caller)) throw JobError(JobError::Code::kNotFound, "no job " + id);
  std::unique_lock lock(mutex_);
  if (auto it = running_.find(id); it != running_.end()) {
    it->second->cancel_requested = true;
    spdlog::info("job={} cancel requested while running", id);
    return channels_.at(id)->latest_status();
  }
  std::optional<v1::Job> job = store_.get_job(id);
  if (!job) throw JobError(JobError::Code::kNotFound, "no job " + id);
  present_locked(*job);
  if (is_terminal(job->state())) {
    throw JobError(JobError::Code::kFailedPrecondition,
                   "job " + id + " already finished as " + v1::JobState_Name(job->state()));
  }
  job->set_state(v1::JOB_STATE_CANCELLED);
  job->set_error("cancelled by request before it started");
  job->set_finished_unix_ms(now_unix_ms());
  store_.update_job(*job);
  queue_.erase(id);
  if (auto it = channels_.find(id); it != channels_.end()) {
    it->second->close(*job);
    channels_.erase(it);
  }
  spdlog::info("job={} cancelled while queued", id);
  return *job;
}

v1::Result JobManager::result(const std::string& id, const Caller& caller) {
  get(id, caller);  // kNotFound for another tenant's job
  if (auto result = store_.get_result(id)) return *result;
  throw_no_result(id, caller);
}

v1::Result JobManager::result_header(const std::string& id) {
  if (auto result = store_.get_result_header(id)) return *result;
  throw_no_result(id, Caller::operator_of(""));
}

std::vector<v1::Sample> JobManager::stored_samples(const std::string& id, std::size_t from,
                                                   std::size_t max_count) {
  return store_.read_samples(id, static_cast<std::int64_t>(from), static_cast<std::int64_t>(max_count));
}

std::size_t JobManager::stored_sample_count(const std::string& id) {
  return static_cast<std::size_t>(store_.count_samples(id));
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

double JobManager::busy_seconds() const {
  std::lock_guard lock(mutex_);
  double total = finished_busy_seconds_;
  const auto now = std::chrono::steady_clock::now();
  for (const auto& [id, running] : running_) total += std::chrono::duration<double>(now - running->started).count();
  return total;
}

std::size_t JobManager::queue_depth() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

bool JobManager::may_start_locked(const std::string& tenant) const {
  if (config_.max_running_per_tenant == 0) return true;
  const auto it = running_by_tenant_.find(tenant);
  return it == running_by_tenant_.end() || it->second < config_.max_running_per_tenant;
}

void JobManager::worker_loop() {
  for (;;) {
    std::string id;
    std::string tenant;
    {
      std::unique_lock lock(mutex_);
      const auto may_start = [this](const std::string& t) { return may_start_locked(t); };
      queue_changed_.wait(lock, [&] { return stopping_ || queue_.any_may_start(may_start); });
      if (stopping_) return;
      FairQueue::Entry next = *queue_.pop(may_start);
      id = std::move(next.id);
      tenant = std::move(next.tenant);
      ++running_by_tenant_[tenant];
    }
    ++busy_;
    store_unsaved();
    try {
      run_job(id);
    } catch (const std::exception& e) {
      // The worker survives anything a job does; the job itself was marked in run_job.
      spdlog::error("job={} worker caught: {}", id, e.what());
    }
    --busy_;
    {
      // The tenant may start another job now: another worker may be waiting for that.
      std::lock_guard lock(mutex_);
      if (--running_by_tenant_[tenant] == 0) running_by_tenant_.erase(tenant);
    }
    queue_changed_.notify_all();
    if (!store_writable()) {
      // The store refuses writes (run_job put its job back): wait before trying again, not spin.
      std::unique_lock lock(mutex_);
      queue_changed_.wait_for(lock, config_.store_retry_interval, [this] { return stopping_.load(); });
    }
  }
}

void JobManager::store_failed(const char* what, const std::string& id, const std::exception& e) {
  store_failing_ = true;
  metrics_.increment("orbitlab_store_errors_total");
  spdlog::error("job={} {}: store failed: {}", id, what, e.what());
}

void JobManager::store_unsaved() {
  std::map<std::string, v1::Job> pending;
  {
    std::lock_guard lock(mutex_);
    if (unsaved_.empty()) return;
    pending = unsaved_;
  }
  store_.release_space();
  for (const auto& [id, job] : pending) {
    try {
      store_.discard_samples(id);
      store_.update_job(job);
      std::lock_guard lock(mutex_);
      unsaved_.erase(id);
      spdlog::info("job={} final state {} stored at last", id, v1::JobState_Name(job.state()));
    } catch (const StoreError&) {
      metrics_.increment("orbitlab_store_errors_total");
    }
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

void JobManager::run_job(const std::string& id) {
  std::shared_ptr<JobChannel> channel;
  std::shared_ptr<Running> running;
  v1::Job job;
  {
    std::lock_guard lock(mutex_);
    std::optional<v1::Job> stored = store_.get_job(id);
    if (!stored || stored->state() != v1::JOB_STATE_QUEUED) return;  // cancelled meanwhile
    job = *stored;
    job.set_state(v1::JOB_STATE_RUNNING);
    job.set_attempt(job.attempt() + 1);
    job.set_started_unix_ms(now_unix_ms());
    job.set_progress(0);
    try {
      store_.update_job(job);
      store_failing_ = false;
    } catch (const StoreError& e) {
      // Still QUEUED on disk: back to the queue's front, to start once the store takes writes.
      store_failed("start", id, e);
      queue_.push_front(id, stored->tenant());
      return;
    }
    channel = channels_.at(id);
    running = std::make_shared<Running>();
    running_[id] = running;
  }
  channel->publish_status(job);
  const std::string tenant = job.tenant().empty() ? "-" : job.tenant();
  spdlog::info("job={} tenant={} running attempt={}", id, tenant, job.attempt());

  const auto t0 = std::chrono::steady_clock::now();
  v1::Result result;
  result.set_job_id(id);
  StreamingSink sink(id, result, *channel, store_, metrics_);
  JobControl control(running->cancel_requested, aborting_, job, *channel,
                     config_.progress_interval, *tasks_);
  std::optional<scenario::RunOutcome> outcome;
  std::string failure;
  try {
    store_.discard_samples(id);  // an interrupted earlier attempt's
    outcome = config_.run ? config_.run(job.spec(), sink, control) : run_spec(job.spec(), sink, control);
    if (outcome->status == scenario::RunStatus::kCompleted) sink.flush();
  } catch (const std::exception& e) {
    outcome.reset();
    failure = e.what();
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  if (!outcome) {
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
    }
  } else if (running->cancel_requested) {
    job.set_state(v1::JOB_STATE_CANCELLED);
    job.set_error("cancelled by request while running");
  } else {
    // Server shutdown: back to the queue, to run again at the next start.
    job.set_state(v1::JOB_STATE_QUEUED);
    job.set_progress(0);
  }
  if (job.state() != v1::JOB_STATE_QUEUED) job.set_finished_unix_ms(now_unix_ms());

  try {
    if (job.state() == v1::JOB_STATE_SUCCEEDED) {
      store_.complete_job(job, result);
    } else {
      // A queued job runs again from the start; failed or cancelled runs have no result.
      store_.discard_samples(id);
      store_.update_job(job);
    }
  } catch (const StoreError& e) {
    store_failed("finish", id, e);
    job.set_state(v1::JOB_STATE_FAILED);
    job.set_error(std::string("result could not be stored: ") + e.what());
    store_.release_space();
    try {
      store_.discard_samples(id);
      store_.update_job(job);
      store_failing_ = false;  // the FAILED state fits once the samples are gone
    } catch (const StoreError& again) {
      store_failed("finish (FAILED)", id, again);
      spdlog::error("job={} store failed again: {}; FAILED is kept in memory", id, again.what());
      std::lock_guard lock(mutex_);
      unsaved_[id] = job;
    }
  }
  finish_channel(id, job);
  metrics_.observe("orbitlab_job_run_seconds", {{"kind", job.kind()}}, seconds);
  metrics_.increment("orbitlab_jobs_finished_total",
                     {{"kind", job.kind()}, {"state", v1::JobState_Name(job.state())}});
  spdlog::info("job={} tenant={} {} in {:.3f} s{}{}", id, tenant, v1::JobState_Name(job.state()), seconds,
               job.error().empty() ? "" : ": ", job.error());
}

}  // namespace orbitlab::server
