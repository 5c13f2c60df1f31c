#include "server/store/sqlite_job_store.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <sqlite3.h>

#include "orbitlab/store/schema3.pb.h"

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

TEST_F(SqliteJobStoreTest, DuplicateIdIsRefused) {
  SqliteJobStore store(db());
  store.insert_job(job("a"));
  EXPECT_THROW(store.insert_job(job("a")), StoreError);
}

TEST_F(SqliteJobStoreTest, CompleteStoresResultWithFinalState) {
  SqliteJobStore store(db());
  store.insert_job(job("a"));
  v1::Job done = job("a", v1::JOB_STATE_SUCCEEDED);
  v1::Result result;
  result.set_job_id("a");
  result.add_samples()->set_t_s(5);
  store.complete_job(done, result);
  EXPECT_EQ(store.get_job("a")->state(), v1::JOB_STATE_SUCCEEDED);
  ASSERT_TRUE(store.get_result("a").has_value());
  EXPECT_EQ(store.get_result("a")->samples(0).t_s(), 5);
}

TEST_F(SqliteJobStoreTest, CompleteOfUnknownJobStoresNothing) {
  SqliteJobStore store(db());
  v1::Result result;
  EXPECT_THROW(store.complete_job(job("ghost", v1::JOB_STATE_SUCCEEDED), result), StoreError);
  EXPECT_FALSE(store.get_result("ghost").has_value());  // rolled back with the failed update
}

