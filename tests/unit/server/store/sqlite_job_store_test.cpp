#include "server/store/sqlite_job_store.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <sqlite3.h>

#include "orbitlab/store/schema3.pb.h"
#include "tests/unit/server/store/job_store_conformance.h"

namespace orbitlab::server {
namespace {

namespace fs = std::filesystem;

class SqliteJobStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("orbitlab-store-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path db() const { return dir_ / "orbitlab.db"; }

  static v1::Job job(const std::string& id, v1::JobState state = v1::JOB_STATE_QUEUED) {
    v1::Job j;
    j.set_id(id);
    j.set_state(state);
    j.set_kind("orbit");
    j.mutable_spec()->set_duration_s(60);
    return j;
  }
  fs::path dir_;
};

// Runs the store's only queued job `id` to success with `result` (the way a worker would).
void run_to_success(JobStore& store, const std::string& id, const v1::Result& result) {
  ClaimRules rules;
  rules.owner = "test";
  const auto claimed = store.claim_job(rules);
  ASSERT_TRUE(claimed.has_value());
  ASSERT_EQ(claimed->job.id(), id);
  v1::Job done = claimed->job;
  done.set_state(v1::JOB_STATE_SUCCEEDED);
  store.finish_run(done, claimed->token, &result);
}

TEST_F(SqliteJobStoreTest, InsertedJobSurvivesReopening) {
  {
    SqliteJobStore store(db());
    store.insert_job(job("a"));
  }
  SqliteJobStore reopened(db());
  const auto j = reopened.get_job("a");
  ASSERT_TRUE(j.has_value());
  EXPECT_EQ(j->state(), v1::JOB_STATE_QUEUED);
  EXPECT_EQ(j->spec().duration_s(), 60);
  EXPECT_FALSE(reopened.get_job("b").has_value());
}

// One process per data directory: leases a store finds at opening are therefore dead.
TEST_F(SqliteJobStoreTest, ASecondServerOnTheSameFileIsRefusedAndOldLeasesEndAtOpening) {
  {
    SqliteJobStore store(db());
    store.insert_job(job("a"));
    ClaimRules rules;
    rules.owner = "killed";
    ASSERT_TRUE(store.claim_job(rules).has_value());
    try {
      SqliteJobStore second(db());
      FAIL() << "two stores opened one file";
    } catch (const StoreError& e) {
      EXPECT_NE(std::string(e.what()).find("in use by another orbitlab process"), std::string::npos) << e.what();
    }
  }
  SqliteJobStore reopened(db());
  const auto reaped = reopened.reap_expired(3);
  ASSERT_EQ(reaped.size(), 1u);  // at once, not after the 30 s lease
  EXPECT_EQ(reopened.get_job("a")->state(), v1::JOB_STATE_QUEUED);
}

TEST_F(SqliteJobStoreTest, CorruptFileGivesAClearError) {
  {
    std::ofstream out(db(), std::ios::binary);
    out << std::string(8192, 'x');
  }
  try {
    SqliteJobStore store(db());
    FAIL() << "a corrupt file was accepted";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("not usable"), std::string::npos) << e.what();
  }
}

TEST_F(SqliteJobStoreTest, UsesWriteAheadLogging) {
  SqliteJobStore store(db());
  store.insert_job(job("a"));
  EXPECT_TRUE(fs::exists(dir_ / "orbitlab.db-wal"));
}

using testing::samples;
using testing::times;
using testing::run_with_samples;

// A store written by the first schema (whole results inline) opens, upgrades and reads back.
TEST_F(SqliteJobStoreTest, SchemaOneStoreIsUpgradedAndItsInlineResultsStillRead) {
  {
    SqliteJobStore store(db());
    store.insert_job(job("old"));
    v1::Result inline_result;
    inline_result.set_job_id("old");
    for (const auto& s : samples(0, 3)) *inline_result.add_samples() = s;
    run_to_success(store, "old", inline_result);
  }
  {
    // Make it look like schema 1: no chunk table, no tenant column, version 1.
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(db().c_str(), &raw), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(raw, "DROP TABLE result_chunks; DROP TABLE leases; DROP TABLE tenants; DROP INDEX jobs_by_tenant;"
                           " DROP INDEX jobs_by_tenant_state; ALTER TABLE jobs DROP COLUMN tenant;"
                           " ALTER TABLE jobs DROP COLUMN run_token; ALTER TABLE jobs DROP COLUMN cancel_requested;"
                           " UPDATE meta SET value = '1' WHERE key = 'schema_version';",
                           nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(raw);
  }
  SqliteJobStore reopened(db());
  const auto old = reopened.get_result("old");
  ASSERT_TRUE(old.has_value());
  EXPECT_EQ(times({old->samples().begin(), old->samples().end()}), (std::vector<double>{0, 1, 2}));
  reopened.insert_job(job("new"));
  ClaimRules rules;
  rules.owner = "test";
  const auto claimed = reopened.claim_job(rules);  // the queue's tables exist now
  ASSERT_TRUE(claimed.has_value());
  reopened.append_samples("new", claimed->token, 0, samples(0, 2));  // and the chunk table
  EXPECT_EQ(reopened.read_samples("new", 0, 5).size(), 2u);
  // Jobs from before tenants are the anonymous tenant's.
  EXPECT_EQ(reopened.list_jobs({.tenant = std::string()}, 10, "").jobs.size(), 2u);
}

// A schema-6 store (before the listing columns, without auto_vacuum) opens at schema 7: its
// jobs are found by kind and name, and the file is converted to incremental vacuum.
TEST_F(SqliteJobStoreTest, ASchemaSixStoreGainsListingColumnsAndGivesSpaceBack) {
  {
    SqliteJobStore store(db());
    v1::Job old = job("old");
    old.mutable_spec()->set_name("orbit-leo-j2-1day");
    store.insert_job(old);
  }
  {
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(db().c_str(), &raw), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(raw, "DROP INDEX jobs_by_kind; DROP INDEX jobs_by_name; DROP INDEX jobs_by_finish;"
                           " ALTER TABLE jobs DROP COLUMN kind; ALTER TABLE jobs DROP COLUMN name;"
                           " ALTER TABLE jobs DROP COLUMN finished_ms; DROP TABLE periodic_tasks;"
                           " UPDATE meta SET value = '6' WHERE key = 'schema_version';"
                           " PRAGMA auto_vacuum = NONE; VACUUM;",
                           nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(raw);
  }
  {
    SqliteJobStore reopened(db());
    EXPECT_EQ(reopened.list_jobs({.kind = "orbit", .name_prefix = "orbit-leo"}, 10, "").jobs.size(), 1u);
  }
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(db().c_str(), &raw), SQLITE_OK);
  sqlite3_stmt* mode = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(raw, "PRAGMA auto_vacuum", -1, &mode, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(mode), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(mode, 0), 2);  // incremental
  sqlite3_finalize(mode);
  sqlite3_close(raw);
}

// Deleting a job gives its pages back to the file system (#19): the file shrinks.
TEST_F(SqliteJobStoreTest, DeletingAJobShrinksTheFile) {
  SqliteJobStore store(db());
  store.insert_job(job("small"));
  run_with_samples(store, "small", 10);
  store.insert_job(job("big"));
  run_with_samples(store, "big", 20000);
  const auto size = [&] {
    std::uintmax_t bytes = fs::file_size(db());
    if (fs::exists(dir_ / "orbitlab.db-wal")) bytes += fs::file_size(dir_ / "orbitlab.db-wal");
    return bytes;
  };
  store.reclaim_space();  // only the checkpoint: nothing is free yet
  const std::uintmax_t before = size();
  ASSERT_GT(before, 2'000'000u);  // 20 000 samples of 13 doubles
  EXPECT_EQ(store.delete_job("big"), DeleteOutcome::kDeleted);
  store.reclaim_space();
  const std::uintmax_t after = size();
  EXPECT_LT(after, before / 10) << before << " -> " << after << " bytes";
  EXPECT_EQ(store.get_result("small")->samples_size(), 10);
}

// A schema-3 store (inspection specs in the flat layout) opens at schema 5 with every spec
// re-encoded; the results are untouched.
TEST_F(SqliteJobStoreTest, SchemaThreeInspectionSpecsAreReencoded) {
  {
    SqliteJobStore store(db());
    v1::Job j = job("mc");
    j.set_kind("inspection");
    store.insert_job(j);
    v1::Result result;
    result.set_job_id("mc");
    result.add_summary()->set_name("t_star_median_position");
    run_to_success(store, "mc", result);
    store.insert_job(job("orbit"));
  }
  {
    store::schema3::Job old;
    auto& in = *old.mutable_spec()->mutable_inspection();
    in.set_mode(store::schema3::InspectionScenario::MODE_MONTE_CARLO);
    in.set_runs(40);
    in.set_moon(true);
    v1::Job j = job("mc", v1::JOB_STATE_SUCCEEDED);
    j.set_kind("inspection");
    const std::string blob = j.SerializeAsString() + old.SerializeAsString();
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(db().c_str(), &raw), SQLITE_OK);
    sqlite3_stmt* stmt = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(raw, "UPDATE jobs SET job = ? WHERE id = 'mc'", -1, &stmt, nullptr), SQLITE_OK);
    sqlite3_bind_blob(stmt, 1, blob.data(), static_cast<int>(blob.size()), SQLITE_TRANSIENT);
    ASSERT_EQ(sqlite3_step(stmt), SQLITE_DONE);
    sqlite3_finalize(stmt);
    ASSERT_EQ(sqlite3_exec(raw, "UPDATE meta SET value = '3' WHERE key = 'schema_version'", nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(raw);
  }
  {
    SqliteJobStore reopened(db());
    const auto mc = reopened.get_job("mc");
    ASSERT_TRUE(mc.has_value());
    EXPECT_EQ(mc->spec().inspection().monte_carlo().runs(), 40u);
    EXPECT_TRUE(mc->spec().inspection().flight().moon());
    EXPECT_EQ(reopened.get_result("mc")->summary(0).name(), "t_star_median_position");
    EXPECT_TRUE(reopened.get_job("orbit").has_value());
  }
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(db().c_str(), &raw), SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(raw, "SELECT value FROM meta WHERE key = 'schema_version'", -1, &stmt, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0)), "7");
  sqlite3_finalize(stmt);
  sqlite3_close(raw);
}

fs::path conformance_dir() {
  return fs::temp_directory_path() / ("orbitlab-conformance-" + std::to_string(::getpid()));
}

using testing::JobStoreConformance;
INSTANTIATE_TEST_SUITE_P(Sqlite, JobStoreConformance,
                         ::testing::Values(testing::StoreFactory{
                             "sqlite",
                             [] {
                               fs::remove_all(conformance_dir());
                               fs::create_directories(conformance_dir());
                               return std::unique_ptr<JobStore>(
                                   std::make_unique<SqliteJobStore>(conformance_dir() / "orbitlab.db"));
                             },
                             [] { fs::remove_all(conformance_dir()); }}),
                         testing::factory_name);

}  // namespace
}  // namespace orbitlab::server
