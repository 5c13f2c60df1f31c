#include "server/store/sqlite_job_store.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "server/store/schema_migration.h"

namespace orbitlab::server {

namespace {

using store_rules::now_ms;
using store_rules::serialize;

// 1: jobs and whole results; 2: + result_chunks (samples streamed while a job runs); 3: + the
// jobs' tenant; 4: inspection specs in the per-mode layout (schema_migration.h); 5: the queue
// in the store — leases, fencing tokens, cancel requests, tenants' turns (#15); 6: jobs run as
// units (#16) — units with their leases, units' outputs, the jobs' unit counts. Older stores
// are upgraded in place, in one transaction: version-1 results hold their samples inline.
constexpr int kSchemaVersion = 7;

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
  Statement& bind(int index, int value) { return bind(index, static_cast<std::int64_t>(value)); }
  Statement& bind_double(int index, double value) {
    check(sqlite3_bind_double(stmt_, index, value));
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
  // For running the statement again with new binds.
  void reset() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }
  std::int64_t column_int(int i) { return sqlite3_column_int64(stmt_, i); }
  double column_double(int i) { return sqlite3_column_double(stmt_, i); }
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
    // Deleted jobs' pages go back to the file system (reclaim_space); takes effect for a new
    // file, an older one is converted once below.
    exec("PRAGMA auto_vacuum=INCREMENTAL");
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
        " last_claim INTEGER NOT NULL DEFAULT 0);"
        // A job's units (schema 6), each with its lease; state 1 queued, 2 running, 3 done.
        "CREATE TABLE IF NOT EXISTS units(job_id TEXT NOT NULL REFERENCES jobs(id), unit INTEGER NOT NULL,"
        " tenant TEXT NOT NULL, job_seq INTEGER NOT NULL, state INTEGER NOT NULL,"
        " attempt INTEGER NOT NULL DEFAULT 0, weight REAL NOT NULL, owner TEXT NOT NULL DEFAULT '',"
        " token INTEGER NOT NULL DEFAULT 0, expires_ms INTEGER NOT NULL DEFAULT 0,"
        " PRIMARY KEY(job_id, unit));"
        "CREATE INDEX IF NOT EXISTS units_queue ON units(tenant, state, job_seq, unit);"
        "CREATE INDEX IF NOT EXISTS units_by_token ON units(token);"
        "CREATE TABLE IF NOT EXISTS unit_outputs(job_id TEXT NOT NULL REFERENCES jobs(id),"
        " unit INTEGER NOT NULL, ordinal INTEGER NOT NULL, output BLOB NOT NULL,"
        " keep_until_ms INTEGER NOT NULL DEFAULT 0, PRIMARY KEY(job_id, unit));"
        "CREATE INDEX IF NOT EXISTS unit_outputs_in_commit_order ON unit_outputs(job_id, ordinal);"
        "CREATE INDEX IF NOT EXISTS unit_outputs_retired ON unit_outputs(keep_until_ms) WHERE keep_until_ms > 0;"
        // Once-per-period tasks (retention): who ran one last, and when it is due again.
        "CREATE TABLE IF NOT EXISTS periodic_tasks(task TEXT PRIMARY KEY, owner TEXT NOT NULL,"
        " due_ms INTEGER NOT NULL);");
    const bool lacks_run_token = [&] {
      Statement columns(db_, "SELECT count(*) FROM pragma_table_info('jobs') WHERE name = 'run_token'");
      return columns.step() && columns.column_int(0) == 0;
    }();
    // The version statement ends before the VACUUM below, which needs no statement open.
    if (Statement version(db_, "SELECT value FROM meta WHERE key = 'schema_version'"); version.step()) {
      const std::string stored = version.column_blob(0);
      if (stored == "1" || stored == "2" || stored == "3" || stored == "4" || stored == "5" || stored == "6") {
        Transaction tx(db_);
        // 1 -> 2 added result_chunks (created above); 2 -> 3 the jobs' tenant, which jobs
        // stored before tokens existed do not have: they are the anonymous tenant's.
        if (stored == "1" || stored == "2") exec("ALTER TABLE jobs ADD COLUMN tenant TEXT NOT NULL DEFAULT ''");
        if (stored == "1" || stored == "2" || stored == "3") upgrade_jobs_to_schema4();
        // 4 -> 5: the run's token and a cancel request beside each job; RUNNING jobs of an
        // older store have no lease and are re-queued by the first reap.
        if (lacks_run_token) {
          exec("ALTER TABLE jobs ADD COLUMN run_token INTEGER NOT NULL DEFAULT 0");
          exec("ALTER TABLE jobs ADD COLUMN cancel_requested INTEGER NOT NULL DEFAULT 0");
        }
        add_unit_columns();     // 5 -> 6
        add_listing_columns();  // 6 -> 7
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
      add_unit_columns();
      add_listing_columns();
      Statement(db_, "INSERT INTO meta(key, value) VALUES('schema_version', ?)")
          .bind(1, std::to_string(kSchemaVersion))
          .run();
    }
    exec("CREATE INDEX IF NOT EXISTS jobs_by_tenant ON jobs(tenant, seq)");
    exec("CREATE INDEX IF NOT EXISTS jobs_by_tenant_state ON jobs(tenant, state)");
    exec("CREATE INDEX IF NOT EXISTS jobs_by_kind ON jobs(kind, seq)");
    exec("CREATE INDEX IF NOT EXISTS jobs_by_name ON jobs(name, seq)");
    exec("CREATE INDEX IF NOT EXISTS jobs_by_finish ON jobs(finished_ms) WHERE finished_ms > 0");
    // A file made before schema 7 keeps freed pages until it is rebuilt once with auto_vacuum.
    const bool incremental = [&] {
      Statement mode(db_, "PRAGMA auto_vacuum");
      return mode.step() && mode.column_int(0) == 2;
    }();
    if (!incremental) exec("VACUUM");
    // Claims walk the tenants' table: every tenant with work in the queue has a row.
    exec("INSERT OR IGNORE INTO tenants(tenant) SELECT DISTINCT tenant FROM jobs WHERE state IN (1, 2)");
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

void SqliteJobStore::add_unit_columns() {
  Statement has(db_, "SELECT count(*) FROM pragma_table_info('jobs') WHERE name = 'unit_count'");
  if (has.step() && has.column_int(0) > 0) return;
  exec("ALTER TABLE jobs ADD COLUMN unit_count INTEGER NOT NULL DEFAULT 0");
  exec("ALTER TABLE jobs ADD COLUMN units_done INTEGER NOT NULL DEFAULT 0");
  exec("ALTER TABLE jobs ADD COLUMN unit_weight_total REAL NOT NULL DEFAULT 0");
  exec("ALTER TABLE jobs ADD COLUMN unit_weight_done REAL NOT NULL DEFAULT 0");
}

// 6 -> 7: what lists filter on and retention looks for, beside each job (#19), filled from the
// jobs themselves.
void SqliteJobStore::add_listing_columns() {
  Statement has(db_, "SELECT count(*) FROM pragma_table_info('jobs') WHERE name = 'kind'");
  if (has.step() && has.column_int(0) > 0) return;
  exec("ALTER TABLE jobs ADD COLUMN kind TEXT NOT NULL DEFAULT ''");
  exec("ALTER TABLE jobs ADD COLUMN name TEXT NOT NULL DEFAULT ''");
  exec("ALTER TABLE jobs ADD COLUMN finished_ms INTEGER NOT NULL DEFAULT 0");
  std::vector<v1::Job> jobs;
  {
    Statement all(db_, "SELECT job FROM jobs");
    while (all.step()) jobs.push_back(parse_job(all.column_blob(0)));
  }
  Statement fill(db_, "UPDATE jobs SET kind = ?1, name = ?2, finished_ms = ?3 WHERE id = ?4");
  for (const v1::Job& job : jobs) {
    fill.reset();
    fill.bind(1, job.kind()).bind(2, job.spec().name()).bind(3, store_rules::finished_ms_column(job)).bind(4, job.id());
    fill.run();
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

void SqliteJobStore::insert_job(const v1::Job& job) { insert_job_as_units(job, {}); }

void SqliteJobStore::insert_job_as_units(const v1::Job& job, const std::vector<double>& unit_weights) {
  double total = 0;
  for (const double w : unit_weights) total += w;
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  Statement(db_,
            "INSERT INTO jobs(id, state, job, tenant, unit_count, unit_weight_total, kind, name, finished_ms)"
            " VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?)")
      .bind(1, job.id())
      .bind(2, static_cast<std::int64_t>(job.state()))
      .bind_blob(3, serialize(job))
      .bind(4, job.tenant())
      .bind(5, static_cast<std::int64_t>(unit_weights.size()))
      .bind_double(6, total)
      .bind(7, job.kind())
      .bind(8, job.spec().name())
      .bind(9, store_rules::finished_ms_column(job))
      .run();
  const std::int64_t seq = sqlite3_last_insert_rowid(db_);
  Statement(db_, "INSERT OR IGNORE INTO tenants(tenant) VALUES(?1)").bind(1, job.tenant()).run();
  Statement unit(db_, "INSERT INTO units(job_id, unit, tenant, job_seq, state, weight) VALUES(?1, ?2, ?3, ?4, 1, ?5)");
  for (std::size_t k = 0; k < unit_weights.size(); ++k) {
    unit.reset();
    unit.bind(1, job.id()).bind(2, static_cast<std::int64_t>(k)).bind(3, job.tenant()).bind(4, seq).bind_double(5, unit_weights[k]);
    unit.run();
  }
  tx.commit();
  note_change(kQueue);
  note_change(job.id());
}

void SqliteJobStore::update_job_locked(const v1::Job& job) {
  Statement stmt(db_, "UPDATE jobs SET state = ?, job = ?, finished_ms = ? WHERE id = ?");
  stmt.bind(1, static_cast<std::int64_t>(job.state()))
      .bind_blob(2, serialize(job))
      .bind(3, store_rules::finished_ms_column(job))
      .bind(4, job.id());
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

std::int64_t SqliteJobStore::next_token_locked() {
  Statement counter(db_,
                    "INSERT INTO meta(key, value) VALUES('last_token', '1') ON CONFLICT(key)"
                    " DO UPDATE SET value = CAST(value AS INTEGER) + 1 RETURNING CAST(value AS INTEGER)");
  if (!counter.step()) throw StoreError("job store: no fencing token");
  return counter.column_int(0);
}

std::optional<ClaimedJob> SqliteJobStore::claim_job(const ClaimRules& rules) {
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  // The tenant whose turn it is: fewest running (jobs held and units), then served longest ago,
  // then the oldest queued work. Correlated look-ups on the small tenants table, each an index
  // probe, so a claim costs the same with 10 000 units queued as with one.
  Statement turn(db_,
                 "SELECT tenant, running, oldest FROM (SELECT t.tenant, t.last_claim,"
                 " (SELECT count(*) FROM jobs r WHERE r.tenant = t.tenant AND r.state = 2 AND r.run_token <> 0)"
                 " + (SELECT count(*) FROM units r WHERE r.tenant = t.tenant AND r.state = 2) AS running,"
                 " min(coalesce((SELECT min(seq) FROM jobs j WHERE j.tenant = t.tenant AND j.state = 1"
                 "   AND j.units_done = j.unit_count), 9223372036854775807),"
                 "   coalesce((SELECT min(job_seq) FROM units u WHERE u.tenant = t.tenant AND u.state = 1),"
                 "   9223372036854775807)) AS oldest FROM tenants t)"
                 " WHERE oldest < 9223372036854775807 AND (?1 = 0 OR running < ?1)"
                 " ORDER BY running, last_claim, oldest LIMIT 1");
  turn.bind(1, static_cast<std::int64_t>(rules.max_running_per_tenant));
  if (!turn.step()) return std::nullopt;
  const std::string tenant = turn.column_blob(0);
  const std::int64_t oldest = turn.column_int(2);

  ClaimedJob claimed;
  claimed.token = next_token_locked();
  const std::int64_t now = now_ms();
  Statement job_row(db_, "SELECT id, job, unit_count FROM jobs WHERE tenant = ?1 AND state = 1 AND seq = ?2"
                         " AND units_done = unit_count");
  job_row.bind(1, tenant).bind(2, oldest);
  if (job_row.step()) {
    // A job run whole, or one whose units are all in: its merge.
    claimed.job = parse_job(job_row.column_blob(1));
    claimed.merge = job_row.column_int(2) > 0;
    store_rules::mark_claimed(claimed.job, now);
    Statement(db_, "UPDATE jobs SET state = 2, job = ?1, run_token = ?2, cancel_requested = 0 WHERE id = ?3")
        .bind_blob(1, serialize(claimed.job))
        .bind(2, claimed.token)
        .bind(3, claimed.job.id())
        .run();
    Statement(db_, "INSERT OR REPLACE INTO leases(job_id, owner, token, expires_ms) VALUES(?1, ?2, ?3, ?4)")
        .bind(1, claimed.job.id())
        .bind(2, rules.owner)
        .bind(3, claimed.token)
        .bind(4, now + rules.lease.count())
        .run();
    // An interrupted earlier attempt's samples.
    Statement(db_, "DELETE FROM result_chunks WHERE job_id = ?1").bind(1, claimed.job.id()).run();
  } else {
    Statement unit_row(db_, "SELECT u.job_id, u.unit, u.attempt, j.job, j.state FROM units u JOIN jobs j ON j.id = u.job_id"
                            " WHERE u.tenant = ?1 AND u.state = 1 AND u.job_seq = ?2 ORDER BY u.unit LIMIT 1");
    unit_row.bind(1, tenant).bind(2, oldest);
    if (!unit_row.step()) throw StoreError("job store: the queue changed under a claim");
    claimed.job = parse_job(unit_row.column_blob(3));
    claimed.unit = static_cast<int>(unit_row.column_int(1));
    claimed.unit_attempt = static_cast<std::uint32_t>(unit_row.column_int(2)) + 1;
    Statement(db_, "UPDATE units SET state = 2, attempt = ?1, owner = ?2, token = ?3, expires_ms = ?4"
                   " WHERE job_id = ?5 AND unit = ?6")
        .bind(1, static_cast<std::int64_t>(claimed.unit_attempt))
        .bind(2, rules.owner)
        .bind(3, claimed.token)
        .bind(4, now + rules.lease.count())
        .bind(5, claimed.job.id())
        .bind(6, claimed.unit)
        .run();
    if (unit_row.column_int(4) == v1::JOB_STATE_QUEUED) {  // its first unit: the job starts
      store_rules::mark_claimed(claimed.job, now);
      update_job_locked(claimed.job);
    }
  }
  Statement(db_, "UPDATE tenants SET last_claim = ?1 WHERE tenant = ?2").bind(1, claimed.token).bind(2, tenant).run();
  tx.commit();
  note_change(claimed.job.id());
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
      continue;
    }
    // A unit's (a cancelled or failed job has no units left: its runners find theirs gone).
    if (lease.count() > 0) {
      Statement(db_, "UPDATE units SET expires_ms = ?1 WHERE token = ?2 AND owner = ?3 AND state = 2 AND expires_ms > ?4")
          .bind(1, now + lease.count())
          .bind(2, token)
          .bind(3, owner)
          .bind(4, now)
          .run();
    }
    Statement unit(db_, "SELECT 1 FROM units WHERE token = ?1 AND owner = ?2 AND state = 2 AND expires_ms > ?3");
    unit.bind(1, token).bind(2, owner).bind(3, now);
    if (unit.step()) status.held.push_back(token);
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
                      " WHERE j.state = 2 AND (j.unit_count = 0 OR j.run_token <> 0)"  // not while its units run
                      " AND (l.job_id IS NULL OR l.expires_ms <= ?1) ORDER BY j.seq");
    expired.bind(1, now_ms());
    while (expired.step()) found.emplace_back(parse_job(expired.column_blob(0)), expired.column_int(1) != 0);
  }
  std::vector<ReapedJob> reaped;
  for (auto& [job, cancel] : found) {
    store_rules::mark_reaped(job, cancel, max_attempts, now_ms());
    Statement(db_,
              "UPDATE jobs SET state = ?1, job = ?2, run_token = 0, cancel_requested = 0, finished_ms = ?4 WHERE id = ?3")
        .bind(1, static_cast<std::int64_t>(job.state()))
        .bind_blob(2, serialize(job))
        .bind(3, job.id())
        .bind(4, store_rules::finished_ms_column(job))
        .run();
    Statement(db_, "DELETE FROM leases WHERE job_id = ?1").bind(1, job.id()).run();
    Statement(db_, "DELETE FROM result_chunks WHERE job_id = ?1").bind(1, job.id()).run();
    if (job.state() != v1::JOB_STATE_QUEUED) delete_units_locked(job.id());
    reaped.push_back({job.id(), job.state(), job.attempt()});
  }
  Statement(db_, "DELETE FROM unit_outputs WHERE keep_until_ms > 0 AND keep_until_ms <= ?1").bind(1, now_ms()).run();
  // Units whose runner stopped answering: queued again alone, or the end of their job.
  std::vector<std::tuple<std::string, int, std::uint32_t>> units;
  {
    Statement expired(db_, "SELECT job_id, unit, attempt FROM units WHERE state = 2 AND expires_ms <= ?1");
    expired.bind(1, now_ms());
    while (expired.step()) {
      units.emplace_back(expired.column_blob(0), static_cast<int>(expired.column_int(1)),
                         static_cast<std::uint32_t>(expired.column_int(2)));
    }
  }
  for (const auto& [id, unit, attempt] : units) {
    if (attempt < max_attempts) {
      Statement(db_, "UPDATE units SET state = 1, owner = '', token = 0 WHERE job_id = ?1 AND unit = ?2")
          .bind(1, id)
          .bind(2, unit)
          .run();
      reaped.push_back({id, v1::JOB_STATE_QUEUED, attempt, unit});
      continue;
    }
    Statement found(db_, "SELECT job FROM jobs WHERE id = ?1");
    found.bind(1, id);
    if (!found.step()) continue;
    v1::Job job = parse_job(found.column_blob(0));
    store_rules::mark_unit_failed(job, store_rules::unit_interrupted_reason(unit, attempt), now_ms());
    update_job_locked(job);
    delete_units_locked(id);
    reaped.push_back({id, v1::JOB_STATE_FAILED, attempt, unit});
  }
  tx.commit();
  for (const ReapedJob& r : reaped) {
    note_change(r.id);
    if (r.state == v1::JOB_STATE_QUEUED) note_change(kQueue);
  }
  return reaped;
}

void SqliteJobStore::delete_units_locked(const std::string& id) {
  Statement(db_, "DELETE FROM units WHERE job_id = ?1").bind(1, id).run();
  Statement(db_, "UPDATE unit_outputs SET keep_until_ms = ?2 WHERE job_id = ?1 AND keep_until_ms = 0")
      .bind(1, id)
      .bind(2, now_ms() + store_rules::kUnitOutputsKept.count())
      .run();
}

// The unit's job row, locked by the caller's transaction; LeaseLost unless `unit` holds an
// unexpired lease on its unit.
void SqliteJobStore::check_unit_lease_locked(const ClaimedJob& unit) {
  Statement lease(db_, "SELECT 1 FROM units WHERE job_id = ?1 AND unit = ?2 AND token = ?3 AND state = 2 AND expires_ms > ?4");
  lease.bind(1, unit.job.id()).bind(2, unit.unit).bind(3, unit.token).bind(4, now_ms());
  if (!lease.step()) {
    throw LeaseLost("the lease of unit " + std::to_string(unit.unit) + " of job " + unit.job.id() + " (token " +
                    std::to_string(unit.token) + ") has expired, passed to another run, or its job ended");
  }
}

std::optional<ClaimedJob> SqliteJobStore::commit_unit(const ClaimedJob& unit, const std::string& output,
                                                      const ClaimRules& merge_rules) {
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  check_unit_lease_locked(unit);
  Statement(db_, "UPDATE jobs SET units_done = units_done + 1,"
                 " unit_weight_done = unit_weight_done + (SELECT weight FROM units WHERE job_id = ?1 AND unit = ?2)"
                 " WHERE id = ?1")
      .bind(1, unit.job.id())
      .bind(2, unit.unit)
      .run();
  Statement(db_, "UPDATE units SET state = 3, owner = '', expires_ms = 0 WHERE job_id = ?1 AND unit = ?2")
      .bind(1, unit.job.id())
      .bind(2, unit.unit)
      .run();
  Statement row(db_, "SELECT job, unit_count, units_done, unit_weight_done, unit_weight_total FROM jobs WHERE id = ?1");
  row.bind(1, unit.job.id());
  if (!row.step()) throw StoreError("job store has no job " + unit.job.id());
  Statement(db_, "INSERT OR REPLACE INTO unit_outputs(job_id, unit, ordinal, output) VALUES(?1, ?2, ?3, ?4)")
      .bind(1, unit.job.id())
      .bind(2, unit.unit)
      .bind(3, row.column_int(2))
      .bind_blob(4, output)
      .run();
  v1::Job job = parse_job(row.column_blob(0));
  const bool last = row.column_int(2) == row.column_int(1);
  store_rules::mark_unit_committed(job, row.column_double(3), row.column_double(4));
  std::optional<ClaimedJob> merge;
  if (last) {
    // The committer merges: the job's own lease, as a claim would give it.
    merge = ClaimedJob{job, next_token_locked(), -1, 0, true};
    Statement(db_, "UPDATE jobs SET run_token = ?1 WHERE id = ?2").bind(1, merge->token).bind(2, job.id()).run();
    Statement(db_, "INSERT OR REPLACE INTO leases(job_id, owner, token, expires_ms) VALUES(?1, ?2, ?3, ?4)")
        .bind(1, job.id())
        .bind(2, merge_rules.owner)
        .bind(3, merge->token)
        .bind(4, now_ms() + merge_rules.lease.count())
        .run();
  }
  update_job_locked(job);
  tx.commit();
  note_change(job.id());
  return merge;
}

void SqliteJobStore::fail_unit(const ClaimedJob& unit, const std::string& reason) {
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  check_unit_lease_locked(unit);
  Statement row(db_, "SELECT job FROM jobs WHERE id = ?1");
  row.bind(1, unit.job.id());
  if (!row.step()) throw StoreError("job store has no job " + unit.job.id());
  v1::Job job = parse_job(row.column_blob(0));
  store_rules::mark_unit_failed(job, reason, now_ms());
  update_job_locked(job);
  delete_units_locked(job.id());
  tx.commit();
  note_change(job.id());
}

void SqliteJobStore::release_unit(const ClaimedJob& unit) {
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  check_unit_lease_locked(unit);
  Statement(db_, "UPDATE units SET state = 1, attempt = attempt - 1, owner = '', token = 0, expires_ms = 0"
                 " WHERE job_id = ?1 AND unit = ?2")
      .bind(1, unit.job.id())
      .bind(2, unit.unit)
      .run();
  tx.commit();
  note_change(kQueue);
}

std::vector<CommittedUnit> SqliteJobStore::committed_units(const std::string& id, std::int64_t after, int max_count) {
  std::lock_guard lock(mutex_);
  Statement stmt(db_, "SELECT ordinal, unit, output FROM unit_outputs WHERE job_id = ?1 AND ordinal > ?2"
                      " ORDER BY ordinal LIMIT ?3");
  stmt.bind(1, id).bind(2, after).bind(3, max_count);
  std::vector<CommittedUnit> units;
  while (stmt.step()) units.push_back({stmt.column_int(0), static_cast<int>(stmt.column_int(1)), stmt.column_blob(2)});
  return units;
}

std::vector<std::string> SqliteJobStore::unit_outputs(const std::string& id) {
  std::lock_guard lock(mutex_);
  Statement stmt(db_, "SELECT output FROM unit_outputs WHERE job_id = ?1 ORDER BY unit");
  stmt.bind(1, id);
  std::vector<std::string> outputs;
  while (stmt.step()) outputs.push_back(stmt.column_blob(0));
  return outputs;
}

std::optional<CancelRequest> SqliteJobStore::request_cancel(const std::string& id, const std::string& reason) {
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  Statement stmt(db_, "SELECT job, run_token FROM jobs WHERE id = ?1");
  stmt.bind(1, id);
  if (!stmt.step()) return std::nullopt;
  CancelRequest request{parse_job(stmt.column_blob(0)), CancelRequest::Outcome::kAlreadyFinished};
  v1::Job& job = request.job;
  const bool units_running = job.units_total() > 0 && stmt.column_int(1) == 0;
  if (job.state() == v1::JOB_STATE_QUEUED || (job.state() == v1::JOB_STATE_RUNNING && units_running)) {
    // Nobody holds the job itself: it ends now. Its units go with it, and their runners, finding
    // their leases gone, stop at their next look (the keeper's poll).
    job.set_state(v1::JOB_STATE_CANCELLED);
    job.set_error(reason);
    job.set_finished_unix_ms(now_ms());
    update_job_locked(job);
    delete_units_locked(id);
    request.outcome = CancelRequest::Outcome::kCancelled;
  } else if (job.state() == v1::JOB_STATE_RUNNING) {
    Statement(db_, "UPDATE jobs SET cancel_requested = 1 WHERE id = ?1").bind(1, id).run();
    request.outcome = CancelRequest::Outcome::kFlagged;
  }
  tx.commit();
  note_change(id);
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
  note_change(job.id());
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
  if (job.state() != v1::JOB_STATE_QUEUED) delete_units_locked(job.id());
  tx.commit();
  note_change(job.id());
  if (job.state() == v1::JOB_STATE_QUEUED) note_change(kQueue);
}

bool SqliteJobStore::keep_partial_result(const std::string& id, const v1::Result& result) {
  v1::Result header = result;
  header.clear_samples();
  const std::string header_bytes = serialize(header);
  const std::vector<v1::Sample> samples(result.samples().begin(), result.samples().end());
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  Statement row(db_, "SELECT job FROM jobs WHERE id = ?1");
  row.bind(1, id);
  if (!row.step()) return false;
  const v1::JobState state = parse_job(row.column_blob(0)).state();
  if (state != v1::JOB_STATE_FAILED && state != v1::JOB_STATE_CANCELLED) return false;
  Statement has_result(db_, "SELECT 1 FROM results WHERE job_id = ?1");
  has_result.bind(1, id);
  if (has_result.step()) return false;
  Statement(db_, "DELETE FROM result_chunks WHERE job_id = ?1").bind(1, id).run();
  for (std::size_t k = 0; k < samples.size(); k += store_rules::kChunkSamples) {
    const std::size_t count = std::min(samples.size() - k, store_rules::kChunkSamples);
    Statement(db_, "INSERT INTO result_chunks(job_id, first_index, count, samples) VALUES(?, ?, ?, ?)")
        .bind(1, id)
        .bind(2, static_cast<std::int64_t>(k))
        .bind(3, static_cast<std::int64_t>(count))
        .bind_blob(4, store_rules::encode_chunk(samples.data() + k, count))
        .run();
  }
  Statement(db_, "INSERT INTO results(job_id, result) VALUES(?, ?)").bind(1, id).bind_blob(2, header_bytes).run();
  tx.commit();
  note_change(id);
  return true;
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

JobPage SqliteJobStore::list_jobs(const JobFilter& filter, int page_size, const std::string& page_token) {
  const std::int64_t before = store_rules::parse_page_token(page_token);
  std::lock_guard lock(mutex_);
  std::string sql = "SELECT seq, job FROM jobs WHERE seq < ?1";
  if (filter.state != v1::JOB_STATE_UNSPECIFIED) sql += " AND state = ?3";
  if (filter.tenant) sql += " AND tenant = ?4";
  if (!filter.kind.empty()) sql += " AND kind = ?5";
  if (!filter.name_prefix.empty()) sql += " AND name >= ?6 AND name <= ?7";
  sql += " ORDER BY seq DESC LIMIT ?2";
  Statement stmt(db_, sql.c_str());
  stmt.bind(1, before).bind(2, static_cast<std::int64_t>(page_size) + 1);
  if (filter.state != v1::JOB_STATE_UNSPECIFIED) stmt.bind(3, static_cast<std::int64_t>(filter.state));
  if (filter.tenant) stmt.bind(4, *filter.tenant);
  if (!filter.kind.empty()) stmt.bind(5, filter.kind);
  if (!filter.name_prefix.empty()) {
    stmt.bind(6, filter.name_prefix).bind(7, store_rules::name_prefix_upper_bound(filter.name_prefix));
  }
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

void SqliteJobStore::delete_job_locked(const std::string& id) {
  for (const char* sql : {"DELETE FROM results WHERE job_id = ?1", "DELETE FROM result_chunks WHERE job_id = ?1",
                          "DELETE FROM leases WHERE job_id = ?1", "DELETE FROM units WHERE job_id = ?1",
                          "DELETE FROM unit_outputs WHERE job_id = ?1", "DELETE FROM jobs WHERE id = ?1"}) {
    Statement(db_, sql).bind(1, id).run();
  }
}

DeleteOutcome SqliteJobStore::delete_job(const std::string& id) {
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  Statement row(db_, "SELECT state FROM jobs WHERE id = ?1");
  row.bind(1, id);
  if (!row.step()) return DeleteOutcome::kNotFound;
  if (!store_rules::is_finished(static_cast<v1::JobState>(row.column_int(0)))) return DeleteOutcome::kNotFinished;
  delete_job_locked(id);
  tx.commit();
  note_change(id);
  return DeleteOutcome::kDeleted;
}

std::vector<std::string> SqliteJobStore::delete_finished_before(std::int64_t finished_before_unix_ms, int max_count) {
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  std::vector<std::string> ids;
  {
    Statement old(db_, "SELECT id FROM jobs WHERE finished_ms > 0 AND finished_ms < ?1 ORDER BY finished_ms LIMIT ?2");
    old.bind(1, finished_before_unix_ms).bind(2, max_count);
    while (old.step()) ids.push_back(old.column_blob(0));
  }
  for (const std::string& id : ids) delete_job_locked(id);
  tx.commit();
  for (const std::string& id : ids) note_change(id);
  return ids;
}

void SqliteJobStore::reclaim_space() {
  std::lock_guard lock(mutex_);
  exec("PRAGMA incremental_vacuum");
  // In WAL mode the file shrinks when the log is copied back; TRUNCATE empties the log too.
  exec("PRAGMA wal_checkpoint(TRUNCATE)");
}

bool SqliteJobStore::claim_periodic_task(const std::string& task, const std::string& owner,
                                         std::chrono::milliseconds period) {
  std::lock_guard lock(mutex_);
  const std::int64_t now = now_ms();
  Statement(db_,
            "INSERT INTO periodic_tasks(task, owner, due_ms) VALUES(?1, ?2, ?3)"
            " ON CONFLICT(task) DO UPDATE SET owner = excluded.owner, due_ms = excluded.due_ms"
            " WHERE periodic_tasks.due_ms <= ?4")
      .bind(1, task)
      .bind(2, owner)
      .bind(3, now + period.count())
      .bind(4, now)
      .run();
  return sqlite3_changes(db_) == 1;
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
