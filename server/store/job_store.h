#pragma once
// JobStore: the durable record of every accepted job and every finished result, and the queue
// that workers (of one process, or of every replica sharing a PostgreSQL store) take jobs from.
// Promises: insert_job returns only after the job is on disk (a job is never acknowledged
// before it is durable); finish_run commits the final state and the result atomically (a reader
// sees either no result and a non-terminal state, or both). Thread-safe.
//
// The queue and leases (#15): claim_job marks the fairest queued job RUNNING and gives its
// claimer a lease — owner, a fencing token that grows with every claim, and an expiry on the
// store's clock, renewed by renew_leases. Every write of a run names its token and is refused
// (LeaseLost) once the lease is not the run's any more: expired, or taken over by a re-run.
// reap_expired puts the jobs of expired leases back in the queue (or fails them after their
// last attempt); that is how a dead or paused claimer's work moves to a live one.
// A run streams its samples here in chunks (append_samples) while it runs; the chunks become
// part of the result only when finish_run commits it, and a claim discards its predecessor's.
//
// Units (#16): a campaign planned into independent units (engine/scenario/units.h) is inserted
// with them (insert_job_as_units). Claims then hand out its units one by one, with leases and
// fencing as for jobs and in the same fair order (a unit is its tenant's work like a job); each
// unit's output is committed (commit_unit), its job's progress counting it; whoever commits the
// last unit is given the job itself to merge (a claim of it, as a job run), and its result is
// written as any run's. A unit whose lease runs out is run again alone, until max_attempts.
// Failures throw StoreError; the store never terminates the process.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "orbitlab/v1/orbitlab.pb.h"

namespace orbitlab::server {

class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A fenced write of a run whose lease has expired or passed to another run.
class LeaseLost : public StoreError {
 public:
  using StoreError::StoreError;
};

// The store cannot be reached (a database away, a broken connection): retry later. What was
// acknowledged before stays; nothing half-written remains.
class StoreUnavailable : public StoreError {
 public:
  using StoreError::StoreError;
};

struct JobPage {
  std::vector<v1::Job> jobs;
  std::string next_page_token;  // empty on the last page
};

// Which jobs a list shows: every field left empty matches all. Served from indexed columns of
// both stores (state, kind, name, tenant beside each job), never by reading the specs.
struct JobFilter {
  v1::JobState state = v1::JOB_STATE_UNSPECIFIED;
  std::string kind = {};         // JobKind's name, e.g. "orbit"
  std::string name_prefix = {};  // spec.name begins with it, byte for byte (case matters)
  std::optional<std::string> tenant = {};  // no tenant: every tenant's
};

// What delete_job did.
enum class DeleteOutcome { kDeleted, kNotFound, kNotFinished };

struct ClaimRules {
  std::string owner;                  // who claims: a replica's name, unique while it lives
  std::chrono::milliseconds lease{30000};
  unsigned max_running_per_tenant = 0;  // over every claimer of the store; 0: no limit
};

// A job as its claim marked it (RUNNING, attempt + 1, started now) and the run's token; or
// one unit of a job run as units (unit >= 0), with the job as it is.
struct ClaimedJob {
  v1::Job job;
  std::int64_t token = 0;
  int unit = -1;                   // -1: the job itself
  std::uint32_t unit_attempt = 0;  // the unit's run, counting this one
  bool merge = false;              // the job itself, whose units are all in: merge them
};

// Leases named by their fencing tokens (unique across the store).
struct LeaseStatus {
  std::vector<std::int64_t> held;              // still the run's own, unexpired (renewed if asked)
  std::vector<std::int64_t> cancel_requested;  // held, and someone asked to cancel their job
};

struct CommittedUnit {
  std::int64_t ordinal = 0;  // 1 for the job's first unit to commit, 2 for the next, ...
  int unit = 0;
  std::string output;
};

struct CancelRequest {
  v1::Job job;  // as it is after the request
  enum class Outcome { kCancelled, kFlagged, kAlreadyFinished } outcome;
};

struct ReapedJob {
  std::string id;
  v1::JobState state;  // QUEUED again (the job or its unit), or the job FAILED after the last attempt
  std::uint32_t attempt;
  int unit = -1;  // the unit reaped, -1 for the job itself
};

class JobStore {
 public:
  virtual ~JobStore() = default;
  virtual void insert_job(const v1::Job& job) = 0;
  // A QUEUED job run as units, one per weight (its share of the work, for progress), all in
  // one commit.
  virtual void insert_job_as_units(const v1::Job& job, const std::vector<double>& unit_weights) = 0;

