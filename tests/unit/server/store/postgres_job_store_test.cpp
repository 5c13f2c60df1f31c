// The PostgreSQL store against a real PostgreSQL 15, started for these tests by the CTest
// fixture `postgres` (tests/support/postgres.py); ORBITLAB_TEST_POSTGRES_URL_FILE names the file
// holding its URL. Each test gets a database of its own.

#include "server/store/postgres_job_store.h"

#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <set>
#include <thread>

#include <gtest/gtest.h>
#include <pqxx/pqxx>

#include "tests/unit/server/store/job_store_conformance.h"

namespace orbitlab::server {
namespace {

using namespace std::chrono_literals;

std::string server_url() {
  const char* file = std::getenv("ORBITLAB_TEST_POSTGRES_URL_FILE");
  if (!file) return "";
  std::ifstream in(file);
  std::string url;
  std::getline(in, url);
  return url;
}

// postgresql://postgres@127.0.0.1:PORT/postgres -> the same server, database `name`.
std::string url_of(const std::string& name) {
  const std::string base = server_url();
  return base.substr(0, base.rfind('/') + 1) + name;
}

std::atomic<int> database_serial{0};

std::string create_database() {
  const std::string name = "orbitlab_t" + std::to_string(::getpid()) + "_" + std::to_string(++database_serial);
  pqxx::connection admin(server_url());
  pqxx::nontransaction tx(admin);
  tx.exec("DROP DATABASE IF EXISTS " + name);
  tx.exec("CREATE DATABASE " + name);
  return name;
}

void drop_database(const std::string& name) {
  pqxx::connection admin(server_url());
  pqxx::nontransaction tx(admin);
  tx.exec("DROP DATABASE IF EXISTS " + name + " WITH (FORCE)");
}

PostgresStoreOptions options_for(const std::string& database, unsigned pool = 4) {
  PostgresStoreOptions options;
  options.url = url_of(database);
  options.pool_size = pool;
  return options;
}

std::string current_database;

using testing::JobStoreConformance;
INSTANTIATE_TEST_SUITE_P(Postgres, JobStoreConformance,
                         ::testing::Values(testing::StoreFactory{
                             "postgres",
                             [] {
                               current_database = create_database();
                               return std::unique_ptr<JobStore>(
                                   std::make_unique<PostgresJobStore>(options_for(current_database)));
                             },
                             [] { drop_database(current_database); }}),
                         testing::factory_name);

class PostgresJobStoreTest : public ::testing::Test {
 protected:
  void SetUp() override { database_ = create_database(); }
  void TearDown() override { drop_database(database_); }
  static v1::Job job(const std::string& id, const std::string& tenant = "") {
    v1::Job j;
    j.set_id(id);
    j.set_state(v1::JOB_STATE_QUEUED);
    j.set_kind("orbit");
    j.set_tenant(tenant);
    return j;
  }
  std::string database_;
};

// Replicas starting together: one applies the migrations under the advisory lock, the others
// wait for it and find the schema current.
TEST_F(PostgresJobStoreTest, ReplicasOpeningAtOnceMigrateTheSchemaOnce) {
  std::vector<std::thread> openers;
  std::atomic<int> opened{0};
  for (int k = 0; k < 4; ++k) {
    openers.emplace_back([&] {
      PostgresJobStore store(options_for(database_, 1));
      if (store.schema_version() == PostgresJobStore::current_schema_version()) ++opened;
    });
  }
  for (auto& t : openers) t.join();
  EXPECT_EQ(opened, 4);
  pqxx::connection c(url_of(database_));
  pqxx::work tx(c);
  EXPECT_EQ(tx.exec1("SELECT count(*) FROM orbitlab_schema")[0].as<int>(), PostgresJobStore::current_schema_version());
}

// A rolling upgrade: a newer release's schema that this one can still use is used; one that it
// cannot is refused with the reason, before anything is written.
TEST_F(PostgresJobStoreTest, ANewerSchemaIsUsedOnlyWhenItSaysThisVersionCanReadIt) {
  { PostgresJobStore store(options_for(database_)); }
  const int next = PostgresJobStore::current_schema_version() + 1;
  {
    pqxx::connection c(url_of(database_));
    pqxx::work tx(c);
    tx.exec_params("INSERT INTO orbitlab_schema (version, readable_by, description) VALUES ($1, $2, 'adds a column')",
                   next, PostgresJobStore::current_schema_version());
    tx.commit();
  }
  {
    PostgresJobStore store(options_for(database_));
    store.insert_job(job("a"));
    EXPECT_EQ(store.schema_version(), next);
  }
  {
    pqxx::connection c(url_of(database_));
    pqxx::work tx(c);
    tx.exec_params("INSERT INTO orbitlab_schema (version, readable_by, description) VALUES ($1, $1, 'drops one')", next + 1);
    tx.commit();
  }
  try {
    PostgresJobStore store(options_for(database_));
    FAIL() << "a schema this version cannot read was accepted";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("knows up to"), std::string::npos) << e.what();
  }
}

// A rolling upgrade: replicas of this release run jobs while a replica of the next one migrates
// the schema (a column added, readable by this release) and runs jobs beside them. Every job
// runs once, every result is whole, and a replica of this release started after the upgrade
// still works.
TEST_F(PostgresJobStoreTest, TwoReleasesRunSideBySideWhileTheSchemaUpgrades) {
  constexpr int kJobs = 40, kSamples = 3000;
  PostgresJobStore old_release(options_for(database_, 2));
  for (int k = 0; k < kJobs; ++k) old_release.insert_job(job("j" + std::to_string(k), k % 2 ? "red" : "blue"));
  PostgresStoreOptions next = options_for(database_, 2);
  next.later_migrations.push_back({PostgresJobStore::current_schema_version() + 1,
                                   PostgresJobStore::current_schema_version(), "jobs.priority",
                                   "ALTER TABLE jobs ADD COLUMN priority integer NOT NULL DEFAULT 0;"
                                   "CREATE INDEX jobs_by_priority ON jobs (priority, seq)"});
  std::atomic<int> ran{0};
  const auto worker = [&](JobStore& store, const std::string& owner) {
    ClaimRules rules;
    rules.owner = owner;
    while (auto c = store.claim_job(rules)) {
      std::vector<v1::Sample> samples(kSamples);
      for (int i = 0; i < kSamples; ++i) samples[i].set_t_s(i);
      store.append_samples(c->job.id(), c->token, 0, {samples.begin(), samples.begin() + 1024});
      store.append_samples(c->job.id(), c->token, 1024, {samples.begin() + 1024, samples.end()});
      c->job.set_state(v1::JOB_STATE_SUCCEEDED);
      v1::Result header;
      header.set_job_id(c->job.id());
      store.finish_run(c->job, c->token, &header);
      ++ran;
    }
  };
  std::thread old_worker(worker, std::ref(old_release), "old");
  while (ran < 5) std::this_thread::sleep_for(1ms);  // the old release is busy when the new one starts
  PostgresJobStore new_release(next);
  EXPECT_EQ(new_release.schema_version(), PostgresJobStore::current_schema_version() + 1);
  std::thread new_worker(worker, std::ref(new_release), "new");
  old_worker.join();
  new_worker.join();
  EXPECT_EQ(ran, kJobs);
  PostgresJobStore old_again(options_for(database_, 1));  // this release, on the upgraded schema
  EXPECT_EQ(old_again.count_by_state()[v1::JOB_STATE_SUCCEEDED], kJobs);
  for (int k = 0; k < kJobs; ++k) {
    const std::string id = "j" + std::to_string(k);
    EXPECT_EQ(old_again.count_samples(id), kSamples) << id;
    EXPECT_EQ(new_release.get_result(id)->samples_size(), kSamples) << id;
    EXPECT_EQ(old_again.get_job(id)->attempt(), 1u) << id;
  }
  old_again.insert_job(job("after"));
  ClaimRules rules;
  rules.owner = "old-again";
  EXPECT_TRUE(old_again.claim_job(rules).has_value());
}

// FOR UPDATE SKIP LOCKED: claimers of several replicas at once never get the same job, and
// every job is claimed.
TEST_F(PostgresJobStoreTest, ConcurrentClaimersNeverShareAJob) {
  PostgresJobStore store(options_for(database_, 8));
  constexpr int kJobs = 120;
  for (int k = 0; k < kJobs; ++k) store.insert_job(job("j" + std::to_string(k), k % 3 ? "red" : "blue"));
  std::mutex mutex;
  std::multiset<std::string> claimed;
  std::vector<std::thread> claimers;
  for (int r = 0; r < 4; ++r) {
    claimers.emplace_back([&, r] {
      PostgresJobStore replica(options_for(database_, 2));
      ClaimRules rules;
      rules.owner = "replica-" + std::to_string(r);
      while (auto c = replica.claim_job(rules)) {
        std::lock_guard lock(mutex);
        claimed.insert(c->job.id());
      }
    });
  }
  for (auto& t : claimers) t.join();
  EXPECT_EQ(claimed.size(), static_cast<std::size_t>(kJobs));
  EXPECT_EQ(std::set<std::string>(claimed.begin(), claimed.end()).size(), static_cast<std::size_t>(kJobs));
  EXPECT_EQ(store.count_queued(std::nullopt), 0);
}

// #16: a change one replica commits wakes another's waiters through NOTIFY, at once (the only
// way here: the waiting store writes nothing itself), for the queue and for one job. A replica
// that does not listen (behind a transaction-mode pooler) hears nothing and relies on its polls.
TEST_F(PostgresJobStoreTest, AChangeOneReplicaCommitsWakesAnothersWaiters) {
  PostgresJobStore listening(options_for(database_));
  PostgresStoreOptions deaf_options = options_for(database_);
  deaf_options.listen = false;
  PostgresJobStore deaf(deaf_options);
  PostgresJobStore writer(options_for(database_));
  // The listener is connected once it has noted its first (re)connection.
  for (const auto until = std::chrono::steady_clock::now() + 10s;
       listening.change_version(JobStore::kQueue) == 0 && std::chrono::steady_clock::now() < until;) {
    std::this_thread::sleep_for(10ms);
  }
  const std::uint64_t queue_seen = listening.change_version(JobStore::kQueue);
  const std::uint64_t deaf_seen = deaf.change_version(JobStore::kQueue);
  const auto t0 = std::chrono::steady_clock::now();
  writer.insert_job(job("a"));
  EXPECT_NE(listening.wait_for_change(JobStore::kQueue, queue_seen, 5s), queue_seen);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 1s);
  EXPECT_EQ(deaf.wait_for_change(JobStore::kQueue, deaf_seen, 300ms), deaf_seen);

