#include "server/store/postgres_job_store.h"

#include <spdlog/spdlog.h>

#include <pqxx/pqxx>

#include <algorithm>
#include <utility>

namespace orbitlab::server {

namespace {

using store_rules::now_ms;
using store_rules::serialize;

// This release's schema, step by step. A step adds (tables, columns with defaults, indexes) and
// keeps readable_by where it was, so that the previous release keeps working on it during a
// rolling upgrade; one that takes something away raises readable_by to itself.
// States as stored: the proto's numbers (1 QUEUED, 2 RUNNING, ...).
struct Migration {
  int version;
  int readable_by;
  const char* description;
  const char* sql;
};
constexpr Migration kMigrations[] = {
    {1, 1, "jobs, results, sample chunks, leases, tenants' turns",
     R"sql(
CREATE TABLE jobs (
  seq bigserial PRIMARY KEY,
  id text NOT NULL UNIQUE,
  tenant text NOT NULL DEFAULT '',
  state smallint NOT NULL,
  job bytea NOT NULL,
  run_token bigint NOT NULL DEFAULT 0,
  cancel_requested boolean NOT NULL DEFAULT false
);
CREATE INDEX jobs_by_state ON jobs (state, seq);
CREATE INDEX jobs_by_tenant ON jobs (tenant, seq);
CREATE INDEX jobs_by_tenant_state ON jobs (tenant, state);
CREATE TABLE results (
  job_id text PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
  result bytea NOT NULL
);
CREATE TABLE result_chunks (
  job_id text NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
  first_index bigint NOT NULL,
  count integer NOT NULL,
  token bigint NOT NULL,
  samples bytea NOT NULL,
  PRIMARY KEY (job_id, first_index)
);
ALTER TABLE result_chunks ALTER COLUMN samples SET STORAGE EXTERNAL;
CREATE TABLE leases (
  job_id text PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
  owner text NOT NULL,
  token bigint NOT NULL,
  expires_at timestamptz NOT NULL
);
CREATE INDEX leases_by_owner ON leases (owner);
CREATE SEQUENCE lease_tokens;
CREATE TABLE tenants (
  tenant text PRIMARY KEY,
  last_claim bigint NOT NULL DEFAULT 0
);
)sql"},
};
constexpr int kCurrentVersion = kMigrations[std::size(kMigrations) - 1].version;
// pg_advisory_xact_lock's key for schema changes: any constant the application owns.
constexpr std::int64_t kSchemaLockKey = 0x6f72626974;  // "orbit"

pqxx::binarystring bytes_param(const std::string& bytes) { return pqxx::binarystring(bytes.data(), bytes.size()); }

std::string bytes_of(const pqxx::field& field) {
  const pqxx::binarystring b(field);
  return std::string(b.get(), b.size());
}

v1::Job parse_job(const pqxx::field& field) {
  v1::Job job;
  if (!job.ParseFromString(bytes_of(field))) throw StoreError("job store holds an unreadable job record");
  return job;
}

std::string percent_encode(const std::string& text) {
  std::string out;
  for (unsigned char c : text) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out += static_cast<char>(c);
    } else {
      char buffer[4];
      std::snprintf(buffer, sizeof buffer, "%%%02X", c);
      out += buffer;
    }
  }
  return out;
}

// Whether a libpq failure means "the database is away" (retry later) rather than a fault of
// the request: connection class 08, operator intervention 57P (shutdown, cannot connect now).
// libpq's messages end in a newline (and may hold several lines): one line for logs and answers.
std::string one_line(const char* message) {
  std::string text(message);
  for (char& c : text) {
    if (c == '\n' || c == '\t') c = ' ';
  }
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

bool is_unavailable(const pqxx::sql_error& e) {
  const std::string state = e.sqlstate();
  return state.rfind("08", 0) == 0 || state.rfind("57P", 0) == 0 || state == "53300";  // too many connections
}

}  // namespace

struct PostgresJobStore::Connection {
  explicit Connection(const std::string& options) : pq(options) {}
  pqxx::connection pq;
};

