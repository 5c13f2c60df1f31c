#include "server/store/sqlite_job_store.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "server/store/schema_migration.h"

namespace orbitlab::server {

namespace {

using store_rules::now_ms;
using store_rules::serialize;

// 1: jobs and whole results; 2: + result_chunks (samples streamed while a job runs); 3: + the
// jobs' tenant; 4: inspection specs in the per-mode layout (schema_migration.h); 5: the queue
// in the store — leases, fencing tokens, cancel requests, tenants' turns (#15). Older stores
// are upgraded in place, in one transaction: version-1 results hold their samples inline.
constexpr int kSchemaVersion = 5;

// RAII prepared statement with typed binds; every failure becomes a StoreError.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) != SQLITE_OK) fail("prepare");
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int index, const std::string& text) {
    check(sqlite3_bind_text(stmt_, index, text.data(), static_cast<int>(text.size()),
                            SQLITE_TRANSIENT));
    return *this;
  }
  Statement& bind_blob(int index, const std::string& bytes) {
    check(sqlite3_bind_blob(stmt_, index, bytes.data(), static_cast<int>(bytes.size()),
                            SQLITE_TRANSIENT));
    return *this;
  }
  Statement& bind(int index, std::int64_t value) {
    check(sqlite3_bind_int64(stmt_, index, value));
    return *this;
  }
  // True while a row is available.
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fail("step");
  }
  void run() {
    while (step()) {
    }
  }
  std::int64_t column_int(int i) { return sqlite3_column_int64(stmt_, i); }
  std::string column_blob(int i) {
    const void* data = sqlite3_column_blob(stmt_, i);
    const int size = sqlite3_column_bytes(stmt_, i);
    return data ? std::string(static_cast<const char*>(data), size) : std::string();
  }

 private:
  void check(int rc) {
    if (rc != SQLITE_OK) fail("bind");
  }
  [[noreturn]] void fail(const char* what) {
    throw StoreError(std::string("job store ") + what + " failed: " + sqlite3_errmsg(db_));
  }
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

v1::Job parse_job(const std::string& bytes) {
  v1::Job job;
  if (!job.ParseFromString(bytes)) throw StoreError("job store holds an unreadable job record");
  return job;
}