  const std::uint64_t job_seen = listening.change_version("a");
  ClaimRules rules;
  rules.owner = "writer";
  ASSERT_TRUE(writer.claim_job(rules).has_value());
  EXPECT_NE(listening.wait_for_change("a", job_seen, 5s), job_seen);
  EXPECT_EQ(listening.get_job("a")->state(), v1::JOB_STATE_RUNNING);  // the store is the record
}

// The per-tenant running cap is counted under the tenant's row lock: replicas claiming at once
// do not both take the last free slot.
TEST_F(PostgresJobStoreTest, TheRunningCapHoldsAcrossReplicasClaimingAtOnce) {
  PostgresJobStore store(options_for(database_, 8));
  for (int k = 0; k < 40; ++k) store.insert_job(job("j" + std::to_string(k), "red"));
  std::atomic<int> got{0};
  std::vector<std::thread> claimers;
  for (int r = 0; r < 4; ++r) {
    claimers.emplace_back([&, r] {
      PostgresJobStore replica(options_for(database_, 1));
      ClaimRules rules;
      rules.owner = "replica-" + std::to_string(r);
      rules.max_running_per_tenant = 2;
      for (int attempt = 0; attempt < 10; ++attempt) {
        if (replica.claim_job(rules)) ++got;
      }
    });
  }
  for (auto& t : claimers) t.join();
  EXPECT_EQ(got, 2);
}