// A pooled connection, given back when it goes out of scope (dropped if it broke).
class PostgresJobStore::PooledConnection {
 public:
  PooledConnection(PostgresJobStore& store, std::unique_ptr<Connection> connection)
      : store_(store), connection_(std::move(connection)) {}
  PooledConnection(PooledConnection&&) = default;
  ~PooledConnection() {
    if (connection_) store_.release(std::move(connection_), healthy_);
  }
  pqxx::connection& operator*() { return connection_->pq; }
  void broke() { healthy_ = false; }

 private:
  PostgresJobStore& store_;
  std::unique_ptr<Connection> connection_;
  bool healthy_ = true;
};

PostgresJobStore::~PostgresJobStore() = default;

PostgresJobStore::PooledConnection PostgresJobStore::acquire() {
  std::unique_lock lock(pool_mutex_);
  const bool got = pool_free_.wait_for(lock, options_.acquire_timeout,
                                       [&] { return !idle_.empty() || open_ < options_.pool_size; });
  if (!got) {
    throw StoreUnavailable("all " + std::to_string(options_.pool_size) + " store connections stayed busy for " +
                           std::to_string(options_.acquire_timeout.count()) + " ms (--store-pool-size)");
  }
  if (!idle_.empty()) {
    auto connection = std::move(idle_.back());
    idle_.pop_back();
    return PooledConnection(*this, std::move(connection));
  }
  ++open_;
  lock.unlock();
  try {
    return PooledConnection(*this, std::make_unique<Connection>(connection_string_));
  } catch (const std::exception& e) {
    {
      std::lock_guard again(pool_mutex_);
      --open_;
    }
    pool_free_.notify_one();
    const std::string reason = one_line(e.what());
    // A refusal that waiting will not change (credentials, names, TLS) is a configuration
    // error: the start fails at once with it, rather than retrying.
    for (const char* misconfigured : {"password authentication failed", "no password supplied", "does not exist",
                                      "SSL was required", "authentication failed", "no pg_hba.conf entry"}) {
      if (reason.find(misconfigured) != std::string::npos) {
        throw StoreError("the job store " + display_url_ + " refuses this server: " + reason);
      }
    }
    throw StoreUnavailable("cannot connect to the job store " + display_url_ + ": " + reason);
  }
}

void PostgresJobStore::release(std::unique_ptr<Connection> connection, bool healthy) {
  {
    std::lock_guard lock(pool_mutex_);
    if (healthy && connection->pq.is_open()) {
      idle_.push_back(std::move(connection));
    } else {
      --open_;
    }
  }
  pool_free_.notify_one();
}

template <typename Work>
auto PostgresJobStore::transact(const char* what, Work&& work) {
  PooledConnection connection = acquire();
  try {
    pqxx::work tx(*connection);
    if constexpr (std::is_void_v<decltype(work(tx))>) {
      work(tx);
      tx.commit();
    } else {
      auto value = work(tx);
      tx.commit();
      return value;
    }
  } catch (const StoreError&) {
    throw;  // our own refusals (LeaseLost, bad records): the transaction rolled back
  } catch (const pqxx::broken_connection& e) {
    connection.broke();
    throw StoreUnavailable(std::string("job store unreachable (") + what + "): " + one_line(e.what()));
  } catch (const pqxx::in_doubt_error& e) {
    connection.broke();
    throw StoreUnavailable(std::string("job store lost during commit (") + what + "): " + one_line(e.what()));
  } catch (const pqxx::unique_violation& e) {
    throw StoreError(std::string("job store refused a duplicate (") + what + "): " + one_line(e.what()));
  } catch (const pqxx::sql_error& e) {
    if (is_unavailable(e)) {
      connection.broke();
      throw StoreUnavailable(std::string("job store unavailable (") + what + "): " + one_line(e.what()));
    }
    throw StoreError(std::string("job store ") + what + " failed: " + one_line(e.what()));
  } catch (const pqxx::failure& e) {
    connection.broke();
    throw StoreUnavailable(std::string("job store failed (") + what + "): " + one_line(e.what()));
  }
}