TEST_F(SqliteJobStoreTest, ListsNewestFirstWithFilterAndPages) {
  SqliteJobStore store(db());
  for (int k = 0; k < 7; ++k) {
    store.insert_job(job("j" + std::to_string(k),
                         k % 2 ? v1::JOB_STATE_SUCCEEDED : v1::JOB_STATE_QUEUED));
  }
  JobPage first = store.list_jobs(v1::JOB_STATE_UNSPECIFIED, 3, "", std::nullopt);
  ASSERT_EQ(first.jobs.size(), 3u);
  EXPECT_EQ(first.jobs[0].id(), "j6");
  EXPECT_FALSE(first.next_page_token.empty());
  JobPage second = store.list_jobs(v1::JOB_STATE_UNSPECIFIED, 3, first.next_page_token, std::nullopt);
  EXPECT_EQ(second.jobs[0].id(), "j3");
  JobPage third = store.list_jobs(v1::JOB_STATE_UNSPECIFIED, 3, second.next_page_token, std::nullopt);
  ASSERT_EQ(third.jobs.size(), 1u);
  EXPECT_TRUE(third.next_page_token.empty());

  JobPage succeeded = store.list_jobs(v1::JOB_STATE_SUCCEEDED, 10, "", std::nullopt);
  ASSERT_EQ(succeeded.jobs.size(), 3u);
  for (const auto& j : succeeded.jobs) EXPECT_EQ(j.state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_THROW(store.list_jobs(v1::JOB_STATE_UNSPECIFIED, 3, "garbage", std::nullopt), std::invalid_argument);

  EXPECT_EQ(store.count_by_state()[v1::JOB_STATE_QUEUED], 4);
  const auto queued = store.jobs_in_state(v1::JOB_STATE_QUEUED);
  ASSERT_EQ(queued.size(), 4u);
  EXPECT_EQ(queued.front().id(), "j0");  // oldest first, for re-queueing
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

std::vector<v1::Sample> samples(int from, int count) {
  std::vector<v1::Sample> out;
  for (int k = from; k < from + count; ++k) {
    v1::Sample s;
    s.set_t_s(k);
    s.add_values(10.0 * k);
    out.push_back(s);
  }
  return out;
}

std::vector<double> times(const std::vector<v1::Sample>& samples) {
  std::vector<double> t;
  for (const auto& s : samples) t.push_back(s.t_s());
  return t;
}

TEST_F(SqliteJobStoreTest, StreamedChunksAreReadAcrossTheirBordersAndJoinTheResultOnCompletion) {
  SqliteJobStore store(db());
  store.insert_job(job("a", v1::JOB_STATE_RUNNING));
  store.append_samples("a", 0, samples(0, 4));
  store.append_samples("a", 4, samples(4, 4));
  store.append_samples("a", 8, samples(8, 2));
  EXPECT_EQ(times(store.read_samples("a", 3, 3)), (std::vector<double>{3, 4, 5}));
  EXPECT_EQ(times(store.read_samples("a", 7, 100)), (std::vector<double>{7, 8, 9}));
  EXPECT_TRUE(store.read_samples("a", 10, 5).empty());
  EXPECT_TRUE(store.read_samples("b", 0, 5).empty());
  EXPECT_FALSE(store.get_result("a").has_value());  // not before complete_job

  v1::Result header;
  header.set_job_id("a");
  header.add_columns()->set_name("x");
  store.complete_job(job("a", v1::JOB_STATE_SUCCEEDED), header);
  const auto result = store.get_result("a");
  ASSERT_TRUE(result.has_value());
  ASSERT_EQ(result->samples_size(), 10);
  for (int k = 0; k < 10; ++k) EXPECT_EQ(result->samples(k).values(0), 10.0 * k);
  EXPECT_EQ(store.get_result_header("a")->samples_size(), 0);
  EXPECT_EQ(store.get_result_header("a")->columns(0).name(), "x");
}

TEST_F(SqliteJobStoreTest, DiscardedSamplesAreGoneAndAReRunStartsAfresh) {
  SqliteJobStore store(db());
  store.insert_job(job("a", v1::JOB_STATE_RUNNING));
  store.append_samples("a", 0, samples(0, 5));
  store.discard_samples("a");
  EXPECT_TRUE(store.read_samples("a", 0, 10).empty());
  store.append_samples("a", 0, samples(100, 2));
  EXPECT_EQ(times(store.read_samples("a", 0, 10)), (std::vector<double>{100, 101}));
}

// A store written by the first schema (whole results inline) opens, upgrades and reads back.
TEST_F(SqliteJobStoreTest, SchemaOneStoreIsUpgradedAndItsInlineResultsStillRead) {
  {
    SqliteJobStore store(db());
    store.insert_job(job("old"));
    v1::Result inline_result;
    inline_result.set_job_id("old");
    for (const auto& s : samples(0, 3)) *inline_result.add_samples() = s;
    store.complete_job(job("old", v1::JOB_STATE_SUCCEEDED), inline_result);
  }
  {
    // Make it look like schema 1: no chunk table, no tenant column, version 1.
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(db().c_str(), &raw), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(raw, "DROP TABLE result_chunks; DROP INDEX jobs_by_tenant; ALTER TABLE jobs DROP COLUMN tenant;"
                           " UPDATE meta SET value = '1' WHERE key = 'schema_version';",
                           nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(raw);
  }
  SqliteJobStore reopened(db());
  const auto old = reopened.get_result("old");
  ASSERT_TRUE(old.has_value());
  EXPECT_EQ(times({old->samples().begin(), old->samples().end()}), (std::vector<double>{0, 1, 2}));
  reopened.insert_job(job("new", v1::JOB_STATE_RUNNING));
  reopened.append_samples("new", 0, samples(0, 2));  // the chunk table exists now
  EXPECT_EQ(reopened.read_samples("new", 0, 5).size(), 2u);
  // Jobs from before tenants are the anonymous tenant's.
  EXPECT_EQ(reopened.list_jobs(v1::JOB_STATE_UNSPECIFIED, 10, "", std::string()).jobs.size(), 2u);
}

// A schema-3 store (inspection specs in the flat layout) opens at schema 4 with every spec
// re-encoded; the results are untouched.
TEST_F(SqliteJobStoreTest, SchemaThreeInspectionSpecsAreReencoded) {
  {
    SqliteJobStore store(db());
    v1::Job j = job("mc", v1::JOB_STATE_SUCCEEDED);
    j.set_kind("inspection");
    store.insert_job(j);
    v1::Result result;
    result.set_job_id("mc");
    result.add_summary()->set_name("t_star_median_position");
    store.complete_job(j, result);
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
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0)), "4");
  sqlite3_finalize(stmt);
  sqlite3_close(raw);
}

TEST_F(SqliteJobStoreTest, ListsOneTenantsJobsOrEveryones) {
  SqliteJobStore store(db());
  for (int k = 0; k < 5; ++k) {
    v1::Job j = job("t" + std::to_string(k), k == 4 ? v1::JOB_STATE_SUCCEEDED : v1::JOB_STATE_QUEUED);
    j.set_tenant(k % 2 ? "blue" : "red");
    store.insert_job(j);
  }
  const auto ids = [](const JobPage& p) {
    std::vector<std::string> v;
    for (const auto& j : p.jobs) v.push_back(j.id());
    return v;
  };
  EXPECT_EQ(ids(store.list_jobs(v1::JOB_STATE_UNSPECIFIED, 10, "", "red")), (std::vector<std::string>{"t4", "t2", "t0"}));
  EXPECT_EQ(ids(store.list_jobs(v1::JOB_STATE_QUEUED, 10, "", "red")), (std::vector<std::string>{"t2", "t0"}));
  EXPECT_EQ(ids(store.list_jobs(v1::JOB_STATE_UNSPECIFIED, 10, "", "green")), std::vector<std::string>{});
  EXPECT_EQ(store.list_jobs(v1::JOB_STATE_UNSPECIFIED, 10, "", std::nullopt).jobs.size(), 5u);
  const JobPage first = store.list_jobs(v1::JOB_STATE_UNSPECIFIED, 1, "", "blue");
  EXPECT_EQ(ids(first), std::vector<std::string>{"t3"});
  EXPECT_EQ(ids(store.list_jobs(v1::JOB_STATE_UNSPECIFIED, 5, first.next_page_token, "blue")), std::vector<std::string>{"t1"});
}

}  // namespace
}  // namespace orbitlab::server