  // --- the queue ---
  // The next job to run, fairly between tenants: the tenant with the fewest running jobs
  // first, among equals the one served longest ago, within a tenant the oldest job. A tenant
  // at max_running_per_tenant is passed over. nullopt when nothing may start.
  virtual std::optional<ClaimedJob> claim_job(const ClaimRules& rules) = 0;
  // Extends the unexpired leases of `owner` among `tokens` (the runs it is carrying out) to
  // `lease` from now (zero: extends nothing, only reports); says which it still holds and which
  // of those were asked to cancel (a cancel sent to another replica reaches the run this way).
  // Only named runs are renewed: a lease the owner lost track of (a claim whose commit reply
  // never arrived) expires and is reaped, instead of being kept alive with nobody running it.
  virtual LeaseStatus renew_leases(const std::string& owner, const std::vector<std::int64_t>& tokens,
                                   std::chrono::milliseconds lease) = 0;
  // Jobs whose lease expired (or RUNNING jobs with no lease at all): QUEUED again, or FAILED
  // once they ran max_attempts times. Safe to call from every claimer at any time.
  virtual std::vector<ReapedJob> reap_expired(std::uint32_t max_attempts) = 0;
  // A queued job is CANCELLED at once; a running one is flagged for its runner, which ends it;
  // a finished one is left as it is. nullopt: no such job.
  virtual std::optional<CancelRequest> request_cancel(const std::string& id, const std::string& reason) = 0;
  virtual std::int64_t count_queued(const std::optional<std::string>& tenant) = 0;

  // --- units of a job, fenced by the unit's token ---
  // Stores the unit's output and ends its lease; the job's progress and units_done count it.
  // When it was the job's last unit, returns the job claimed for its merge under merge_rules
  // (owner, lease). LeaseLost if the lease is not the unit's any more (expired, re-run, or the
  // job ended: cancelled, failed).
  virtual std::optional<ClaimedJob> commit_unit(const ClaimedJob& unit, const std::string& output,
                                                const ClaimRules& merge_rules) = 0;
  // The unit's run failed (not its runner): the job ends FAILED with `reason`.
  virtual void fail_unit(const ClaimedJob& unit, const std::string& reason) = 0;
  // Gives the unit back to the queue (its runner shuts down), this attempt not counted.
  virtual void release_unit(const ClaimedJob& unit) = 0;
  // Every committed unit's output, by unit index.
  virtual std::vector<std::string> unit_outputs(const std::string& id) = 0;
  // Units committed after the `after`-th commit of the job (commits are numbered 1, 2, ... in the
  // order they happened), at most max_count, in commit order: what a live view shows next.
  virtual std::vector<CommittedUnit> committed_units(const std::string& id, std::int64_t after, int max_count) = 0;

  // --- writes of a run, fenced by its token ---
  // Progress (and any other field of a RUNNING job).
  virtual void update_run(const v1::Job& job, std::int64_t token) = 0;
  // Samples first_index, first_index + 1, ... of the run.
  virtual void append_samples(const std::string& id, std::int64_t token, std::int64_t first_index,
                              const std::vector<v1::Sample>& samples) = 0;
  // Ends the run and its lease. With a `result` (summary and columns; a SUCCEEDED job's, or the
  // partial one of a FAILED or CANCELLED run) it is stored with the appended chunks as its
  // samples. Without (QUEUED to run again later, or nothing to keep): the run's samples are
  // discarded. A final state also discards the job's units.
  virtual void finish_run(const v1::Job& job, std::int64_t token, const v1::Result* result) = 0;
  // A FAILED or CANCELLED job without a result gets `result` (its samples inline) as its partial
  // one: how a campaign run as units keeps its committed units' rows once it has ended, written
  // by whichever replica ended it. False, and nothing written, if it has a result or is not in
  // one of those states.
  virtual bool keep_partial_result(const std::string& id, const v1::Result& result) = 0;

  // --- reads ---
  // Up to max_count appended samples from index `from` on (fewer at the end, none past it).
  virtual std::vector<v1::Sample> read_samples(const std::string& id, std::int64_t from,
                                               std::int64_t max_count) = 0;
  // How many appended samples the job's current run has (without reading them).
  virtual std::int64_t count_samples(const std::string& id) = 0;
  virtual std::optional<v1::Job> get_job(const std::string& id) = 0;
  // The complete result (summary, columns, every sample) of a SUCCEEDED job.
  virtual std::optional<v1::Result> get_result(const std::string& id) = 0;
  // The same without the appended samples (those are read with read_samples).
  virtual std::optional<v1::Result> get_result_header(const std::string& id) = 0;
  // Newest first, the jobs `filter` matches. page_token comes from a previous page of the same filter.
  virtual JobPage list_jobs(const JobFilter& filter, int page_size, const std::string& page_token) = 0;
  // Oldest first.
  virtual std::vector<v1::Job> jobs_in_state(v1::JobState state) = 0;
  virtual std::map<v1::JobState, std::int64_t> count_by_state() = 0;
  // --- deletion and retention (#19) ---
  // Removes a finished job (SUCCEEDED, FAILED, CANCELLED) with its result, samples and units'
  // outputs; a queued or running one is left alone (kNotFinished).
  virtual DeleteOutcome delete_job(const std::string& id) = 0;
  // Deletes up to max_count finished jobs that finished before `finished_before_unix_ms` (the
  // servers' clocks, as in Job.finished_unix_ms), earliest first; returns their ids.
  virtual std::vector<std::string> delete_finished_before(std::int64_t finished_before_unix_ms, int max_count) = 0;
  // Gives the space of deleted rows back to the file system (SQLite: incremental vacuum and a
  // checkpoint; PostgreSQL: VACUUM, which truncates empty pages at a table's end). Throws StoreError.
  virtual void reclaim_space() = 0;
  // A task that one claimer of the store at a time runs once per `period` (retention): true when
  // `owner` may run it now, which holds the others off for `period` on the store's clock.
  virtual bool claim_periodic_task(const std::string& task, const std::string& owner,
                                   std::chrono::milliseconds period) = 0;

