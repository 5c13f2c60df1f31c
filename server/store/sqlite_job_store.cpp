#include "server/store/sqlite_job_store.h"

#include <sqlite3.h>

#include <string>
#include <utility>
#include <vector>

#include "server/store/schema_migration.h"

namespace orbitlab::server {

namespace {

// 1: jobs and whole results; 2: + result_chunks (samples streamed while a job runs); 3: + the
// jobs' tenant; 4: inspection specs in the per-mode layout (schema_migration.h). Older stores
// are upgraded in place, in one transaction: version-1 results hold their samples inline.
constexpr int kSchemaVersion = 4;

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

std::string serialize(const google::protobuf::Message& message) {
  std::string bytes;
  if (!message.SerializeToString(&bytes)) throw StoreError("cannot serialize record");
  return bytes;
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
  if (sqlite3_open_v2(file.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) !=
      SQLITE_OK) {
    const std::string reason = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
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
        " PRIMARY KEY(job_id, first_index));");
    Statement version(db_, "SELECT value FROM meta WHERE key = 'schema_version'");
    if (version.step()) {
      const std::string stored = version.column_blob(0);
      if (stored == "1" || stored == "2" || stored == "3") {
        Transaction tx(db_);
        // 1 -> 2 added result_chunks (created above); 2 -> 3 the jobs' tenant, which jobs
        // stored before tokens existed do not have: they are the anonymous tenant's.
        if (stored != "3") exec("ALTER TABLE jobs ADD COLUMN tenant TEXT NOT NULL DEFAULT ''");
        upgrade_jobs_to_schema4();
        Statement(db_, "UPDATE meta SET value = ? WHERE key = 'schema_version'")
            .bind(1, std::to_string(kSchemaVersion))
            .run();
        tx.commit();
      } else if (stored != std::to_string(kSchemaVersion)) {
        throw StoreError("job store " + file.string() + " has schema version " + stored +
                         ", this server understands 1 to " + std::to_string(kSchemaVersion));
      }
    } else {
      Statement(db_, "INSERT INTO meta(key, value) VALUES('schema_version', ?)")
          .bind(1, std::to_string(kSchemaVersion))
          .run();
    }
    exec("CREATE INDEX IF NOT EXISTS jobs_by_tenant ON jobs(tenant, seq)");
  } catch (const StoreError& e) {
    sqlite3_close(db_);
    db_ = nullptr;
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

void SqliteJobStore::update_job(const v1::Job& job) {
  std::lock_guard lock(mutex_);
  update_job_locked(job);
}

void SqliteJobStore::complete_job(const v1::Job& job, const v1::Result& result) {
  const std::string result_bytes = serialize(result);
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  Statement(db_, "INSERT OR REPLACE INTO results(job_id, result) VALUES(?, ?)")
      .bind(1, job.id())
      .bind_blob(2, result_bytes)
      .run();
  update_job_locked(job);
  tx.commit();
}

std::optional<v1::Job> SqliteJobStore::get_job(const std::string& id) {
  std::lock_guard lock(mutex_);
  Statement stmt(db_, "SELECT job FROM jobs WHERE id = ?");
  stmt.bind(1, id);
  if (!stmt.step()) return std::nullopt;
  return parse_job(stmt.column_blob(0));
}

void SqliteJobStore::append_samples(const std::string& id, std::int64_t first_index,
                                    const std::vector<v1::Sample>& samples) {
  if (samples.empty()) return;
  v1::SampleBatch batch;
  for (const auto& s : samples) *batch.add_samples() = s;
  const std::string bytes = serialize(batch);
  std::lock_guard lock(mutex_);
  Statement(db_, "INSERT OR REPLACE INTO result_chunks(job_id, first_index, count, samples) VALUES(?, ?, ?, ?)")
      .bind(1, id)
      .bind(2, first_index)
      .bind(3, static_cast<std::int64_t>(samples.size()))
      .bind_blob(4, bytes)
      .run();
}

void SqliteJobStore::release_space() {
  std::lock_guard lock(mutex_);
  // Copies the log into the database file and truncates it: the log is what grows on every
  // write, and a full disk leaves it at its largest.
  sqlite3_exec(db_, "PRAGMA wal_checkpoint(TRUNCATE)", nullptr, nullptr, nullptr);
}

void SqliteJobStore::discard_samples(const std::string& id) {
  std::lock_guard lock(mutex_);
  Statement(db_, "DELETE FROM result_chunks WHERE job_id = ?").bind(1, id).run();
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
  while (stmt.step()) {
    const std::int64_t first = stmt.column_int(0);
    if (first > next) break;  // a gap: what follows is not contiguous with what was asked
    v1::SampleBatch batch;
    if (!batch.ParseFromString(stmt.column_blob(1))) {
      throw StoreError("job store holds an unreadable sample chunk for " + id);
    }
    for (std::int64_t k = next - first; k < batch.samples_size() && next < from + max_count; ++k, ++next) {
      out.push_back(batch.samples(static_cast<int>(k)));
    }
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
  std::int64_t before = INT64_MAX;
  if (!page_token.empty()) {
    try {
      std::size_t used = 0;
      before = std::stoll(page_token, &used);
      if (used != page_token.size() || before <= 0) throw std::invalid_argument("token");
    } catch (const std::exception&) {
      throw std::invalid_argument("page_token is not a token this server issued");
    }
  }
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