PostgresJobStore::PostgresJobStore(PostgresStoreOptions options) : options_(std::move(options)) {
  if (options_.pool_size == 0) options_.pool_size = 1;
  // libpq's URI takes further keywords as query parameters.
  connection_string_ = options_.url;
  display_url_ = options_.url;
  const auto add = [&](const std::string& key, const std::string& value, bool show) {
    if (options_.url.find(key + "=") != std::string::npos) return;
    const char separator = connection_string_.find('?') == std::string::npos ? '?' : '&';
    connection_string_ += separator + key + "=" + percent_encode(value);
    if (show) display_url_ += (display_url_.find('?') == std::string::npos ? '?' : '&') + key + "=" + value;
  };
  add("connect_timeout", std::to_string(std::max<long>(1, options_.connect_timeout.count() / 1000)), false);
  add("application_name", "orbitlab", false);
  if (!options_.password.empty()) add("password", options_.password, false);

  for (const Migration& m : kMigrations) migrations_.push_back({m.version, m.readable_by, m.description, m.sql});
  for (const auto& m : options_.later_migrations) {
    if (m.version != migrations_.back().version + 1) throw StoreError("schema migrations must be numbered in steps of one");
    migrations_.push_back(m);
  }
  const int known = known_schema_version();
  transact("migrate", [&](pqxx::work& tx) {
    tx.exec_params("SELECT pg_advisory_xact_lock($1)", kSchemaLockKey);
    tx.exec(
        "CREATE TABLE IF NOT EXISTS orbitlab_schema (version integer PRIMARY KEY,"
        " readable_by integer NOT NULL, description text NOT NULL,"
        " applied_at timestamptz NOT NULL DEFAULT now())");
    const pqxx::row top = tx.exec1("SELECT coalesce(max(version), 0) FROM orbitlab_schema");
    const int stored = top[0].as<int>();
    if (stored > known) {
      const pqxx::row row = tx.exec_params1("SELECT readable_by FROM orbitlab_schema WHERE version = $1", stored);
      const int readable_by = row[0].as<int>();
      if (readable_by > known) {
        throw StoreError("the database's orbitlab schema is at version " + std::to_string(stored) +
                         ", which servers of schema " + std::to_string(readable_by) +
                         " or newer can use; this server knows up to " + std::to_string(known));
      }
      spdlog::info("store schema {} (newer than this server's {}, still usable by it)", stored, known);
      return;
    }
    for (const SchemaMigration& m : migrations_) {
      if (m.version <= stored) continue;
      spdlog::info("store schema: applying version {} ({})", m.version, m.description);
      tx.exec(m.sql);
      tx.exec_params("INSERT INTO orbitlab_schema (version, readable_by, description) VALUES ($1, $2, $3)",
                     m.version, m.readable_by, m.description);
    }
  });
}

int PostgresJobStore::current_schema_version() { return kCurrentVersion; }

int PostgresJobStore::known_schema_version() const { return migrations_.back().version; }

int PostgresJobStore::schema_version() {
  return transact("schema version", [&](pqxx::work& tx) {
    return tx.exec1("SELECT coalesce(max(version), 0) FROM orbitlab_schema")[0].as<int>();
  });
}

void PostgresJobStore::insert_job(const v1::Job& job) {
  transact("insert", [&](pqxx::work& tx) {
    tx.exec_params("INSERT INTO jobs (id, tenant, state, job) VALUES ($1, $2, $3, $4)", job.id(), job.tenant(),
                   static_cast<int>(job.state()), bytes_param(serialize(job)));
  });
}

namespace {
// Throws LeaseLost unless `token` is the job's unexpired lease. FOR SHARE holds the lease row
// until the write commits: a reaper or a re-claim waits for it, and a write that comes after
// them finds no row.
void check_lease(pqxx::work& tx, const std::string& id, std::int64_t token) {
  const pqxx::result lease = tx.exec_params(
      "SELECT 1 FROM leases WHERE job_id = $1 AND token = $2 AND expires_at > now() FOR SHARE", id, token);
  if (lease.empty()) {
    throw LeaseLost("the lease of job " + id + " (token " + std::to_string(token) +
                    ") has expired or passed to another run");
  }
}
}  // namespace