// Every statement of one logical change runs inside one transaction; an exception rolls back.
class Transaction {
 public:
  explicit Transaction(sqlite3* db) : db_(db) { exec("BEGIN IMMEDIATE"); }
  ~Transaction() {
    if (!committed_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  void commit() {
    exec("COMMIT");
    committed_ = true;
  }

 private:
  void exec(const char* sql) {
    char* error = nullptr;
    if (sqlite3_exec(db_, sql, nullptr, nullptr, &error) != SQLITE_OK) {
      std::string message = error ? error : "unknown error";
      sqlite3_free(error);
      throw StoreError(std::string("job store: ") + sql + " failed: " + message);
    }
  }
  sqlite3* db_;
  bool committed_ = false;
};

}  // namespace

SqliteJobStore::SqliteJobStore(const std::filesystem::path& file) {
  const std::string lock_path = file.string() + ".lock";
  lock_fd_ = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) {
    throw StoreError("cannot open " + lock_path + ": " + std::strerror(errno));
  }
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw StoreError("job store " + file.string() +
                     " is in use by another orbitlab process (one server per data directory; "
                     "replicas share a PostgreSQL store)");
  }
  if (sqlite3_open_v2(file.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) !=
      SQLITE_OK) {
    const std::string reason = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    ::close(lock_fd_);
    throw StoreError("cannot open job store " + file.string() + ": " + reason);
  }
  try {
    sqlite3_busy_timeout(db_, 5000);
    // Checks the file is a database at all before changing anything: the header and the schema,
    // a bounded read. A whole-file check (PRAGMA quick_check) grew with the store (9.6 s cold for
    // 1.5 GB, #14 item 10); it is on demand: orbitlab-server --check-store, check_integrity().
    exec("SELECT count(*) FROM sqlite_master");
    exec("PRAGMA journal_mode=WAL");
    exec("PRAGMA synchronous=FULL");
    exec("PRAGMA foreign_keys=ON");
    exec(
        "CREATE TABLE IF NOT EXISTS meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);"
        "CREATE TABLE IF NOT EXISTS jobs(seq INTEGER PRIMARY KEY AUTOINCREMENT,"
        " id TEXT UNIQUE NOT NULL, state INTEGER NOT NULL, job BLOB NOT NULL,"
        " tenant TEXT NOT NULL DEFAULT '');"
        "CREATE INDEX IF NOT EXISTS jobs_by_state ON jobs(state, seq);"
        "CREATE TABLE IF NOT EXISTS results(job_id TEXT PRIMARY KEY REFERENCES jobs(id),"
        " result BLOB NOT NULL);"
        "CREATE TABLE IF NOT EXISTS result_chunks(job_id TEXT NOT NULL REFERENCES jobs(id),"
        " first_index INTEGER NOT NULL, count INTEGER NOT NULL, samples BLOB NOT NULL,"
        " PRIMARY KEY(job_id, first_index));"
        "CREATE TABLE IF NOT EXISTS leases(job_id TEXT PRIMARY KEY REFERENCES jobs(id),"
        " owner TEXT NOT NULL, token INTEGER NOT NULL, expires_ms INTEGER NOT NULL);"
        "CREATE TABLE IF NOT EXISTS tenants(tenant TEXT PRIMARY KEY,"
        " last_claim INTEGER NOT NULL DEFAULT 0);");
    const bool lacks_run_token = [&] {
      Statement columns(db_, "SELECT count(*) FROM pragma_table_info('jobs') WHERE name = 'run_token'");
      return columns.step() && columns.column_int(0) == 0;
    }();
    Statement version(db_, "SELECT value FROM meta WHERE key = 'schema_version'");
    if (version.step()) {
      const std::string stored = version.column_blob(0);
      if (stored == "1" || stored == "2" || stored == "3" || stored == "4") {
        Transaction tx(db_);
        // 1 -> 2 added result_chunks (created above); 2 -> 3 the jobs' tenant, which jobs
        // stored before tokens existed do not have: they are the anonymous tenant's.
        if (stored == "1" || stored == "2") exec("ALTER TABLE jobs ADD COLUMN tenant TEXT NOT NULL DEFAULT ''");
        if (stored != "4") upgrade_jobs_to_schema4();
        // 4 -> 5: the run's token and a cancel request beside each job; RUNNING jobs of an
        // older store have no lease and are re-queued by the first reap.
        if (lacks_run_token) {
          exec("ALTER TABLE jobs ADD COLUMN run_token INTEGER NOT NULL DEFAULT 0");
          exec("ALTER TABLE jobs ADD COLUMN cancel_requested INTEGER NOT NULL DEFAULT 0");
        }
        Statement(db_, "UPDATE meta SET value = ? WHERE key = 'schema_version'")
            .bind(1, std::to_string(kSchemaVersion))
            .run();
        tx.commit();
      } else if (stored != std::to_string(kSchemaVersion)) {
        throw StoreError("job store " + file.string() + " has schema version " + stored +
                         ", this server understands 1 to " + std::to_string(kSchemaVersion));
      }
    } else {
      if (lacks_run_token) {
        exec("ALTER TABLE jobs ADD COLUMN run_token INTEGER NOT NULL DEFAULT 0");
        exec("ALTER TABLE jobs ADD COLUMN cancel_requested INTEGER NOT NULL DEFAULT 0");
      }
      Statement(db_, "INSERT INTO meta(key, value) VALUES('schema_version', ?)")
          .bind(1, std::to_string(kSchemaVersion))
          .run();
    }
    exec("CREATE INDEX IF NOT EXISTS jobs_by_tenant ON jobs(tenant, seq)");
    exec("CREATE INDEX IF NOT EXISTS jobs_by_tenant_state ON jobs(tenant, state)");
    // Held by the exclusive lock above, the file is this process's: a lease in it belongs to a
    // process that has ended, and its jobs are free to be reaped now.
    exec("UPDATE leases SET expires_ms = 0");
  } catch (const StoreError& e) {
    sqlite3_close(db_);
    db_ = nullptr;
    ::close(lock_fd_);
    throw StoreError("job store " + file.string() + " is not usable: " + e.what());
  }
}

