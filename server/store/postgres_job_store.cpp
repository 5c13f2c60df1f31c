#include "server/store/postgres_job_store.h"

#include <spdlog/spdlog.h>

#include <pqxx/pqxx>

#include <algorithm>
#include <set>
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
    // Units (#16). readable_by 2: a release of schema 1 beside it would run a campaign whole
    // while others run its units, and reap a campaign whose units run (it has no job lease).
    {2, 2, "jobs run as units: units with their leases, units' outputs, the jobs' unit counts",
     R"sql(
ALTER TABLE jobs ADD COLUMN unit_count integer NOT NULL DEFAULT 0;
ALTER TABLE jobs ADD COLUMN units_done integer NOT NULL DEFAULT 0;
ALTER TABLE jobs ADD COLUMN unit_weight_total double precision NOT NULL DEFAULT 0;
ALTER TABLE jobs ADD COLUMN unit_weight_done double precision NOT NULL DEFAULT 0;
CREATE INDEX jobs_queue_by_tenant ON jobs (tenant, state, seq);
CREATE TABLE units (
  job_id text NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
  unit integer NOT NULL,
  tenant text NOT NULL,
  job_seq bigint NOT NULL,
  state smallint NOT NULL,
  attempt integer NOT NULL DEFAULT 0,
  weight double precision NOT NULL,
  owner text NOT NULL DEFAULT '',
  token bigint NOT NULL DEFAULT 0,
  expires_at timestamptz NOT NULL DEFAULT '-infinity',
  PRIMARY KEY (job_id, unit)
);
CREATE INDEX units_queue ON units (tenant, state, job_seq, unit);
CREATE INDEX units_running ON units (token) WHERE state = 2;
CREATE TABLE unit_outputs (
  job_id text NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
  unit integer NOT NULL,
  ordinal integer NOT NULL,
  output bytea NOT NULL,
  keep_until timestamptz,
  PRIMARY KEY (job_id, unit)
);
CREATE INDEX unit_outputs_in_commit_order ON unit_outputs (job_id, ordinal);
CREATE INDEX unit_outputs_retired ON unit_outputs (keep_until) WHERE keep_until IS NOT NULL;
INSERT INTO tenants (tenant) SELECT DISTINCT tenant FROM jobs ON CONFLICT DO NOTHING;
)sql"},
    // What lists filter on and retention looks for (#19). Adds only: readable_by stays 2. Jobs
    // written before have kind NULL and are filled from their records by the first server of
    // this schema (fill_listing_columns); "C" so a name prefix is a bytewise range of the index.
    {3, 2, "jobs' kind, name and end beside them (filters, retention); once-per-period tasks",
     R"sql(
ALTER TABLE jobs ADD COLUMN kind text COLLATE "C";
ALTER TABLE jobs ADD COLUMN name text COLLATE "C";
ALTER TABLE jobs ADD COLUMN finished_ms bigint NOT NULL DEFAULT 0;
CREATE INDEX jobs_by_kind ON jobs (kind, seq);
CREATE INDEX jobs_by_name ON jobs (name, seq);
CREATE INDEX jobs_by_finish ON jobs (finished_ms) WHERE finished_ms > 0;
CREATE INDEX jobs_unlisted ON jobs (seq) WHERE kind IS NULL;
CREATE TABLE periodic_tasks (
  task text PRIMARY KEY,
  owner text NOT NULL,
  due_at timestamptz NOT NULL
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

PostgresJobStore::~PostgresJobStore() {
  {
    std::lock_guard lock(listener_mutex_);
    listener_stop_ = true;
  }
  listener_wake_.notify_all();
  if (listener_.joinable()) listener_.join();
}

namespace {
class ChangeReceiver final : public pqxx::notification_receiver {
 public:
  ChangeReceiver(pqxx::connection_base& c, std::function<void(const std::string&)> on_change)
      : pqxx::notification_receiver(c, "orbitlab_changes"), on_change_(std::move(on_change)) {}
  void operator()(const std::string& payload, int) override { on_change_(payload); }

 private:
  std::function<void(const std::string&)> on_change_;
};
}  // namespace

void PostgresJobStore::listen_loop() {
  const auto stopping = [&] {
    std::lock_guard lock(listener_mutex_);
    return listener_stop_;
  };
  bool told = false;  // the failure was logged (once per outage)
  while (!stopping()) {
    try {
      pqxx::connection connection(connection_string_);
      ChangeReceiver receiver(connection, [this](const std::string& key) { note_change(key); });
      // Whatever was announced while this replica was not listening: waiters look again.
      note_change(kQueue);
      told = false;
      while (!stopping()) connection.await_notification(0, 200000);  // 0.2 s: to notice the stop
    } catch (const std::exception& e) {
      if (!told) spdlog::warn("store: not listening for other replicas' changes ({}); retrying", one_line(e.what()));
      told = true;
      std::unique_lock lock(listener_mutex_);
      listener_wake_.wait_for(lock, std::chrono::seconds(1), [&] { return listener_stop_; });
    }
  }
}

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
  // A deadlock between two claimers' row locks (PostgreSQL ends one transaction to break it):
  // the loser runs again. Lock order is units, then jobs, to make this rare.
  for (int attempt = 1;; ++attempt) {
    try {
      return transact_once(what, work);
    } catch (const pqxx::transaction_rollback& e) {
      if (attempt >= 5) throw StoreError(std::string("job store ") + what + " failed: " + one_line(e.what()));
    }
  }
}

template <typename Work>
auto PostgresJobStore::transact_once(const char* what, Work& work) {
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
  } catch (const pqxx::transaction_rollback&) {
    throw;  // transact runs it again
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
  fill_listing_columns();
  if (options_.listen) listener_ = std::thread([this] { listen_loop(); });
}

void PostgresJobStore::fill_listing_columns() {
  if (known_schema_version() < 3) return;
  for (;;) {
    const std::size_t filled = transact("fill listing columns", [&](pqxx::work& tx) {
      // Rows an older release inserted, or finished (its writes leave finished_ms at 0).
      const pqxx::result rows = tx.exec(
          "SELECT id, job FROM jobs WHERE kind IS NULL OR (finished_ms = 0 AND state IN (3, 4, 5))"
          " ORDER BY seq LIMIT 500 FOR UPDATE SKIP LOCKED");
      for (const auto& row : rows) {
        const v1::Job job = parse_job(row[1]);
        tx.exec_params("UPDATE jobs SET kind = $1, name = $2, finished_ms = $3 WHERE id = $4", job.kind(),
                       job.spec().name(), store_rules::finished_ms_column(job), job.id());
      }
      return rows.size();
    });
    if (filled < 500) return;
  }
}

int PostgresJobStore::current_schema_version() { return kCurrentVersion; }

int PostgresJobStore::known_schema_version() const { return migrations_.back().version; }

int PostgresJobStore::schema_version() {
  return transact("schema version", [&](pqxx::work& tx) {
    return tx.exec1("SELECT coalesce(max(version), 0) FROM orbitlab_schema")[0].as<int>();
  });
}

namespace {
// A PostgreSQL array literal of numbers, for `= ANY($n::bigint[])` and unnest.
template <typename Number>
std::string array_literal(const std::vector<Number>& values) {
  std::string out = "{";
  char buffer[32];
  for (std::size_t k = 0; k < values.size(); ++k) {
    if constexpr (std::is_floating_point_v<Number>) {
      std::snprintf(buffer, sizeof buffer, "%.17g", values[k]);
    } else {
      std::snprintf(buffer, sizeof buffer, "%lld", static_cast<long long>(values[k]));
    }
    out += (k ? "," : "");
    out += buffer;
  }
  return out + "}";
}
}  // namespace

namespace {
// Tells every replica listening (listen_loop) that `key` (a job id, or JobStore::kQueue) changed,
// when the transaction commits; `keys` collects them for this process's own waiters.
void announce(pqxx::work& tx, std::set<std::string>& keys, const std::string& key) {
  tx.exec_params("SELECT pg_notify('orbitlab_changes', $1)", key);
  keys.insert(key);
}
}  // namespace

void PostgresJobStore::note_changes(const std::set<std::string>& keys) {
  for (const auto& key : keys) note_change(key);
}

void PostgresJobStore::insert_job(const v1::Job& job) { insert_job_as_units(job, {}); }

void PostgresJobStore::insert_job_as_units(const v1::Job& job, const std::vector<double>& unit_weights) {
  double total = 0;
  for (const double w : unit_weights) total += w;
  const std::string weights = array_literal(unit_weights);
  std::set<std::string> changed;
  transact("insert", [&](pqxx::work& tx) {
    announce(tx, changed, kQueue);
    announce(tx, changed, job.id());
    const pqxx::row seq = tx.exec_params1(
        "INSERT INTO jobs (id, tenant, state, job, unit_count, unit_weight_total, kind, name, finished_ms)"
        " VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9) RETURNING seq",
        job.id(), job.tenant(), static_cast<int>(job.state()), bytes_param(serialize(job)),
        static_cast<int>(unit_weights.size()), total, job.kind(), job.spec().name(), store_rules::finished_ms_column(job));
    tx.exec_params("INSERT INTO tenants (tenant) VALUES ($1) ON CONFLICT DO NOTHING", job.tenant());
    if (!unit_weights.empty()) {
      tx.exec_params(
          "INSERT INTO units (job_id, unit, tenant, job_seq, state, weight)"
          " SELECT $1, k - 1, $2, $3, 1, w FROM unnest($4::float8[]) WITH ORDINALITY AS t (w, k)",
          job.id(), job.tenant(), seq[0].as<std::int64_t>(), weights);
    }
  });
  note_changes(changed);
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
  std::set<std::string> changed;
  auto claim = transact("claim", [&](pqxx::work& tx) -> std::optional<ClaimedJob> {
    const int cap = static_cast<int>(rules.max_running_per_tenant);
    // Tenants in turn order: fewest running (jobs held and units), served longest ago, oldest
    // queued work first. Correlated index probes on the small tenants table: a claim costs the
    // same with 10 000 units queued as with one.
    const pqxx::result turns = tx.exec_params(
        "SELECT tenant, oldest FROM (SELECT t.tenant, t.last_claim,"
        " (SELECT count(*) FROM jobs r WHERE r.tenant = t.tenant AND r.state = 2 AND r.run_token <> 0)"
        " + (SELECT count(*) FROM units r WHERE r.tenant = t.tenant AND r.state = 2) AS running,"
        " LEAST((SELECT min(seq) FROM jobs j WHERE j.tenant = t.tenant AND j.state = 1 AND j.units_done = j.unit_count),"
        "       (SELECT min(job_seq) FROM units u WHERE u.tenant = t.tenant AND u.state = 1)) AS oldest"
        " FROM tenants t) x WHERE oldest IS NOT NULL AND ($1 = 0 OR running < $1)"
        " ORDER BY running, last_claim, oldest",
        cap);
    for (pqxx::result::size_type k = 0; k < turns.size(); ++k) {
      const std::string tenant = turns[k][0].as<std::string>();
      // The tenant's row, locked until the claim commits: claims for one tenant take turns. Only
      // the first is waited for (nothing else is held then, so no deadlock); a tenant another
      // claimer is serving is passed for the next.
      const pqxx::result locked = tx.exec_params(
          k == 0 ? "SELECT 1 FROM tenants WHERE tenant = $1 FOR UPDATE"
                 : "SELECT 1 FROM tenants WHERE tenant = $1 FOR UPDATE SKIP LOCKED",
          tenant);
      if (locked.empty()) continue;
      if (cap > 0) {
        // Counted again under the lock: two claimers for one tenant would both see room.
        const int running = tx.exec_params1(
            "SELECT (SELECT count(*) FROM jobs WHERE tenant = $1 AND state = 2 AND run_token <> 0)"
            " + (SELECT count(*) FROM units WHERE tenant = $1 AND state = 2)",
            tenant)[0].as<int>();
        if (running >= cap) continue;
      }
      const pqxx::result job = tx.exec_params(
          "SELECT id, job, unit_count, seq FROM jobs WHERE tenant = $1 AND state = 1 AND units_done = unit_count"
          " ORDER BY seq LIMIT 1 FOR UPDATE SKIP LOCKED",
          tenant);
      const pqxx::result unit = tx.exec_params(
          "SELECT job_id, unit, attempt, job_seq FROM units WHERE tenant = $1 AND state = 1"
          " ORDER BY job_seq, unit LIMIT 1 FOR UPDATE SKIP LOCKED",
          tenant);
      if (job.empty() && unit.empty()) continue;
      ClaimedJob claimed;
      claimed.token = tx.exec1("SELECT nextval('lease_tokens')")[0].as<std::int64_t>();
      const auto lease_ms = static_cast<std::int64_t>(rules.lease.count());
      if (!job.empty() && (unit.empty() || job[0][3].as<std::int64_t>() < unit[0][3].as<std::int64_t>())) {
        claimed.job = parse_job(job[0][1]);
        claimed.merge = job[0][2].as<int>() > 0;
        store_rules::mark_claimed(claimed.job, now_ms());
        tx.exec_params("UPDATE jobs SET state = 2, job = $1, run_token = $2, cancel_requested = false WHERE id = $3",
                       bytes_param(serialize(claimed.job)), claimed.token, claimed.job.id());
        tx.exec_params(
            "INSERT INTO leases (job_id, owner, token, expires_at) VALUES ($1, $2, $3, now() + $4 * interval '1 millisecond')"
            " ON CONFLICT (job_id) DO UPDATE SET owner = excluded.owner, token = excluded.token,"
            " expires_at = excluded.expires_at",
            claimed.job.id(), rules.owner, claimed.token, lease_ms);
        tx.exec_params("DELETE FROM result_chunks WHERE job_id = $1", claimed.job.id());  // an earlier attempt's
      } else {
        const std::string id = unit[0][0].as<std::string>();
        claimed.unit = unit[0][1].as<int>();
        claimed.unit_attempt = unit[0][2].as<std::uint32_t>() + 1;
        tx.exec_params(
            "UPDATE units SET state = 2, attempt = $1, owner = $2, token = $3,"
            " expires_at = now() + $4 * interval '1 millisecond' WHERE job_id = $5 AND unit = $6",
            static_cast<std::int64_t>(claimed.unit_attempt), rules.owner, claimed.token, lease_ms, id, claimed.unit);
        const pqxx::row row = tx.exec_params1("SELECT job, state FROM jobs WHERE id = $1", id);
        claimed.job = parse_job(row[0]);
        if (row[1].as<int>() == v1::JOB_STATE_QUEUED) {  // its first unit: the job starts
          store_rules::mark_claimed(claimed.job, now_ms());
          tx.exec_params("UPDATE jobs SET state = 2, job = $1 WHERE id = $2 AND state = 1",
                         bytes_param(serialize(claimed.job)), id);
        }
      }
      tx.exec_params("UPDATE tenants SET last_claim = $1 WHERE tenant = $2", claimed.token, tenant);
      announce(tx, changed, claimed.job.id());
      return claimed;
    }
    return std::nullopt;
  });
  note_changes(changed);
  return claim;
}

LeaseStatus PostgresJobStore::renew_leases(const std::string& owner, const std::vector<std::int64_t>& tokens,
                                           std::chrono::milliseconds lease) {
  if (tokens.empty()) return {};
  const std::string array = array_literal(tokens);
  return transact("renew", [&](pqxx::work& tx) {
    LeaseStatus status;
    if (lease.count() > 0) {
      const auto lease_ms = static_cast<std::int64_t>(lease.count());
      tx.exec_params(
          "UPDATE leases SET expires_at = now() + $1 * interval '1 millisecond'"
          " WHERE owner = $2 AND token = ANY($3::bigint[]) AND expires_at > now()",
          lease_ms, owner, array);
      tx.exec_params(
          "UPDATE units SET expires_at = now() + $1 * interval '1 millisecond'"
          " WHERE token = ANY($3::bigint[]) AND state = 2 AND owner = $2 AND expires_at > now()",
          lease_ms, owner, array);
    }
    // A unit's lease is held while its row is (a cancelled or failed job has no units left).
    for (const auto& row : tx.exec_params(
             "SELECT l.token, j.cancel_requested FROM leases l JOIN jobs j ON j.id = l.job_id"
             " WHERE l.owner = $1 AND l.token = ANY($2::bigint[]) AND l.expires_at > now() AND j.run_token = l.token"
             " UNION ALL SELECT token, false FROM units"
             " WHERE token = ANY($2::bigint[]) AND state = 2 AND owner = $1 AND expires_at > now()"
             " ORDER BY 1",
             owner, array)) {
      status.held.push_back(row[0].as<std::int64_t>());
      if (row[1].as<bool>()) status.cancel_requested.push_back(row[0].as<std::int64_t>());
    }
    return status;
  });
}

namespace {
void delete_units(pqxx::work& tx, const std::string& id) {
  tx.exec_params("DELETE FROM units WHERE job_id = $1", id);
  tx.exec_params(
      "UPDATE unit_outputs SET keep_until = now() + $2 * interval '1 millisecond' WHERE job_id = $1 AND keep_until IS NULL",
      id, static_cast<std::int64_t>(store_rules::kUnitOutputsKept.count()));
}

// Locks the unit's row; LeaseLost unless `unit` holds its unexpired lease. Returns its weight.
double check_unit_lease(pqxx::work& tx, const ClaimedJob& unit) {
  const pqxx::result lease = tx.exec_params(
      "SELECT weight FROM units WHERE job_id = $1 AND unit = $2 AND token = $3 AND state = 2 AND expires_at > now()"
      " FOR UPDATE",
      unit.job.id(), unit.unit, unit.token);
  if (lease.empty()) {
    throw LeaseLost("the lease of unit " + std::to_string(unit.unit) + " of job " + unit.job.id() + " (token " +
                    std::to_string(unit.token) + ") has expired, passed to another run, or its job ended");
  }
  return lease[0][0].as<double>();
}
}  // namespace

std::vector<ReapedJob> PostgresJobStore::reap_expired(std::uint32_t max_attempts) {
  std::set<std::string> changed;
  auto all = transact("reap", [&](pqxx::work& tx) {
    // SKIP LOCKED: replicas reaping at once share the work instead of queueing on each other.
    const pqxx::result expired = tx.exec(
        "SELECT j.job, j.cancel_requested FROM jobs j LEFT JOIN leases l"
        " ON l.job_id = j.id AND l.token = j.run_token"
        " WHERE j.state = 2 AND (j.unit_count = 0 OR j.run_token <> 0)"  // not while its units run
        " AND (l.job_id IS NULL OR l.expires_at <= now())"
        " ORDER BY j.seq FOR UPDATE OF j SKIP LOCKED");
    std::vector<ReapedJob> reaped;
    for (const auto& row : expired) {
      v1::Job job = parse_job(row[0]);
      store_rules::mark_reaped(job, row[1].as<bool>(), max_attempts, now_ms());
      // The lease row first: a fenced write in flight holds it (FOR SHARE) and is waited for.
      tx.exec_params("DELETE FROM leases WHERE job_id = $1", job.id());
      tx.exec_params(
          "UPDATE jobs SET state = $1, job = $2, run_token = 0, cancel_requested = false, finished_ms = $4 WHERE id = $3",
          static_cast<int>(job.state()), bytes_param(serialize(job)), job.id(), store_rules::finished_ms_column(job));
      tx.exec_params("DELETE FROM result_chunks WHERE job_id = $1", job.id());
      if (job.state() != v1::JOB_STATE_QUEUED) delete_units(tx, job.id());
      reaped.push_back({job.id(), job.state(), job.attempt()});
    }
    tx.exec("DELETE FROM unit_outputs WHERE keep_until <= now()");
    // Units whose runner stopped answering: queued again alone, or the end of their job.
    for (const auto& row : tx.exec("SELECT job_id, unit, attempt FROM units WHERE state = 2 AND expires_at <= now()"
                                   " ORDER BY job_id, unit FOR UPDATE SKIP LOCKED")) {
      const std::string id = row[0].as<std::string>();
      const int unit = row[1].as<int>();
      const auto attempt = row[2].as<std::uint32_t>();
      if (attempt < max_attempts) {
        tx.exec_params("UPDATE units SET state = 1, owner = '', token = 0 WHERE job_id = $1 AND unit = $2", id, unit);
        reaped.push_back({id, v1::JOB_STATE_QUEUED, attempt, unit});
        continue;
      }
      const pqxx::result found = tx.exec_params("SELECT job FROM jobs WHERE id = $1 FOR UPDATE", id);
      if (found.empty()) continue;
      v1::Job job = parse_job(found[0][0]);
      store_rules::mark_unit_failed(job, store_rules::unit_interrupted_reason(unit, attempt), now_ms());
      tx.exec_params("UPDATE jobs SET state = $1, job = $2, finished_ms = $4 WHERE id = $3", static_cast<int>(job.state()),
                     bytes_param(serialize(job)), id, store_rules::finished_ms_column(job));
      delete_units(tx, id);
      reaped.push_back({id, v1::JOB_STATE_FAILED, attempt, unit});
    }
    for (const ReapedJob& r : reaped) {
      announce(tx, changed, r.id);
      if (r.state == v1::JOB_STATE_QUEUED) announce(tx, changed, kQueue);
    }
    return reaped;
  });
  note_changes(changed);
  return all;
}


std::optional<ClaimedJob> PostgresJobStore::commit_unit(const ClaimedJob& unit, const std::string& output,
                                                        const ClaimRules& merge_rules) {
  std::set<std::string> changed;
  auto merge_claim = transact("commit unit", [&](pqxx::work& tx) -> std::optional<ClaimedJob> {
    const double weight = check_unit_lease(tx, unit);
    tx.exec_params("UPDATE units SET state = 3, owner = '', expires_at = '-infinity' WHERE job_id = $1 AND unit = $2",
                   unit.job.id(), unit.unit);
    const pqxx::row row = tx.exec_params1(
        "UPDATE jobs SET units_done = units_done + 1, unit_weight_done = unit_weight_done + $2 WHERE id = $1"
        " RETURNING job, unit_count, units_done, unit_weight_done, unit_weight_total",
        unit.job.id(), weight);
    tx.exec_params(
        "INSERT INTO unit_outputs (job_id, unit, ordinal, output) VALUES ($1, $2, $3, $4)"
        " ON CONFLICT (job_id, unit) DO UPDATE SET ordinal = excluded.ordinal, output = excluded.output",
        unit.job.id(), unit.unit, row[2].as<int>(), bytes_param(output));
    v1::Job job = parse_job(row[0]);
    store_rules::mark_unit_committed(job, row[3].as<double>(), row[4].as<double>());
    std::optional<ClaimedJob> merge;
    if (row[2].as<int>() == row[1].as<int>()) {
      // The committer merges: the job's own lease, as a claim would give it.
      merge = ClaimedJob{job, tx.exec1("SELECT nextval('lease_tokens')")[0].as<std::int64_t>(), -1, 0, true};
      tx.exec_params(
          "INSERT INTO leases (job_id, owner, token, expires_at) VALUES ($1, $2, $3, now() + $4 * interval '1 millisecond')"
          " ON CONFLICT (job_id) DO UPDATE SET owner = excluded.owner, token = excluded.token,"
          " expires_at = excluded.expires_at",
          job.id(), merge_rules.owner, merge->token, static_cast<std::int64_t>(merge_rules.lease.count()));
    }
    tx.exec_params("UPDATE jobs SET job = $1, run_token = $2 WHERE id = $3", bytes_param(serialize(job)),
                   merge ? merge->token : 0, job.id());
    announce(tx, changed, job.id());
    return merge;
  });
  note_changes(changed);
  return merge_claim;
}

void PostgresJobStore::fail_unit(const ClaimedJob& unit, const std::string& reason) {
  std::set<std::string> changed;
  transact("fail unit", [&](pqxx::work& tx) {
    announce(tx, changed, unit.job.id());
    check_unit_lease(tx, unit);
    const pqxx::row row = tx.exec_params1("SELECT job FROM jobs WHERE id = $1 FOR UPDATE", unit.job.id());
    v1::Job job = parse_job(row[0]);
    store_rules::mark_unit_failed(job, reason, now_ms());
    tx.exec_params("UPDATE jobs SET state = $1, job = $2, finished_ms = $4 WHERE id = $3", static_cast<int>(job.state()),
                   bytes_param(serialize(job)), job.id(), store_rules::finished_ms_column(job));
    delete_units(tx, job.id());
  });
  note_changes(changed);
}

void PostgresJobStore::release_unit(const ClaimedJob& unit) {
  std::set<std::string> changed;
  transact("release unit", [&](pqxx::work& tx) {
    check_unit_lease(tx, unit);
    announce(tx, changed, kQueue);
    tx.exec_params(
        "UPDATE units SET state = 1, attempt = attempt - 1, owner = '', token = 0, expires_at = '-infinity'"
        " WHERE job_id = $1 AND unit = $2",
        unit.job.id(), unit.unit);
  });
  note_changes(changed);
}

std::vector<CommittedUnit> PostgresJobStore::committed_units(const std::string& id, std::int64_t after,
                                                             int max_count) {
  return transact("read committed units", [&](pqxx::work& tx) {
    std::vector<CommittedUnit> units;
    for (const auto& row : tx.exec_params("SELECT ordinal, unit, output FROM unit_outputs WHERE job_id = $1"
                                          " AND ordinal > $2 ORDER BY ordinal LIMIT $3",
                                          id, after, max_count)) {
      units.push_back({row[0].as<std::int64_t>(), row[1].as<int>(), bytes_of(row[2])});
    }
    return units;
  });
}

std::vector<std::string> PostgresJobStore::unit_outputs(const std::string& id) {
  return transact("read unit outputs", [&](pqxx::work& tx) {
    std::vector<std::string> outputs;
    for (const auto& row : tx.exec_params("SELECT output FROM unit_outputs WHERE job_id = $1 ORDER BY unit", id)) {
      outputs.push_back(bytes_of(row[0]));
    }
    return outputs;
  });
}

std::optional<CancelRequest> PostgresJobStore::request_cancel(const std::string& id, const std::string& reason) {
  std::set<std::string> changed;
  auto request = transact("cancel", [&](pqxx::work& tx) -> std::optional<CancelRequest> {
    tx.exec_params("SELECT 1 FROM units WHERE job_id = $1 FOR UPDATE", id);  // units before jobs, as everywhere
    const pqxx::result found = tx.exec_params("SELECT job, run_token FROM jobs WHERE id = $1 FOR UPDATE", id);
    if (found.empty()) return std::nullopt;
    CancelRequest request{parse_job(found[0][0]), CancelRequest::Outcome::kAlreadyFinished};
    v1::Job& job = request.job;
    const bool units_running = job.units_total() > 0 && found[0][1].as<std::int64_t>() == 0;
    if (job.state() == v1::JOB_STATE_QUEUED || (job.state() == v1::JOB_STATE_RUNNING && units_running)) {
      // Nobody holds the job itself: it ends now, its units with it; their runners find their
      // leases gone at their next look.
      delete_units(tx, id);
      job.set_state(v1::JOB_STATE_CANCELLED);
      job.set_error(reason);
      job.set_finished_unix_ms(now_ms());
      tx.exec_params("UPDATE jobs SET state = $1, job = $2, finished_ms = $4 WHERE id = $3", static_cast<int>(job.state()),
                     bytes_param(serialize(job)), id, store_rules::finished_ms_column(job));
      request.outcome = CancelRequest::Outcome::kCancelled;
    } else if (job.state() == v1::JOB_STATE_RUNNING) {
      tx.exec_params("UPDATE jobs SET cancel_requested = true WHERE id = $1", id);
      request.outcome = CancelRequest::Outcome::kFlagged;
    }
    announce(tx, changed, id);
    return request;
  });
  note_changes(changed);
  return request;
}

std::int64_t PostgresJobStore::count_queued(const std::optional<std::string>& tenant) {
  return transact("count", [&](pqxx::work& tx) {
    const pqxx::row row = tenant ? tx.exec_params1("SELECT count(*) FROM jobs WHERE state = 1 AND tenant = $1", *tenant)
                                 : tx.exec1("SELECT count(*) FROM jobs WHERE state = 1");
    return row[0].as<std::int64_t>();
  });
}

void PostgresJobStore::update_run(const v1::Job& job, std::int64_t token) {
  std::set<std::string> changed;
  transact("progress", [&](pqxx::work& tx) {
    check_lease(tx, job.id(), token);
    tx.exec_params("UPDATE jobs SET job = $1 WHERE id = $2 AND run_token = $3", bytes_param(serialize(job)),
                   job.id(), token);
    announce(tx, changed, job.id());
  });
  note_changes(changed);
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
  std::set<std::string> changed;
  transact("finish", [&](pqxx::work& tx) {
    check_lease(tx, job.id(), token);
    if (result) {
      tx.exec_params(
          "INSERT INTO results (job_id, result) VALUES ($1, $2) ON CONFLICT (job_id) DO UPDATE SET result = excluded.result",
          job.id(), bytes_param(result_bytes));
    } else {
      tx.exec_params("DELETE FROM result_chunks WHERE job_id = $1", job.id());
    }
    tx.exec_params(
        "UPDATE jobs SET state = $1, job = $2, run_token = 0, cancel_requested = false, finished_ms = $4 WHERE id = $3",
        static_cast<int>(job.state()), bytes_param(serialize(job)), job.id(), store_rules::finished_ms_column(job));
    tx.exec_params("DELETE FROM leases WHERE job_id = $1", job.id());
    if (job.state() != v1::JOB_STATE_QUEUED) delete_units(tx, job.id());
    announce(tx, changed, job.id());
    if (job.state() == v1::JOB_STATE_QUEUED) announce(tx, changed, kQueue);
  });
  note_changes(changed);
}

bool PostgresJobStore::keep_partial_result(const std::string& id, const v1::Result& result) {
  v1::Result header = result;
  header.clear_samples();
  const std::string header_bytes = serialize(header);
  const std::vector<v1::Sample> samples(result.samples().begin(), result.samples().end());
  std::set<std::string> changed;
  const bool kept = transact("keep partial result", [&](pqxx::work& tx) {
    const pqxx::result job = tx.exec_params("SELECT state FROM jobs WHERE id = $1 FOR UPDATE", id);
    if (job.empty()) return false;
    const int state = job[0][0].as<int>();
    if (state != v1::JOB_STATE_FAILED && state != v1::JOB_STATE_CANCELLED) return false;
    if (!tx.exec_params("SELECT 1 FROM results WHERE job_id = $1", id).empty()) return false;
    tx.exec_params("DELETE FROM result_chunks WHERE job_id = $1", id);
    for (std::size_t k = 0; k < samples.size(); k += store_rules::kChunkSamples) {
      const std::size_t count = std::min(samples.size() - k, store_rules::kChunkSamples);
      tx.exec_params("INSERT INTO result_chunks (job_id, first_index, count, token, samples) VALUES ($1, $2, $3, 0, $4)",
                     id, static_cast<std::int64_t>(k), static_cast<int>(count),
                     bytes_param(store_rules::encode_chunk(samples.data() + k, count)));
    }
    tx.exec_params("INSERT INTO results (job_id, result) VALUES ($1, $2)", id, bytes_param(header_bytes));
    announce(tx, changed, id);
    return true;
  });
  note_changes(changed);
  return kept;
}

bool PostgresJobStore::import_job(const v1::Job& job, const std::optional<v1::Result>& header,
                                  const std::function<std::vector<v1::Sample>(std::int64_t from)>& next_samples) {
  return transact("import", [&](pqxx::work& tx) {
    const pqxx::result inserted = tx.exec_params(
        "INSERT INTO jobs (id, tenant, state, job, kind, name, finished_ms) VALUES ($1, $2, $3, $4, $5, $6, $7)"
        " ON CONFLICT (id) DO NOTHING RETURNING seq",
        job.id(), job.tenant(), static_cast<int>(job.state()), bytes_param(serialize(job)), job.kind(), job.spec().name(),
        store_rules::finished_ms_column(job));
    if (inserted.empty()) return false;
    tx.exec_params("INSERT INTO tenants (tenant) VALUES ($1) ON CONFLICT DO NOTHING", job.tenant());
    for (std::int64_t from = 0;;) {
      const std::vector<v1::Sample> page = next_samples(from);
      if (page.empty()) break;
      // Chunks of the size a run writes.
      for (std::size_t k = 0; k < page.size(); k += store_rules::kChunkSamples) {
        const std::size_t end = std::min(page.size(), k + store_rules::kChunkSamples);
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
  if (max_count <= 0) return {};
  return transact("read samples", [&](pqxx::work& tx) {
    std::vector<v1::Sample> out;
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
    return out;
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

JobPage PostgresJobStore::list_jobs(const JobFilter& filter, int page_size, const std::string& page_token) {
  const std::int64_t before = store_rules::parse_page_token(page_token);
  return transact("list", [&](pqxx::work& tx) {
    std::vector<std::string> params{std::to_string(before), std::to_string(static_cast<std::int64_t>(page_size) + 1)};
    std::string sql = "SELECT seq, job FROM jobs WHERE seq < $1::bigint";
    const auto add = [&](const std::string& condition, std::string value) {
      params.push_back(std::move(value));
      sql += " AND " + condition + "$" + std::to_string(params.size());
    };
    if (filter.state != v1::JOB_STATE_UNSPECIFIED) add("state = ", std::to_string(static_cast<int>(filter.state)));
    if (filter.tenant) add("tenant = ", *filter.tenant);
    if (!filter.kind.empty()) add("kind = ", filter.kind);
    if (!filter.name_prefix.empty()) {
      add("name >= ", filter.name_prefix);
      add("name <= ", store_rules::name_prefix_upper_bound(filter.name_prefix));
    }
    sql += " ORDER BY seq DESC LIMIT $2::bigint";
    const pqxx::result rows = tx.exec_params(sql, pqxx::prepare::make_dynamic_params(params));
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

DeleteOutcome PostgresJobStore::delete_job(const std::string& id) {
  std::set<std::string> changed;
  const DeleteOutcome outcome = transact("delete", [&](pqxx::work& tx) {
    const pqxx::result row = tx.exec_params("SELECT state FROM jobs WHERE id = $1 FOR UPDATE", id);
    if (row.empty()) return DeleteOutcome::kNotFound;
    if (!store_rules::is_finished(static_cast<v1::JobState>(row[0][0].as<int>()))) return DeleteOutcome::kNotFinished;
    tx.exec_params("DELETE FROM jobs WHERE id = $1", id);  // results, chunks, units, outputs: ON DELETE CASCADE
    announce(tx, changed, id);
    return DeleteOutcome::kDeleted;
  });
  note_changes(changed);
  return outcome;
}

std::vector<std::string> PostgresJobStore::delete_finished_before(std::int64_t finished_before_unix_ms, int max_count) {
  fill_listing_columns();  // what an older replica beside this one wrote meanwhile
  std::set<std::string> changed;
  auto ids = transact("delete finished", [&](pqxx::work& tx) {
    std::vector<std::string> deleted;
    const pqxx::result rows = tx.exec_params(
        "DELETE FROM jobs WHERE id IN (SELECT id FROM jobs WHERE finished_ms > 0 AND finished_ms < $1"
        " ORDER BY finished_ms LIMIT $2 FOR UPDATE SKIP LOCKED) RETURNING id",
        finished_before_unix_ms, max_count);
    for (const auto& row : rows) {
      deleted.push_back(row[0].as<std::string>());
      announce(tx, changed, deleted.back());
    }
    return deleted;
  });
  note_changes(changed);
  return ids;
}

void PostgresJobStore::reclaim_space() {
  PooledConnection connection = acquire();
  try {
    // VACUUM runs outside a transaction block. Plain VACUUM (not FULL): other replicas keep
    // working; it gives back the empty pages at each table's end (and its TOAST table's).
    pqxx::nontransaction tx(*connection);
    tx.exec("VACUUM (SKIP_LOCKED) result_chunks, results, unit_outputs, units, leases, jobs");
  } catch (const pqxx::broken_connection& e) {
    connection.broke();
    throw StoreUnavailable(std::string("job store unreachable (reclaim space): ") + one_line(e.what()));
  } catch (const pqxx::sql_error& e) {
    throw StoreError(std::string("job store reclaim space failed: ") + one_line(e.what()));
  }
}

bool PostgresJobStore::claim_periodic_task(const std::string& task, const std::string& owner,
                                           std::chrono::milliseconds period) {
  return transact("claim periodic task", [&](pqxx::work& tx) {
    const pqxx::result won = tx.exec_params(
        "INSERT INTO periodic_tasks (task, owner, due_at) VALUES ($1, $2, clock_timestamp() + $3 * interval '1 millisecond')"
        " ON CONFLICT (task) DO UPDATE SET owner = excluded.owner, due_at = excluded.due_at"
        " WHERE periodic_tasks.due_at <= clock_timestamp() RETURNING task",
        task, owner, static_cast<std::int64_t>(period.count()));
    return !won.empty();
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
