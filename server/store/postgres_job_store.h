#pragma once
// PostgreSQL implementation of JobStore: the store that several replicas share (#15). Every
// piece of coordination is one PostgreSQL transaction — claims with FOR UPDATE SKIP LOCKED,
// leases with an expiry on the database's clock, fencing by token under a row lock on the
// lease — so no replica talks to another.
//
// Connections: a small pool per replica (`pool_size`, default workers + 4: one per worker for
// its run's writes, the rest for API reads, the heartbeat and the reaper). PostgreSQL's
// max_connections must cover replicas x pool_size plus its reserved slots; README "Running a
// cluster" has the arithmetic. The pool relies on no per-connection state: no prepared
// statements by name, no session advisory locks (migrations take a transaction-scoped one), no
// lock held across transactions — so a transaction-mode pooler (PgBouncer) may sit in between.
// Changes (#16): every write that matters to a waiter NOTIFYs `orbitlab_changes` with its key
// (job id, or "" for work queued); one more connection, outside the pool, LISTENs and wakes
// this replica's waiters (JobStore::wait_for_change). Through a transaction-mode pooler LISTEN
// hears nothing: waiters then fall back to their polls (idle workers --queue-poll-s, watchers
// 1 s), slower but correct, since the store stays the record.
//
// Schema: versioned migrations (postgres_migrations.cpp) applied at open under an advisory
// lock, each in its own transaction; a version also records the oldest server that can still
// use it, so replicas of two releases can run during a rolling upgrade.
// Samples: rows of result_chunks (bytea with STORAGE EXTERNAL — doubles do not compress, so the
// store does not try), read a bounded page at a time; one chunk is ~1024 samples, far from the
// 1 GB limit of a value.

#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "server/store/job_store.h"

namespace orbitlab::server {

// One step of the schema (postgres_job_store.cpp lists this release's). `readable_by`: the oldest
// schema version whose server still works on a database at this version.
struct SchemaMigration {
  int version;
  int readable_by;
  std::string description;
  std::string sql;
};

struct PostgresStoreOptions {
  // postgresql://USER@HOST:PORT/DB[?sslmode=...]: libpq's URI; a password comes from
  // `password` (read from --store-password-file) or libpq's own PGPASSFILE / ~/.pgpass.
  std::string url;
  std::string password;
  unsigned pool_size = 6;
  std::chrono::milliseconds connect_timeout{5000};
  // How long a caller waits for a free pooled connection before StoreUnavailable.
  std::chrono::milliseconds acquire_timeout{10000};
  // Steps after this release's own, as a later release would bring them (the rolling-upgrade
  // tests play the next release with these).
  std::vector<SchemaMigration> later_migrations;
  bool listen = true;  // LISTEN for other replicas' changes (one connection of its own)
};

class PostgresJobStore final : public JobStore {
 public:
  // Connects, migrates the schema (or checks that it is usable by this version) and keeps the
  // pool. Throws StoreUnavailable when the database cannot be reached, StoreError otherwise.
  explicit PostgresJobStore(PostgresStoreOptions options);
  ~PostgresJobStore() override;
  PostgresJobStore(const PostgresJobStore&) = delete;
  PostgresJobStore& operator=(const PostgresJobStore&) = delete;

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

  // Moving in from SQLite (--import-sqlite): stores `job` as it is (state, attempt, tenant),
  // its result header and the samples `next_samples(from)` gives page by page (an empty page
  // ends them), in one transaction. False, and nothing written, if the job id is already here:
  // an interrupted import is run again.
  bool import_job(const v1::Job& job, const std::optional<v1::Result>& header,
                  const std::function<std::vector<v1::Sample>(std::int64_t from)>& next_samples);
  // The schema version this store is at, and the newest this server knows.
  int schema_version();
  int known_schema_version() const;
  static int current_schema_version();
  // The connection string without any password, for logs.
  const std::string& display_url() const { return display_url_; }

 private:
  struct Connection;  // a pqxx::connection (libpqxx stays out of this header)
  class PooledConnection;
  PooledConnection acquire();
  void release(std::unique_ptr<Connection> connection, bool healthy);
  // Runs `work` in one transaction on a pooled connection, translating libpq failures.
  // A transaction PostgreSQL rolled back to break a deadlock runs again (a few times).
  template <typename Work>
  auto transact(const char* what, Work&& work);
  template <typename Work>
  auto transact_once(const char* what, Work& work);

  // Fills kind, name and finished_ms of jobs that a release before schema 3 inserted or finished.
  void fill_listing_columns();
  PostgresStoreOptions options_;
  std::vector<SchemaMigration> migrations_;  // this release's, then options_.later_migrations
  void note_changes(const std::set<std::string>& keys);
  // LISTENs on a connection of its own and notes what other replicas announce; reconnects.
  void listen_loop();
  std::thread listener_;
  std::mutex listener_mutex_;
  std::condition_variable listener_wake_;
  bool listener_stop_ = false;  // under listener_mutex_
  std::string connection_string_;
  std::string display_url_;
  std::mutex pool_mutex_;
  std::condition_variable pool_free_;
  std::vector<std::unique_ptr<Connection>> idle_;
  unsigned open_ = 0;  // connections made and not dropped, idle or in use
};

}  // namespace orbitlab::server