// 3 -> 4: every job re-encoded (results did not change shape). Runs inside the caller's
// transaction, so a crash midway leaves the store at schema 3, to be migrated again.
void SqliteJobStore::upgrade_jobs_to_schema4() {
  std::vector<std::pair<std::string, std::string>> changed;
  {
    Statement jobs(db_, "SELECT id, job FROM jobs");
    while (jobs.step()) {
      const std::string bytes = jobs.column_blob(1);
      std::string upgraded = upgrade_job_to_schema4(bytes);
      if (upgraded != bytes) changed.emplace_back(jobs.column_blob(0), std::move(upgraded));
    }
  }
  for (const auto& [id, bytes] : changed) {
    Statement(db_, "UPDATE jobs SET job = ? WHERE id = ?").bind_blob(1, bytes).bind(2, id).run();
  }
}

std::string SqliteJobStore::check_integrity() {
  std::lock_guard lock(mutex_);
  std::string problems;
  try {
    Statement check(db_, "PRAGMA quick_check");
    while (check.step()) {
      const std::string line = check.column_blob(0);
      if (line == "ok") continue;
      if (!problems.empty()) problems += '\n';
      problems += line;
    }
  } catch (const StoreError& e) {  // a page too damaged to walk
    problems += (problems.empty() ? "" : "\n") + std::string(e.what());
  }
  return problems.empty() ? "ok" : problems;
}

SqliteJobStore::~SqliteJobStore() {
  if (db_) sqlite3_close(db_);
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

void SqliteJobStore::exec(const char* sql) {
  char* error = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &error) != SQLITE_OK) {
    std::string message = error ? error : sqlite3_errmsg(db_);
    sqlite3_free(error);
    throw StoreError(message);
  }
}

void SqliteJobStore::insert_job(const v1::Job& job) {
  std::lock_guard lock(mutex_);
  Statement(db_, "INSERT INTO jobs(id, state, job, tenant) VALUES(?, ?, ?, ?)")
      .bind(1, job.id())
      .bind(2, static_cast<std::int64_t>(job.state()))
      .bind_blob(3, serialize(job))
      .bind(4, job.tenant())
      .run();
}

void SqliteJobStore::update_job_locked(const v1::Job& job) {
  Statement stmt(db_, "UPDATE jobs SET state = ?, job = ? WHERE id = ?");
  stmt.bind(1, static_cast<std::int64_t>(job.state())).bind_blob(2, serialize(job)).bind(3, job.id());
  stmt.run();
  if (sqlite3_changes(db_) != 1) throw StoreError("job store has no job " + job.id());
}

void SqliteJobStore::check_lease_locked(const std::string& id, std::int64_t token) {
  Statement lease(db_, "SELECT 1 FROM leases WHERE job_id = ?1 AND token = ?2 AND expires_ms > ?3");
  lease.bind(1, id).bind(2, token).bind(3, now_ms());
  if (!lease.step()) {
    throw LeaseLost("the lease of job " + id + " (token " + std::to_string(token) +
                    ") has expired or passed to another run");
  }
}

std::optional<ClaimedJob> SqliteJobStore::claim_job(const ClaimRules& rules) {
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  // S(j) = the tenant's running jobs; fewest first, then the tenant served longest ago.
  Statement next(db_,
                 "SELECT j.id, j.job, j.tenant FROM jobs j LEFT JOIN tenants t ON t.tenant = j.tenant"
                 " WHERE j.state = 1 AND (?1 = 0 OR (SELECT count(*) FROM jobs r"
                 "   WHERE r.tenant = j.tenant AND r.state = 2) < ?1)"
                 " ORDER BY (SELECT count(*) FROM jobs r WHERE r.tenant = j.tenant AND r.state = 2),"
                 "   coalesce(t.last_claim, 0), j.seq LIMIT 1");
  next.bind(1, static_cast<std::int64_t>(rules.max_running_per_tenant));
  if (!next.step()) return std::nullopt;
  ClaimedJob claimed{parse_job(next.column_blob(1)), 0};
  const std::string tenant = next.column_blob(2);
  {
    Statement counter(db_,
                      "INSERT INTO meta(key, value) VALUES('last_token', '1') ON CONFLICT(key)"
                      " DO UPDATE SET value = CAST(value AS INTEGER) + 1 RETURNING CAST(value AS INTEGER)");
    if (!counter.step()) throw StoreError("job store: no fencing token");
    claimed.token = counter.column_int(0);
  }
  v1::Job& job = claimed.job;
  store_rules::mark_claimed(job, now_ms());
  Statement(db_, "UPDATE jobs SET state = 2, job = ?1, run_token = ?2, cancel_requested = 0 WHERE id = ?3")
      .bind_blob(1, serialize(job))
      .bind(2, claimed.token)
      .bind(3, job.id())
      .run();
  Statement(db_, "INSERT OR REPLACE INTO leases(job_id, owner, token, expires_ms) VALUES(?1, ?2, ?3, ?4)")
      .bind(1, job.id())
      .bind(2, rules.owner)
      .bind(3, claimed.token)
      .bind(4, now_ms() + rules.lease.count())
      .run();
  Statement(db_, "INSERT INTO tenants(tenant, last_claim) VALUES(?1, ?2) ON CONFLICT(tenant)"
                 " DO UPDATE SET last_claim = excluded.last_claim")
      .bind(1, tenant)
      .bind(2, claimed.token)
      .run();
  // An interrupted earlier attempt's samples.
  Statement(db_, "DELETE FROM result_chunks WHERE job_id = ?1").bind(1, job.id()).run();
  tx.commit();
  return claimed;
}