std::optional<ClaimedJob> PostgresJobStore::claim_job(const ClaimRules& rules) {
  return transact("claim", [&](pqxx::work& tx) -> std::optional<ClaimedJob> {
    const int cap = static_cast<int>(rules.max_running_per_tenant);
    const pqxx::result next = tx.exec_params(
        "SELECT j.id, j.job, j.tenant FROM jobs j LEFT JOIN tenants t ON t.tenant = j.tenant"
        " WHERE j.state = 1 AND ($1 = 0 OR (SELECT count(*) FROM jobs r"
        "   WHERE r.tenant = j.tenant AND r.state = 2) < $1)"
        " ORDER BY (SELECT count(*) FROM jobs r WHERE r.tenant = j.tenant AND r.state = 2),"
        "   coalesce(t.last_claim, 0), j.seq"
        " LIMIT 1 FOR UPDATE OF j SKIP LOCKED",
        cap);
    if (next.empty()) return std::nullopt;
    ClaimedJob claimed{parse_job(next[0][1]), 0};
    const std::string tenant = next[0][2].as<std::string>();
    tx.exec_params("INSERT INTO tenants (tenant) VALUES ($1) ON CONFLICT DO NOTHING", tenant);
    // The tenant's row, locked until the claim commits: claims for one tenant take turns.
    tx.exec_params1("SELECT last_claim FROM tenants WHERE tenant = $1 FOR UPDATE", tenant);
    if (cap > 0) {
      // Counted again under the tenant's row lock: two replicas claiming for one tenant at once
      // would otherwise both see room for one more.
      const int running = tx.exec_params1("SELECT count(*) FROM jobs WHERE tenant = $1 AND state = 2", tenant)[0].as<int>();
      if (running >= cap) return std::nullopt;  // rolled back: the job stays QUEUED
    }
    claimed.token = tx.exec1("SELECT nextval('lease_tokens')")[0].as<std::int64_t>();
    v1::Job& job = claimed.job;
    store_rules::mark_claimed(job, now_ms());
    tx.exec_params("UPDATE jobs SET state = 2, job = $1, run_token = $2, cancel_requested = false WHERE id = $3",
                   bytes_param(serialize(job)), claimed.token, job.id());
    tx.exec_params(
        "INSERT INTO leases (job_id, owner, token, expires_at) VALUES ($1, $2, $3, now() + $4 * interval '1 millisecond')"
        " ON CONFLICT (job_id) DO UPDATE SET owner = excluded.owner, token = excluded.token,"
        " expires_at = excluded.expires_at",
        job.id(), rules.owner, claimed.token, static_cast<std::int64_t>(rules.lease.count()));
    tx.exec_params("UPDATE tenants SET last_claim = $1 WHERE tenant = $2", claimed.token, tenant);
    tx.exec_params("DELETE FROM result_chunks WHERE job_id = $1", job.id());  // an earlier attempt's
    return claimed;
  });
}

LeaseStatus PostgresJobStore::renew_leases(const std::string& owner, const std::vector<std::int64_t>& tokens,
                                           std::chrono::milliseconds lease) {
  LeaseStatus status;
  if (tokens.empty()) return status;
  std::string array = "{";
  for (std::size_t k = 0; k < tokens.size(); ++k) array += (k ? "," : "") + std::to_string(tokens[k]);
  array += "}";
  return transact("renew", [&](pqxx::work& tx) {
    if (lease.count() > 0) {
      tx.exec_params(
          "UPDATE leases SET expires_at = now() + $1 * interval '1 millisecond'"
          " WHERE owner = $2 AND token = ANY($3::bigint[]) AND expires_at > now()",
          static_cast<std::int64_t>(lease.count()), owner, array);
    }
    for (const auto& row : tx.exec_params(
             "SELECT l.token, j.cancel_requested FROM leases l JOIN jobs j ON j.id = l.job_id"
             " WHERE l.owner = $1 AND l.token = ANY($2::bigint[]) AND l.expires_at > now() AND j.run_token = l.token"
             " ORDER BY l.token",
             owner, array)) {
      status.held.push_back(row[0].as<std::int64_t>());
      if (row[1].as<bool>()) status.cancel_requested.push_back(row[0].as<std::int64_t>());
    }
    return status;
  });
}