  // After a failed write (a full disk): gives back what space it can (e.g. a write-ahead log)
  // so that the next small write may succeed. Best effort, never throws.
  virtual void release_space() {}

  // --- changes, to wake waiters (#16) ---
  // A version per key — a job's id, or kQueue for "work was queued" — that grows whenever this
  // store commits a change to it or (PostgreSQL) hears of one from another replica (NOTIFY).
  // Waiters then look in the store, which stays the record: a missed change costs only the
  // waiter's own time-out.
  static constexpr const char* kQueue = "";
  virtual std::uint64_t change_version(const std::string& key) const;
  // Returns the key's version once it differs from `seen`, or after `timeout`.
  virtual std::uint64_t wait_for_change(const std::string& key, std::uint64_t seen, std::chrono::milliseconds timeout);
  // Marks a change known here (the store's own writes; a run that starts in this process).
  void note_change(const std::string& key);

 private:
  std::uint64_t version_locked(const std::string& key) const;
  mutable std::mutex change_mutex_;
  std::condition_variable change_cv_;
  std::map<std::string, std::uint64_t> change_versions_;  // bounded: cleared past a size
  std::uint64_t change_epoch_ = 0;                         // counts the clearings
};

// Shared by the implementations, so that both stores decide alike.
namespace store_rules {
// Milliseconds since the Unix epoch, by this process's clock.
std::int64_t now_ms();
// A record's bytes; StoreError if it cannot be serialized.
std::string serialize(const google::protobuf::Message& message);
// SUCCEEDED, FAILED or CANCELLED: nothing will run it again.
bool is_finished(v1::JobState state);
// A job's finished_ms column, what retention compares: its end, 0 while it is not finished.
std::int64_t finished_ms_column(const v1::Job& job);
// The byte string just above every name that begins with `prefix` (prefix + U+10FFFF, the largest
// code point): names in [prefix, upper] are those beginning with it, except the ones continuing
// with U+10FFFF itself. A range both stores' indexes serve (bytewise: SQLite BINARY, PostgreSQL "C").
std::string name_prefix_upper_bound(const std::string& prefix);
// Finished jobs deleted per transaction by a retention sweep.
constexpr int kRetentionBatch = 100;
// A list page token (the sequence number to list below): INT64_MAX for none; invalid_argument
// for anything this server did not issue.
std::int64_t parse_page_token(const std::string& token);
// The job as a claim marks it: RUNNING, one more attempt, started now. A claim of a job run as
// units (its first unit's, or its merge's) keeps the time it started and its progress.
void mark_claimed(v1::Job& job, std::int64_t now_unix_ms);
// A committed unit's job: units_done + 1, progress by committed weight (the last share is the
// merge's, as in scenario::run_units).
void mark_unit_committed(v1::Job& job, double weight_done, double weight_total);
// The job of a unit that failed, or was interrupted `attempt` times.
void mark_unit_failed(v1::Job& job, const std::string& reason, std::int64_t now_unix_ms);
std::string unit_interrupted_reason(int unit, std::uint32_t attempt);
// How long a finished job's unit outputs stay readable (committed_units): a watcher woken by
// the last commit may look only after the merge has ended the job, and must still find it.
// Reaps remove them after.
constexpr std::chrono::milliseconds kUnitOutputsKept{60000};
// The job as a reap leaves it: CANCELLED if a cancel was asked, FAILED after its last attempt,
// else QUEUED to run again.
void mark_reaped(v1::Job& job, bool cancel_requested, std::uint32_t max_attempts, std::int64_t now_unix_ms);
// A chunk of samples as stored: a serialized SampleBatch of samples [first, first + count).
std::string encode_chunk(const v1::Sample* first, std::size_t count);
// Samples per stored chunk when a store writes samples it was handed whole (imports, partials).
constexpr std::size_t kChunkSamples = 1024;
// Reading: appends the samples of stored chunk `bytes` (its first sample's index `first`) from
// index `next` on, up to `end` (exclusive), advancing `next`. False when the chunk begins past
// `next` (a gap: what follows is not contiguous with what was asked). `id` names the job in errors.
bool continue_from_chunk(const std::string& bytes, std::int64_t first, std::int64_t end, std::int64_t& next,
                         std::vector<v1::Sample>& out, const std::string& id);
}  // namespace store_rules

}  // namespace orbitlab::server