LeaseStatus SqliteJobStore::renew_leases(const std::string& owner, const std::vector<std::int64_t>& tokens,
                                         std::chrono::milliseconds lease) {
  std::lock_guard lock(mutex_);
  const std::int64_t now = now_ms();
  LeaseStatus status;
  Transaction tx(db_);
  for (const std::int64_t token : tokens) {
    if (lease.count() > 0) {
      Statement(db_, "UPDATE leases SET expires_ms = ?1 WHERE owner = ?2 AND token = ?3 AND expires_ms > ?4")
          .bind(1, now + lease.count())
          .bind(2, owner)
          .bind(3, token)
          .bind(4, now)
          .run();
    }
    Statement held(db_,
                   "SELECT j.cancel_requested FROM leases l JOIN jobs j ON j.id = l.job_id"
                   " WHERE l.owner = ?1 AND l.token = ?2 AND l.expires_ms > ?3 AND j.run_token = l.token");
    held.bind(1, owner).bind(2, token).bind(3, now);
    if (held.step()) {
      status.held.push_back(token);
      if (held.column_int(0) != 0) status.cancel_requested.push_back(token);
    }
  }
  tx.commit();
  std::sort(status.held.begin(), status.held.end());
  std::sort(status.cancel_requested.begin(), status.cancel_requested.end());
  return status;
}

std::vector<ReapedJob> SqliteJobStore::reap_expired(std::uint32_t max_attempts) {
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  std::vector<std::pair<v1::Job, bool>> found;  // job, cancel requested
  {
    Statement expired(db_,
                      "SELECT j.job, j.cancel_requested FROM jobs j LEFT JOIN leases l"
                      " ON l.job_id = j.id AND l.token = j.run_token"
                      " WHERE j.state = 2 AND (l.job_id IS NULL OR l.expires_ms <= ?1) ORDER BY j.seq");
    expired.bind(1, now_ms());
    while (expired.step()) found.emplace_back(parse_job(expired.column_blob(0)), expired.column_int(1) != 0);
  }
  std::vector<ReapedJob> reaped;
  for (auto& [job, cancel] : found) {
    store_rules::mark_reaped(job, cancel, max_attempts, now_ms());
    Statement(db_, "UPDATE jobs SET state = ?1, job = ?2, run_token = 0, cancel_requested = 0 WHERE id = ?3")
        .bind(1, static_cast<std::int64_t>(job.state()))
        .bind_blob(2, serialize(job))
        .bind(3, job.id())
        .run();
    Statement(db_, "DELETE FROM leases WHERE job_id = ?1").bind(1, job.id()).run();
    Statement(db_, "DELETE FROM result_chunks WHERE job_id = ?1").bind(1, job.id()).run();
    reaped.push_back({job.id(), job.state(), job.attempt()});
  }
  tx.commit();
  return reaped;
}