// Sample chunks are kept uncompressed out of line (doubles do not compress).
TEST_F(PostgresJobStoreTest, SampleChunksAreStoredExternalWithoutCompression) {
  PostgresJobStore store(options_for(database_));
  pqxx::connection c(url_of(database_));
  pqxx::work tx(c);
  EXPECT_EQ(tx.exec1("SELECT attstorage FROM pg_attribute WHERE attrelid = 'result_chunks'::regclass"
                     " AND attname = 'samples'")[0].as<std::string>(),
            "e");
}

// Jobs a release before schema 3 wrote (kind and name NULL) are filled from their records by
// the next server to open the store, and found by the filters.
TEST_F(PostgresJobStoreTest, JobsWrittenBeforeTheListingColumnsAreFilledAndFound) {
  {
    PostgresJobStore store(options_for(database_));
    v1::Job j = job("old");
    j.mutable_spec()->set_name("orbit-leo-j2-1day");
    store.insert_job(j);
  }
  {
    pqxx::connection c(url_of(database_));
    pqxx::work tx(c);
    tx.exec("UPDATE jobs SET kind = NULL, name = NULL");
    tx.commit();
  }
  PostgresJobStore reopened(options_for(database_));
  EXPECT_EQ(reopened.list_jobs({.kind = "orbit", .name_prefix = "orbit-leo"}, 10, "").jobs.size(), 1u);
}

