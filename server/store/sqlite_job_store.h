#pragma once
// SQLite implementation of JobStore: one database file in the data directory, WAL journal with
// synchronous=FULL so that every commit survives kill -9 and power loss. Jobs and results are
// stored as serialized protobuf messages (the API types are the schema) with the columns needed
// for filtering and ordering beside them; a result's samples are rows of result_chunks, each a
// serialized SampleBatch of consecutive samples keyed by the index of its first. One connection behind a mutex: the store is not the
// bottleneck of a simulation service, and SQLite serialises writers anyway.
// One process owns the file (an exclusive lock on `<file>.lock`; a second server on the same
// data directory is refused): leases left by an earlier process are therefore dead, and opening
// the store ends them, so a restart after kill -9 re-runs at once rather than after the expiry.

#include <filesystem>
#include <mutex>

#include "server/store/job_store.h"

struct sqlite3;

namespace orbitlab::server {

class SqliteJobStore final : public JobStore {
 public:
  // Opens or creates the database; throws StoreError with a clear reason when the file is not
  // a usable orbitlab store (corrupt, foreign schema, newer schema version, unwritable).
  explicit SqliteJobStore(const std::filesystem::path& database_file);
  ~SqliteJobStore() override;
  SqliteJobStore(const SqliteJobStore&) = delete;
  SqliteJobStore& operator=(const SqliteJobStore&) = delete;

  void insert_job(const v1::Job& job) override;
  void insert_job_as_units(const v1::Job& job, const std::vector<double>& unit_weights) override;
  std::optional<ClaimedJob> commit_unit(const ClaimedJob& unit, const std::string& output,
                                        const ClaimRules& merge_rules) override;
  void fail_unit(const ClaimedJob& unit, const std::string& reason) override;
  void release_unit(const ClaimedJob& unit) override;
  std::vector<std::string> unit_outputs(const std::string& id) override;
  std::vector<CommittedUnit> committed_units(const std::string& id, std::int64_t after, int max_count) override;
  std::optional<ClaimedJob> claim_job(const ClaimRules& rules) override;
  LeaseStatus renew_leases(const std::string& owner, const std::vector<std::int64_t>& tokens,
                           std::chrono::milliseconds lease) override;
  std::vector<ReapedJob> reap_expired(std::uint32_t max_attempts) override;
  std::optional<CancelRequest> request_cancel(const std::string& id, const std::string& reason) override;
  std::int64_t count_queued(const std::optional<std::string>& tenant) override;
  void update_run(const v1::Job& job, std::int64_t token) override;
  void append_samples(const std::string& id, std::int64_t token, std::int64_t first_index,
                      const std::vector<v1::Sample>& samples) override;
  void finish_run(const v1::Job& job, std::int64_t token, const v1::Result* result) override;
  bool keep_partial_result(const std::string& id, const v1::Result& result) override;
  std::vector<v1::Sample> read_samples(const std::string& id, std::int64_t from,
                                       std::int64_t max_count) override;
  std::int64_t count_samples(const std::string& id) override;
  std::optional<v1::Job> get_job(const std::string& id) override;
  std::optional<v1::Result> get_result(const std::string& id) override;
  std::optional<v1::Result> get_result_header(const std::string& id) override;
  JobPage list_jobs(const JobFilter& filter, int page_size, const std::string& page_token) override;
  DeleteOutcome delete_job(const std::string& id) override;
  std::vector<std::string> delete_finished_before(std::int64_t finished_before_unix_ms, int max_count) override;
  void reclaim_space() override;
  bool claim_periodic_task(const std::string& task, const std::string& owner,
                           std::chrono::milliseconds period) override;
  std::vector<v1::Job> jobs_in_state(v1::JobState state) override;
  std::map<v1::JobState, std::int64_t> count_by_state() override;
  void release_space() override;
  // Reads every page (PRAGMA quick_check): "ok", or the problems found, one a line. Takes time
  // in proportion to the store's size; start-up only checks the header and schema.
  std::string check_integrity();

 private:
  void exec(const char* sql);
  void upgrade_jobs_to_schema4();
  void add_unit_columns();
  void add_listing_columns();
  void delete_job_locked(const std::string& id);
  std::int64_t next_token_locked();
  void delete_units_locked(const std::string& id);
  void check_unit_lease_locked(const ClaimedJob& unit);
  void update_job_locked(const v1::Job& job);
  // Throws LeaseLost unless `token` is the job's unexpired lease.
  void check_lease_locked(const std::string& id, std::int64_t token);
  std::optional<v1::Result> get_result_header_locked(const std::string& id);
  std::vector<v1::Sample> read_samples_locked(const std::string& id, std::int64_t from,
                                              std::int64_t max_count);
  sqlite3* db_ = nullptr;
  int lock_fd_ = -1;
  std::mutex mutex_;
};

}  // namespace orbitlab::server