std::vector<ReapedJob> PostgresJobStore::reap_expired(std::uint32_t max_attempts) {
  return transact("reap", [&](pqxx::work& tx) {
    // SKIP LOCKED: replicas reaping at once share the work instead of queueing on each other.
    const pqxx::result expired = tx.exec(
        "SELECT j.job, j.cancel_requested FROM jobs j LEFT JOIN leases l"
        " ON l.job_id = j.id AND l.token = j.run_token"
        " WHERE j.state = 2 AND (l.job_id IS NULL OR l.expires_at <= now())"
        " ORDER BY j.seq FOR UPDATE OF j SKIP LOCKED");
    std::vector<ReapedJob> reaped;
    for (const auto& row : expired) {
      v1::Job job = parse_job(row[0]);
      store_rules::mark_reaped(job, row[1].as<bool>(), max_attempts, now_ms());
      // The lease row first: a fenced write in flight holds it (FOR SHARE) and is waited for.
      tx.exec_params("DELETE FROM leases WHERE job_id = $1", job.id());
      tx.exec_params("UPDATE jobs SET state = $1, job = $2, run_token = 0, cancel_requested = false WHERE id = $3",
                     static_cast<int>(job.state()), bytes_param(serialize(job)), job.id());
      tx.exec_params("DELETE FROM result_chunks WHERE job_id = $1", job.id());
      reaped.push_back({job.id(), job.state(), job.attempt()});
    }
    return reaped;
  });
}

std::optional<CancelRequest> PostgresJobStore::request_cancel(const std::string& id, const std::string& reason) {
  return transact("cancel", [&](pqxx::work& tx) -> std::optional<CancelRequest> {
    const pqxx::result found = tx.exec_params("SELECT job FROM jobs WHERE id = $1 FOR UPDATE", id);
    if (found.empty()) return std::nullopt;
    CancelRequest request{parse_job(found[0][0]), CancelRequest::Outcome::kAlreadyFinished};
    v1::Job& job = request.job;
    if (job.state() == v1::JOB_STATE_QUEUED) {
      job.set_state(v1::JOB_STATE_CANCELLED);
      job.set_error(reason);
      job.set_finished_unix_ms(now_ms());
      tx.exec_params("UPDATE jobs SET state = $1, job = $2 WHERE id = $3", static_cast<int>(job.state()),
                     bytes_param(serialize(job)), id);
      request.outcome = CancelRequest::Outcome::kCancelled;
    } else if (job.state() == v1::JOB_STATE_RUNNING) {
      tx.exec_params("UPDATE jobs SET cancel_requested = true WHERE id = $1", id);
      request.outcome = CancelRequest::Outcome::kFlagged;
    }
    return request;
  });
}

std::int64_t PostgresJobStore::count_queued(const std::optional<std::string>& tenant) {
  return transact("count", [&](pqxx::work& tx) {
    const pqxx::row row = tenant ? tx.exec_params1("SELECT count(*) FROM jobs WHERE state = 1 AND tenant = $1", *tenant)
                                 : tx.exec1("SELECT count(*) FROM jobs WHERE state = 1");
    return row[0].as<std::int64_t>();
  });
}

void PostgresJobStore::update_run(const v1::Job& job, std::int64_t token) {
  transact("progress", [&](pqxx::work& tx) {
    check_lease(tx, job.id(), token);
    tx.exec_params("UPDATE jobs SET job = $1 WHERE id = $2 AND run_token = $3", bytes_param(serialize(job)),
                   job.id(), token);
  });
}

void PostgresJobStore::append_samples(const std::string& id, std::int64_t token, std::int64_t first_index,
                                      const std::vector<v1::Sample>& samples) {
  if (samples.empty()) return;
  const std::string bytes = store_rules::encode_chunk(samples.data(), samples.size());
  transact("append samples", [&](pqxx::work& tx) {
    check_lease(tx, id, token);
    tx.exec_params("INSERT INTO result_chunks (job_id, first_index, count, token, samples) VALUES ($1, $2, $3, $4, $5)",
                   id, first_index, static_cast<int>(samples.size()), token, bytes_param(bytes));
  });
}