std::optional<CancelRequest> SqliteJobStore::request_cancel(const std::string& id, const std::string& reason) {
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  Statement stmt(db_, "SELECT job FROM jobs WHERE id = ?1");
  stmt.bind(1, id);
  if (!stmt.step()) return std::nullopt;
  CancelRequest request{parse_job(stmt.column_blob(0)), CancelRequest::Outcome::kAlreadyFinished};
  v1::Job& job = request.job;
  if (job.state() == v1::JOB_STATE_QUEUED) {
    job.set_state(v1::JOB_STATE_CANCELLED);
    job.set_error(reason);
    job.set_finished_unix_ms(now_ms());
    update_job_locked(job);
    request.outcome = CancelRequest::Outcome::kCancelled;
  } else if (job.state() == v1::JOB_STATE_RUNNING) {
    Statement(db_, "UPDATE jobs SET cancel_requested = 1 WHERE id = ?1").bind(1, id).run();
    request.outcome = CancelRequest::Outcome::kFlagged;
  }
  tx.commit();
  return request;
}

std::int64_t SqliteJobStore::count_queued(const std::optional<std::string>& tenant) {
  std::lock_guard lock(mutex_);
  Statement stmt(db_, tenant ? "SELECT count(*) FROM jobs WHERE state = 1 AND tenant = ?1"
                             : "SELECT count(*) FROM jobs WHERE state = 1");
  if (tenant) stmt.bind(1, *tenant);
  return stmt.step() ? stmt.column_int(0) : 0;
}

void SqliteJobStore::update_run(const v1::Job& job, std::int64_t token) {
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  check_lease_locked(job.id(), token);
  update_job_locked(job);
  tx.commit();
}

void SqliteJobStore::finish_run(const v1::Job& job, std::int64_t token, const v1::Result* result) {
  const std::string result_bytes = result ? serialize(*result) : std::string();
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  check_lease_locked(job.id(), token);
  if (result) {
    Statement(db_, "INSERT OR REPLACE INTO results(job_id, result) VALUES(?, ?)")
        .bind(1, job.id())
        .bind_blob(2, result_bytes)
        .run();
  } else {
    Statement(db_, "DELETE FROM result_chunks WHERE job_id = ?1").bind(1, job.id()).run();
  }
  update_job_locked(job);
  Statement(db_, "UPDATE jobs SET run_token = 0, cancel_requested = 0 WHERE id = ?1").bind(1, job.id()).run();
  Statement(db_, "DELETE FROM leases WHERE job_id = ?1").bind(1, job.id()).run();
  tx.commit();
}

std::optional<v1::Job> SqliteJobStore::get_job(const std::string& id) {
  std::lock_guard lock(mutex_);
  Statement stmt(db_, "SELECT job FROM jobs WHERE id = ?");
  stmt.bind(1, id);
  if (!stmt.step()) return std::nullopt;
  return parse_job(stmt.column_blob(0));
}

void SqliteJobStore::append_samples(const std::string& id, std::int64_t token, std::int64_t first_index,
                                    const std::vector<v1::Sample>& samples) {
  if (samples.empty()) return;
  const std::string bytes = store_rules::encode_chunk(samples.data(), samples.size());
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  check_lease_locked(id, token);
  Statement(db_, "INSERT INTO result_chunks(job_id, first_index, count, samples) VALUES(?, ?, ?, ?)")
      .bind(1, id)
      .bind(2, first_index)
      .bind(3, static_cast<std::int64_t>(samples.size()))
      .bind_blob(4, bytes)
      .run();
  tx.commit();
}

void SqliteJobStore::release_space() {
  std::lock_guard lock(mutex_);
  // Copies the log into the database file and truncates it: the log is what grows on every
  // write, and a full disk leaves it at its largest.
  sqlite3_exec(db_, "PRAGMA wal_checkpoint(TRUNCATE)", nullptr, nullptr, nullptr);
}

std::vector<v1::Sample> SqliteJobStore::read_samples_locked(const std::string& id, std::int64_t from,
                                                            std::int64_t max_count) {
  std::vector<v1::Sample> out;
  if (max_count <= 0) return out;
  Statement stmt(db_,
                 "SELECT first_index, samples FROM result_chunks WHERE job_id = ?1 AND "
                 "first_index + count > ?2 AND first_index < ?2 + ?3 ORDER BY first_index");
  stmt.bind(1, id).bind(2, from).bind(3, max_count);
  std::int64_t next = from;
  while (stmt.step() &&
         store_rules::continue_from_chunk(stmt.column_blob(1), stmt.column_int(0), from + max_count, next, out, id)) {
  }
  return out;
}

