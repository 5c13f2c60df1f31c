#pragma once
// JobManager: accepts jobs into the store's queue, runs the jobs its workers claim from it, and
// keeps the live channels of the runs it holds. It owns the worker threads and a lease keeper;
// the engine runs synchronously on the workers. Several managers (replicas) may share one store:
// the store's claim, leases and fencing tokens (job_store.h) decide who runs what.
// Promises:
//  - submit() returns only after the job is durable in the store (or throws and stores nothing);
//  - a full queue is refused (kQueueFull), never silently dropped;
//  - cancel() stops a job running here within one integration step (well under a second), one
//    running on another replica within that replica's cancel poll (about a second);
//  - jobs whose lease expired (their runner crashed, paused or lost the store) are re-queued
//    (attempt counter) or, after max_attempts, FAILED with the reason — at start() and on every
//    heartbeat; a run whose lease is lost stops and writes nothing more;
//  - shutdown() stops taking jobs, lets running ones finish within the drain time, and puts
//    the rest back to QUEUED so that the next start (or another replica) runs them again.
// Never: block a worker on a subscriber (channels are cursor-based), lose an accepted job.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <stdexcept>
#include <thread>
#include <vector>

#include "engine/scenario/run.h"
#include "engine/scenario/units.h"
#include "server/jobs/caller.h"
#include "server/jobs/job_channel.h"
#include "server/jobs/task_pool.h"
#include "server/store/job_store.h"
#include "server/util/metrics.h"

namespace orbitlab::server {

class JobError : public std::runtime_error {
 public:
  enum class Code { kInvalidArgument, kNotFound, kQueueFull, kFailedPrecondition, kUnavailable };
  JobError(Code code, const std::string& message, std::vector<scenario::FieldError> fields = {})
      : std::runtime_error(message), code_(code), fields_(std::move(fields)) {}
  Code code() const { return code_; }
  // For kInvalidArgument: each rejected field with its path.
  const std::vector<scenario::FieldError>& fields() const { return fields_; }

 private:
  Code code_;
  std::vector<scenario::FieldError> fields_;
};

// Runs one job's scenario: run_spec (scenario_runner.h) unless a test puts a faulty one here.
using ScenarioRunner = std::function<scenario::RunOutcome(const v1::JobSpec&, scenario::SampleSink&, scenario::RunControl&)>;

struct JobManagerConfig {
  ScenarioRunner run;    // empty: run_spec, a campaign as units in the store; set: every job run whole by it
  unsigned workers = 0;  // 0: one per core
  // Queued jobs in the whole store (every replica's submissions count).
  std::size_t queue_capacity = 256;
  // Sharing between tenants (#14 item 5): claims take tenants in turn (job_store.h); one
  // tenant may hold at most this many queued jobs (0: the whole queue) and run at most this many
  // at once over the store (0: no limit). The server derives defaults (config.h).
  std::size_t max_queued_per_tenant = 0;
  unsigned max_running_per_tenant = 0;
  // This manager's name in the leases it holds: unique among the store's live claimers.
  std::string owner;  // empty: host name, pid and a random suffix
  std::chrono::milliseconds lease{30000};
  std::chrono::milliseconds heartbeat{10000};
  // How often an idle worker looks in the store for work submitted elsewhere, and how often a
  // cancel sent to another replica is looked for.
  std::chrono::milliseconds queue_poll{500};
  std::chrono::milliseconds cancel_poll{1000};
  // How often a run's progress is written to the store (what other replicas report).
  std::chrono::milliseconds progress_store_interval{2000};
  scenario::JobLimits limits;
  std::uint32_t max_attempts = 3;
  std::chrono::milliseconds progress_interval{250};
  // How long a worker waits before it tries a job again after the store refused to mark it
  // RUNNING (a full disk).
  std::chrono::milliseconds store_retry_interval{1000};
  // Finished jobs older than this (since they finished) are deleted, with their results, by
  // whichever replica's sweep holds the store's "retention" task; zero: kept for ever.
  std::chrono::milliseconds retain_finished{0};
};

class JobManager {
 public:
  JobManager(JobStore& store, Metrics& metrics, JobManagerConfig config);
  ~JobManager();
  JobManager(const JobManager&) = delete;
  JobManager& operator=(const JobManager&) = delete;

  // Recovers jobs from the store and starts the workers.
  void start();
  void shutdown(std::chrono::milliseconds drain);

  // Every request names its caller (caller.h): the job is the caller's tenant's, and another
  // tenant's job is kNotFound.
  v1::Job submit(const v1::JobSpec& spec, const Caller& caller);
  v1::Job get(const std::string& id, const Caller& caller);
  // filter.tenant is the caller's (every tenant's for an operator); an unknown kind is kInvalidArgument.
  JobPage list(JobFilter filter, int page_size, const std::string& page_token, const Caller& caller);
  v1::Job cancel(const std::string& id, const Caller& caller);
  // Deletes a finished job and its result, and gives the space back; kFailedPrecondition while
  // it is queued or running, kNotFound if the caller may not see it.
  void remove(const std::string& id, const Caller& caller);
  // One retention sweep if it is due here (the store's periodic task): how many jobs it deleted.
  std::size_t sweep_retention();
  v1::Result result(const std::string& id, const Caller& caller);
  // The result without its streamed samples, and those samples read in pieces: how a watcher
  // replays a long run without holding it whole (after get() has admitted its caller).
  v1::Result result_header(const std::string& id);
  std::vector<v1::Sample> stored_samples(const std::string& id, std::size_t from, std::size_t max_count);
  // A campaign's units committed after its `after`-th commit, as live-view events (columns not
  // set); at most max_count.
  std::vector<std::pair<std::int64_t, v1::UnitRows>> committed_units(const v1::Job& job, std::int64_t after,
                                                                     int max_count);
  // The columns (and abscissa) a campaign's rows have, from its plan: what the first UnitRows
  // event of a watch carries.
  void describe_rows(const v1::Job& job, v1::UnitRows& rows);
  std::size_t stored_sample_count(const std::string& id);
  // The live channel of a queued or running job; nullptr once the job is finished.
  std::shared_ptr<const JobChannel> channel(const std::string& id) const;
  // The same, waiting up to `timeout` for a run of the job to start here.
  std::shared_ptr<const JobChannel> wait_channel(const std::string& id, std::chrono::milliseconds timeout) const;
  // The store's change feed for a job (JobStore::wait_for_change): a state, progress or unit
  // change anywhere, or a run starting here.
  std::uint64_t change_version(const std::string& id) const { return store_.change_version(id); }
  std::uint64_t wait_for_change(const std::string& id, std::uint64_t seen, std::chrono::milliseconds timeout) const {
    return store_.wait_for_change(id, seen, timeout);
  }