void PostgresJobStore::finish_run(const v1::Job& job, std::int64_t token, const v1::Result* result) {
  const std::string result_bytes = result ? serialize(*result) : std::string();
  transact("finish", [&](pqxx::work& tx) {
    check_lease(tx, job.id(), token);
    if (result) {
      tx.exec_params(
          "INSERT INTO results (job_id, result) VALUES ($1, $2) ON CONFLICT (job_id) DO UPDATE SET result = excluded.result",
          job.id(), bytes_param(result_bytes));
    } else {
      tx.exec_params("DELETE FROM result_chunks WHERE job_id = $1", job.id());
    }
    tx.exec_params("UPDATE jobs SET state = $1, job = $2, run_token = 0, cancel_requested = false WHERE id = $3",
                   static_cast<int>(job.state()), bytes_param(serialize(job)), job.id());
    tx.exec_params("DELETE FROM leases WHERE job_id = $1", job.id());
  });
}

bool PostgresJobStore::import_job(const v1::Job& job, const std::optional<v1::Result>& header,
                                  const std::function<std::vector<v1::Sample>(std::int64_t from)>& next_samples) {
  return transact("import", [&](pqxx::work& tx) {
    const pqxx::result inserted = tx.exec_params(
        "INSERT INTO jobs (id, tenant, state, job) VALUES ($1, $2, $3, $4) ON CONFLICT (id) DO NOTHING RETURNING seq",
        job.id(), job.tenant(), static_cast<int>(job.state()), bytes_param(serialize(job)));
    if (inserted.empty()) return false;
    tx.exec_params("INSERT INTO tenants (tenant) VALUES ($1) ON CONFLICT DO NOTHING", job.tenant());
    for (std::int64_t from = 0;;) {
      const std::vector<v1::Sample> page = next_samples(from);
      if (page.empty()) break;
      // Chunks of the size a run writes.
      for (std::size_t k = 0; k < page.size(); k += 1024) {
        const std::size_t end = std::min(page.size(), k + 1024);
        tx.exec_params("INSERT INTO result_chunks (job_id, first_index, count, token, samples) VALUES ($1, $2, $3, 0, $4)",
                       job.id(), from + static_cast<std::int64_t>(k), static_cast<int>(end - k),
                       bytes_param(store_rules::encode_chunk(page.data() + k, end - k)));
      }
      from += static_cast<std::int64_t>(page.size());
    }
    if (header) {
      tx.exec_params("INSERT INTO results (job_id, result) VALUES ($1, $2)", job.id(), bytes_param(serialize(*header)));
    }
    return true;
  });
}

std::vector<v1::Sample> PostgresJobStore::read_samples(const std::string& id, std::int64_t from, std::int64_t max_count) {
  std::vector<v1::Sample> out;
  if (max_count <= 0) return out;
  return transact("read samples", [&](pqxx::work& tx) {
    // The chunks overlapping [from, from + max_count): a bounded page, since libpq holds a whole
    // result set in memory.
    const pqxx::result chunks = tx.exec_params(
        "SELECT first_index, samples FROM result_chunks WHERE job_id = $1 AND first_index + count > $2"
        " AND first_index < $2 + $3 ORDER BY first_index",
        id, from, max_count);
    std::int64_t next = from;
    for (const auto& row : chunks) {
      if (!store_rules::continue_from_chunk(bytes_of(row[1]), row[0].as<std::int64_t>(), from + max_count, next, out, id)) break;
    }
    return std::move(out);
  });
}

std::int64_t PostgresJobStore::count_samples(const std::string& id) {
  return transact("count samples", [&](pqxx::work& tx) {
    return tx.exec_params1("SELECT coalesce(sum(count), 0) FROM result_chunks WHERE job_id = $1", id)[0].as<std::int64_t>();
  });
}