std::int64_t SqliteJobStore::count_samples(const std::string& id) {
  std::lock_guard lock(mutex_);
  Statement stmt(db_, "SELECT coalesce(sum(count), 0) FROM result_chunks WHERE job_id = ?1");
  stmt.bind(1, id);
  return stmt.step() ? stmt.column_int(0) : 0;
}

std::vector<v1::Sample> SqliteJobStore::read_samples(const std::string& id, std::int64_t from,
                                                     std::int64_t max_count) {
  std::lock_guard lock(mutex_);
  return read_samples_locked(id, from, max_count);
}

std::optional<v1::Result> SqliteJobStore::get_result_header_locked(const std::string& id) {
  Statement stmt(db_, "SELECT result FROM results WHERE job_id = ?");
  stmt.bind(1, id);
  if (!stmt.step()) return std::nullopt;
  v1::Result result;
  if (!result.ParseFromString(stmt.column_blob(0))) {
    throw StoreError("job store holds an unreadable result for " + id);
  }
  return result;
}

std::optional<v1::Result> SqliteJobStore::get_result_header(const std::string& id) {
  std::lock_guard lock(mutex_);
  return get_result_header_locked(id);
}

std::optional<v1::Result> SqliteJobStore::get_result(const std::string& id) {
  std::lock_guard lock(mutex_);
  std::optional<v1::Result> result = get_result_header_locked(id);
  if (!result) return result;
  // Chunked samples come first; samples stored inline (schema 1, or a caller's own) follow.
  std::vector<v1::Sample> chunked = read_samples_locked(id, 0, INT64_MAX / 2);
  if (!chunked.empty()) {
    google::protobuf::RepeatedPtrField<v1::Sample> inline_samples;
    inline_samples.Swap(result->mutable_samples());
    for (auto& s : chunked) *result->add_samples() = std::move(s);
    for (auto& s : inline_samples) *result->add_samples() = std::move(s);
  }
  return result;
}

JobPage SqliteJobStore::list_jobs(v1::JobState state, int page_size, const std::string& page_token,
                                  const std::optional<std::string>& tenant) {
  const std::int64_t before = store_rules::parse_page_token(page_token);
  std::lock_guard lock(mutex_);
  const bool all = state == v1::JOB_STATE_UNSPECIFIED;
  std::string sql = "SELECT seq, job FROM jobs WHERE seq < ?1";
  if (!all) sql += " AND state = ?3";
  if (tenant) sql += " AND tenant = ?4";
  sql += " ORDER BY seq DESC LIMIT ?2";
  Statement stmt(db_, sql.c_str());
  stmt.bind(1, before).bind(2, static_cast<std::int64_t>(page_size) + 1);
  if (!all) stmt.bind(3, static_cast<std::int64_t>(state));
  if (tenant) stmt.bind(4, *tenant);
  JobPage page;
  std::int64_t last_seq = 0;
  while (stmt.step()) {
    if (static_cast<int>(page.jobs.size()) == page_size) {
      page.next_page_token = std::to_string(last_seq);
      break;
    }
    last_seq = stmt.column_int(0);
    page.jobs.push_back(parse_job(stmt.column_blob(1)));
  }
  return page;
}

std::vector<v1::Job> SqliteJobStore::jobs_in_state(v1::JobState state) {
  std::lock_guard lock(mutex_);
  Statement stmt(db_, "SELECT job FROM jobs WHERE state = ? ORDER BY seq ASC");
  stmt.bind(1, static_cast<std::int64_t>(state));
  std::vector<v1::Job> jobs;
  while (stmt.step()) jobs.push_back(parse_job(stmt.column_blob(0)));
  return jobs;
}

std::map<v1::JobState, std::int64_t> SqliteJobStore::count_by_state() {
  std::lock_guard lock(mutex_);
  Statement stmt(db_, "SELECT state, COUNT(*) FROM jobs GROUP BY state");
  std::map<v1::JobState, std::int64_t> counts;
  while (stmt.step()) counts[static_cast<v1::JobState>(stmt.column_int(0))] = stmt.column_int(1);
  return counts;
}

}  // namespace orbitlab::server