  // Queued jobs in the store (the last known count while the store is away).
  std::size_t queue_depth() const;
  const std::string& owner() const { return config_.owner; }
  unsigned busy_workers() const { return busy_.load(); }
  // Seconds of job runs so far, the running ones included: the workers' utilisation over time.
  double busy_seconds() const;
  unsigned worker_count() const { return static_cast<unsigned>(workers_.size()); }
  bool accepting() const { return accepting_.load(); }
  // False from a failed store write until the next one succeeds (a full disk): /readyz says
  // so, and the job that could not be marked RUNNING waits in the queue meanwhile.
  bool store_writable() const { return !store_failing_.load(); }
  const JobManagerConfig& config() const { return config_; }

 private:
  struct Running {
    std::int64_t token = 0;
    std::atomic<bool> cancel_requested{false};
    std::atomic<bool> lease_lost{false};  // the store gave the job to another run: write nothing
    std::atomic<bool> finishing{false};   // its final write is under way (the lease ends with it)
    std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
  };
  double finished_busy_seconds_ = 0;  // under mutex_
  void worker_loop();
  void keeper_loop();
  void retention_loop();
  // Wakes idle workers when work is queued anywhere (the store's change feed).
  void queue_watch_loop();
  void run_job(ClaimedJob claimed);
  // One unit of a job run as units; merges the job when it was the last to commit.
  void run_unit(ClaimedJob claimed, std::chrono::steady_clock::duration claim_time);
  // The job's plan (built from its spec alone, so every replica builds the same), kept for the
  // next units of the job.
  std::shared_ptr<const scenario::UnitPlan> plan_for(const v1::Job& job);
  scenario::RunOutcome merge_job(const v1::Job& job, scenario::SampleSink& sink);
  // A campaign run as units that this process just ended FAILED or CANCELLED (cancel, a failed
  // unit, a unit's last lease expired) keeps its committed units' rows as its partial result.
  void keep_partial_units(const std::string& id);
  void reap();
  std::string new_job_id();
  void finish_channel(const std::string& id, const v1::Job& final_status);
  [[noreturn]] void throw_no_result(const std::string& id, const Caller& caller);
  // The job as it is now (live or stored), if the caller may see it.
  std::optional<v1::Job> find(const std::string& id, const Caller& caller);

  JobStore& store_;
  Metrics& metrics_;
  JobManagerConfig config_;

  mutable std::mutex mutex_;
  std::condition_variable queue_changed_;
  std::condition_variable running_changed_;
  std::condition_variable keeper_wake_;
  mutable std::condition_variable channel_added_;
  bool work_hint_ = false;  // under mutex_: a job was submitted or given back here
  bool keeper_stop_ = false;  // under mutex_: shutdown is done with the leases
  mutable std::atomic<std::size_t> last_queue_depth_{0};
  // The runs this manager holds.
  std::map<std::string, std::shared_ptr<JobChannel>> channels_;
  std::map<std::string, std::shared_ptr<Running>> running_;
  // Units running here, by their lease token.
  struct UnitRun {
    std::string job_id;
    int unit;
    std::shared_ptr<Running> running;
  };
  std::map<std::int64_t, UnitRun> unit_runs_;
  std::mutex plans_mutex_;
  std::map<std::string, std::shared_ptr<const scenario::UnitPlan>> plans_;  // a few recent jobs'
  // Final states the store refused (a full disk): what get/list report until a retry stores
  // them (before each next run); on disk the job stays RUNNING and a restart re-runs it.
  struct Unsaved {
    v1::Job job;
    std::int64_t token;
    std::shared_ptr<const v1::Result> result;  // a SUCCEEDED run's header (its samples are stored)
  };
  std::map<std::string, Unsaved> unsaved_;
  void store_unsaved();
  std::atomic<bool> store_failing_{false};
  void store_failed(const char* what, const std::string& id, const std::exception& e);
  // The job as callers see it: an unsaved final state over the stored one, its result formats.
  void present_locked(v1::Job& job) const;
  std::vector<std::thread> workers_;
  std::thread keeper_;
  std::thread queue_watch_;
  std::thread retention_;  // only with config_.retain_finished
  std::unique_ptr<TaskPool> tasks_;
  std::mt19937_64 id_random_;
  std::atomic<bool> accepting_{false};
  std::atomic<bool> stopping_{false};   // workers take no new jobs
  std::atomic<bool> aborting_{false};   // running jobs stop and go back to QUEUED
  std::atomic<unsigned> busy_{0};
};

}  // namespace orbitlab::server