// Deleting a job gives its space back (#19): VACUUM truncates the emptied pages at the end of
// the chunks' table and its TOAST table.
TEST_F(PostgresJobStoreTest, DeletingAJobShrinksItsRelations) {
  PostgresJobStore store(options_for(database_));
  store.insert_job(job("small"));
  testing::run_with_samples(store, "small", 10);
  store.insert_job(job("big"));
  testing::run_with_samples(store, "big", 20000);
  const auto size = [&] {
    pqxx::connection c(url_of(database_));
    pqxx::work tx(c);
    return tx.exec1("SELECT pg_total_relation_size('result_chunks')")[0].as<std::int64_t>();
  };
  const std::int64_t before = size();
  ASSERT_GT(before, 2'000'000);  // 20 000 samples of 13 doubles
  EXPECT_EQ(store.delete_job("big"), DeleteOutcome::kDeleted);
  store.reclaim_space();
  const std::int64_t after = size();
  EXPECT_LT(after, before / 4) << before << " -> " << after << " bytes";
  EXPECT_EQ(store.get_result("small")->samples_size(), 10);
}

TEST_F(PostgresJobStoreTest, AnUnreachableDatabaseIsUnavailableNotAnError) {
  PostgresStoreOptions options;
  // A port nothing listens on (the fixture's, plus one, is very unlikely to be taken).
  const std::string base = server_url();
  const auto colon = base.rfind(':');
  const int port = std::stoi(base.substr(colon + 1, base.rfind('/') - colon - 1));
  options.url = "postgresql://postgres@127.0.0.1:" + std::to_string(port == 65535 ? 1 : port + 1) + "/postgres";
  options.connect_timeout = 1000ms;
  EXPECT_THROW(PostgresJobStore store(options), StoreUnavailable);
}

// libpq's keywords in the URL are honoured: sslmode=require against this test server (which
// has no TLS) is refused by libpq, not silently downgraded.
TEST_F(PostgresJobStoreTest, SslmodeInTheUrlIsHonoured) {
  PostgresStoreOptions options = options_for(database_);
  options.url += "?sslmode=require";
  try {
    PostgresJobStore store(options);
    FAIL() << "sslmode=require connected without TLS";
  } catch (const StoreUnavailable& e) {
    FAIL() << "a refusal that waiting cannot change was taken for an outage: " << e.what();
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("SSL"), std::string::npos) << e.what();
  }
  options.url = url_of(database_) + "?sslmode=disable";
  PostgresJobStore plain(options);
  EXPECT_EQ(plain.schema_version(), PostgresJobStore::current_schema_version());
}

}  // namespace
}  // namespace orbitlab::server

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  if (orbitlab::server::server_url().empty()) {
    std::fprintf(stderr, "ORBITLAB_TEST_POSTGRES_URL_FILE is not set: run through CTest (fixture postgres)\n");
    return 1;
  }
  return RUN_ALL_TESTS();
}