std::optional<v1::Job> PostgresJobStore::get_job(const std::string& id) {
  return transact("get job", [&](pqxx::work& tx) -> std::optional<v1::Job> {
    const pqxx::result found = tx.exec_params("SELECT job FROM jobs WHERE id = $1", id);
    if (found.empty()) return std::nullopt;
    return parse_job(found[0][0]);
  });
}

std::optional<v1::Result> PostgresJobStore::get_result_header(const std::string& id) {
  return transact("get result", [&](pqxx::work& tx) -> std::optional<v1::Result> {
    const pqxx::result found = tx.exec_params("SELECT result FROM results WHERE job_id = $1", id);
    if (found.empty()) return std::nullopt;
    v1::Result result;
    if (!result.ParseFromString(bytes_of(found[0][0]))) {
      throw StoreError("job store holds an unreadable result for " + id);
    }
    return result;
  });
}

std::optional<v1::Result> PostgresJobStore::get_result(const std::string& id) {
  std::optional<v1::Result> result = get_result_header(id);
  if (!result) return result;
  // Page by page (a bounded number of chunks per query), then the header's own samples.
  google::protobuf::RepeatedPtrField<v1::Sample> inline_samples;
  inline_samples.Swap(result->mutable_samples());
  constexpr std::int64_t kPage = 16 * 1024;
  for (std::int64_t from = 0;;) {
    std::vector<v1::Sample> page = read_samples(id, from, kPage);
    for (auto& s : page) *result->add_samples() = std::move(s);
    from += static_cast<std::int64_t>(page.size());
    if (static_cast<std::int64_t>(page.size()) < kPage) break;
  }
  for (auto& s : inline_samples) *result->add_samples() = std::move(s);
  return result;
}

JobPage PostgresJobStore::list_jobs(v1::JobState state, int page_size, const std::string& page_token,
                                    const std::optional<std::string>& tenant) {
  const std::int64_t before = store_rules::parse_page_token(page_token);
  return transact("list", [&](pqxx::work& tx) {
    const bool all = state == v1::JOB_STATE_UNSPECIFIED;
    std::string sql = "SELECT seq, job FROM jobs WHERE seq < $1";
    if (!all) sql += " AND state = $3";
    if (tenant) sql += all ? " AND tenant = $3" : " AND tenant = $4";
    sql += " ORDER BY seq DESC LIMIT $2";
    const std::int64_t limit = static_cast<std::int64_t>(page_size) + 1;
    pqxx::result rows;
    if (all && !tenant) rows = tx.exec_params(sql, before, limit);
    else if (all) rows = tx.exec_params(sql, before, limit, *tenant);
    else if (!tenant) rows = tx.exec_params(sql, before, limit, static_cast<int>(state));
    else rows = tx.exec_params(sql, before, limit, static_cast<int>(state), *tenant);
    JobPage page;
    std::int64_t last_seq = 0;
    for (const auto& row : rows) {
      if (static_cast<int>(page.jobs.size()) == page_size) {
        page.next_page_token = std::to_string(last_seq);
        break;
      }
      last_seq = row[0].as<std::int64_t>();
      page.jobs.push_back(parse_job(row[1]));
    }
    return page;
  });
}

std::vector<v1::Job> PostgresJobStore::jobs_in_state(v1::JobState state) {
  return transact("jobs in state", [&](pqxx::work& tx) {
    std::vector<v1::Job> jobs;
    for (const auto& row : tx.exec_params("SELECT job FROM jobs WHERE state = $1 ORDER BY seq", static_cast<int>(state))) {
      jobs.push_back(parse_job(row[0]));
    }
    return jobs;
  });
}

std::map<v1::JobState, std::int64_t> PostgresJobStore::count_by_state() {
  return transact("count by state", [&](pqxx::work& tx) {
    std::map<v1::JobState, std::int64_t> counts;
    for (const auto& row : tx.exec("SELECT state, count(*) FROM jobs GROUP BY state")) {
      counts[static_cast<v1::JobState>(row[0].as<int>())] = row[1].as<std::int64_t>();
    }
    return counts;
  });
}

}  // namespace orbitlab::server
