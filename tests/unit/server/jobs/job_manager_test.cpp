#include "server/jobs/job_manager.h"

#include <atomic>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <thread>

#include <gtest/gtest.h>

#include "server/jobs/job_watch.h"
#include "server/jobs/scenario_runner.h"
#include "server/presets.h"
#include "server/store/sqlite_job_store.h"

namespace orbitlab::server {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

const Caller kOperator = Caller::operator_of("ops");

v1::JobSpec orbit_spec(double duration_s, double interval_s, double step_s = 10) {
  v1::JobSpec spec;
  spec.set_name("test");
  spec.set_duration_s(duration_s);
  spec.set_sample_interval_s(interval_s);
  v1::OrbitScenario* o = spec.mutable_orbit();
  o->set_perigee_altitude_km(400);
  o->set_apogee_altitude_km(450);
  o->set_inclination_deg(63);
  o->set_raan_deg(164);
  o->set_arg_perigee_deg(53.5);
  o->set_step_s(step_s);
  return spec;
}

// About ten seconds of work on this machine: long enough to be caught running.
v1::JobSpec long_spec() { return orbit_spec(200 * 86400.0, 86400, 1); }

// A store whose claims and run writes can be made to fail, as on a full disk (inserts still
// succeed).
class RefusingStore final : public JobStore {
 public:
  explicit RefusingStore(JobStore& inner) : inner_(inner) {}
  std::atomic<bool> refuse_updates{false};
  // The database goes away just after committing a claim: the claimer is told it is unreachable.
  std::atomic<int> claim_replies_to_lose{0};
  // A short blip at a run's end: its final write fails as unreachable, the next one succeeds.
  std::atomic<int> finishes_to_fail{0};
  void insert_job(const v1::Job& job) override { inner_.insert_job(job); }
  void insert_job_as_units(const v1::Job& job, const std::vector<double>& weights) override {
    inner_.insert_job_as_units(job, weights);
  }
  std::optional<ClaimedJob> commit_unit(const ClaimedJob& unit, const std::string& output,
                                        const ClaimRules& merge_rules) override {
    refuse();
    return inner_.commit_unit(unit, output, merge_rules);
  }
  void fail_unit(const ClaimedJob& unit, const std::string& reason) override { inner_.fail_unit(unit, reason); }
  void release_unit(const ClaimedJob& unit) override { inner_.release_unit(unit); }
  std::vector<std::string> unit_outputs(const std::string& id) override { return inner_.unit_outputs(id); }
  std::vector<CommittedUnit> committed_units(const std::string& id, std::int64_t after, int max_count) override {
    return inner_.committed_units(id, after, max_count);
  }
  std::uint64_t change_version(const std::string& key) const override { return inner_.change_version(key); }
  std::uint64_t wait_for_change(const std::string& key, std::uint64_t seen, std::chrono::milliseconds timeout) override {
    return inner_.wait_for_change(key, seen, timeout);
  }
  std::optional<ClaimedJob> claim_job(const ClaimRules& rules) override {
    refuse();
    auto claimed = inner_.claim_job(rules);
    if (claimed && claim_replies_to_lose.fetch_sub(1) > 0) throw StoreUnavailable("connection lost during commit");
    return claimed;
  }
  LeaseStatus renew_leases(const std::string& owner, const std::vector<std::int64_t>& tokens,
                           std::chrono::milliseconds lease) override {
    return inner_.renew_leases(owner, tokens, lease);
  }
  std::vector<ReapedJob> reap_expired(std::uint32_t max_attempts) override { return inner_.reap_expired(max_attempts); }
  std::optional<CancelRequest> request_cancel(const std::string& id, const std::string& reason) override {
    return inner_.request_cancel(id, reason);
  }
  std::int64_t count_queued(const std::optional<std::string>& tenant) override { return inner_.count_queued(tenant); }
  void update_run(const v1::Job& job, std::int64_t token) override {
    refuse();
    inner_.update_run(job, token);
  }
  void append_samples(const std::string& id, std::int64_t token, std::int64_t first,
                      const std::vector<v1::Sample>& samples) override {
    refuse();
    inner_.append_samples(id, token, first, samples);
  }
  void finish_run(const v1::Job& job, std::int64_t token, const v1::Result* result) override {
    refuse();
    if (finishes_to_fail.fetch_sub(1) > 0) throw StoreUnavailable("connection refused");
    inner_.finish_run(job, token, result);
  }
  bool keep_partial_result(const std::string& id, const v1::Result& result) override {
    refuse();
    return inner_.keep_partial_result(id, result);
  }
  std::vector<v1::Sample> read_samples(const std::string& id, std::int64_t from, std::int64_t max_count) override {
    return inner_.read_samples(id, from, max_count);
  }
  std::int64_t count_samples(const std::string& id) override { return inner_.count_samples(id); }
  std::optional<v1::Job> get_job(const std::string& id) override { return inner_.get_job(id); }
  std::optional<v1::Result> get_result(const std::string& id) override { return inner_.get_result(id); }
  std::optional<v1::Result> get_result_header(const std::string& id) override { return inner_.get_result_header(id); }
  JobPage list_jobs(const JobFilter& filter, int page_size, const std::string& token) override {
    return inner_.list_jobs(filter, page_size, token);
  }
  DeleteOutcome delete_job(const std::string& id) override {
    refuse();
    return inner_.delete_job(id);
  }
  std::vector<std::string> delete_finished_before(std::int64_t before, int max_count) override {
    refuse();
    return inner_.delete_finished_before(before, max_count);
  }
  void reclaim_space() override { inner_.reclaim_space(); }
  bool claim_periodic_task(const std::string& task, const std::string& owner, std::chrono::milliseconds period) override {
    return inner_.claim_periodic_task(task, owner, period);
  }
  std::vector<v1::Job> jobs_in_state(v1::JobState state) override { return inner_.jobs_in_state(state); }
  std::map<v1::JobState, std::int64_t> count_by_state() override { return inner_.count_by_state(); }

 private:
  void refuse() const {
    if (refuse_updates) throw StoreError("database or disk is full");
  }
  JobStore& inner_;
};

class JobManagerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("orbitlab-manager-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    store_ = std::make_unique<SqliteJobStore>(dir_ / "orbitlab.db");
  }
  void TearDown() override {
    manager_.reset();
    refusing_.reset();
    store_.reset();
    fs::remove_all(dir_);
  }
  JobManager& start(unsigned workers = 1, std::size_t capacity = 16, ScenarioRunner run = {},
                    std::size_t queued_per_tenant = 0, unsigned running_per_tenant = 0) {
    JobManagerConfig config;
    config.run = std::move(run);
    config.workers = workers;
    config.queue_capacity = capacity;
    config.max_queued_per_tenant = queued_per_tenant;
    config.max_running_per_tenant = running_per_tenant;
    manager_ = std::make_unique<JobManager>(*store_, metrics_, config);
    manager_->start();
    return *manager_;
  }
  struct Leases {
    std::chrono::milliseconds lease, heartbeat;
  };
  // One worker on `store` (e.g. a fault-injecting wrapper), retrying the store quickly.
  JobManager& start_on(JobStore& store, Leases leases) {
    JobManagerConfig config;
    config.workers = 1;
    config.lease = leases.lease;
    config.heartbeat = leases.heartbeat;
    config.store_retry_interval = 20ms;
    config.queue_poll = 20ms;
    manager_ = std::make_unique<JobManager>(store, metrics_, config);
    manager_->start();
    return *manager_;
  }
  v1::Job wait_for(const std::string& id, std::function<bool(const v1::Job&)> done,
                   std::chrono::milliseconds timeout = 20s) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      v1::Job job = manager_->get(id, kOperator);
      if (done(job) || std::chrono::steady_clock::now() > deadline) return job;
      std::this_thread::sleep_for(5ms);
    }
  }
  static bool terminal(const v1::Job& j) {
    return j.state() == v1::JOB_STATE_SUCCEEDED || j.state() == v1::JOB_STATE_FAILED ||
           j.state() == v1::JOB_STATE_CANCELLED;
  }
  // A fault-injecting wrapper of store_, outliving the manager that uses it (TearDown).
  RefusingStore& refusing_store() {
    refusing_ = std::make_unique<RefusingStore>(*store_);
    return *refusing_;
  }
  fs::path dir_;
  Metrics metrics_;
  std::unique_ptr<SqliteJobStore> store_;
  std::unique_ptr<RefusingStore> refusing_;
  std::unique_ptr<JobManager> manager_;
};

TEST_F(JobManagerTest, InvalidSpecIsRejectedWithFieldsAndNothingIsStored) {
  JobManager& m = start();
  v1::JobSpec spec = orbit_spec(-1, 60);
  spec.mutable_orbit()->clear_apogee_altitude_km();
  try {
    m.submit(spec, kOperator);
    FAIL() << "accepted an invalid spec";
  } catch (const JobError& e) {
    EXPECT_EQ(e.code(), JobError::Code::kInvalidArgument);
    ASSERT_EQ(e.fields().size(), 2u);
    EXPECT_EQ(e.fields()[0].path, "duration_s");
    EXPECT_EQ(e.fields()[1].path, "orbit.apogee_altitude_km");
  }
  EXPECT_TRUE(store_->list_jobs({}, 10, "").jobs.empty());
}

// A tenant sees only its own jobs, and another tenant's job is answered as a missing one.
TEST_F(JobManagerTest, ATenantSeesOnlyItsOwnJobsAndAnOperatorSeesAll) {
  JobManager& m = start();
  const Caller red{"red", false}, blue{"blue", false};
  const v1::Job mine = m.submit(orbit_spec(600, 60), red);
  EXPECT_EQ(mine.tenant(), "red");
  const v1::Job theirs = m.submit(long_spec(), blue);
  EXPECT_EQ(m.get(mine.id(), red).id(), mine.id());
  const auto expect_not_found = [&](auto&& call) {
    try {
      call();
      ADD_FAILURE() << "another tenant's job was visible";
    } catch (const JobError& e) {
      EXPECT_EQ(e.code(), JobError::Code::kNotFound);
      EXPECT_EQ(std::string(e.what()), "no job " + theirs.id());  // as for an unknown id
    }
  };
  expect_not_found([&] { m.get(theirs.id(), red); });
  expect_not_found([&] { m.cancel(theirs.id(), red); });
  expect_not_found([&] { m.result(theirs.id(), red); });
  expect_not_found([&] { JobWatch(m, theirs.id(), red); });
  const JobPage reds = m.list({}, 10, "", red);
  ASSERT_EQ(reds.jobs.size(), 1u);
  EXPECT_EQ(reds.jobs[0].id(), mine.id());
  EXPECT_EQ(m.list({}, 10, "", kOperator).jobs.size(), 2u);
  wait_for(theirs.id(), [](const v1::Job& j) { return j.state() == v1::JOB_STATE_RUNNING; });
  EXPECT_EQ(m.cancel(theirs.id(), kOperator).id(), theirs.id());  // the operator may
  EXPECT_EQ(wait_for(theirs.id(), terminal).state(), v1::JOB_STATE_CANCELLED);
}

TEST_F(JobManagerTest, AcceptedJobIsDurableAndRunsToSuccessWithItsResult) {
  JobManager& m = start();
  const v1::Job accepted = m.submit(orbit_spec(3600, 60), kOperator);
  EXPECT_EQ(accepted.state(), v1::JOB_STATE_QUEUED);
  ASSERT_TRUE(store_->get_job(accepted.id()).has_value());  // durable at acknowledgement
  const v1::Job done = wait_for(accepted.id(), terminal);
  ASSERT_EQ(done.state(), v1::JOB_STATE_SUCCEEDED) << done.error();
  EXPECT_EQ(done.attempt(), 1u);
  EXPECT_DOUBLE_EQ(done.progress(), 1.0);
  const v1::Result result = m.result(accepted.id(), kOperator);
  EXPECT_EQ(result.samples_size(), 61);
  EXPECT_EQ(result.columns_size(), result.samples(0).values_size());
  EXPECT_GT(result.summary_size(), 0);
}

TEST_F(JobManagerTest, CancelStopsARunningJobWithinASecond) {
  JobManager& m = start();
  const v1::Job job = m.submit(long_spec(), kOperator);
  ASSERT_EQ(wait_for(job.id(), [](const v1::Job& j) { return j.state() == v1::JOB_STATE_RUNNING; })
                .state(),
            v1::JOB_STATE_RUNNING);
  const auto t0 = std::chrono::steady_clock::now();
  m.cancel(job.id(), kOperator);
  const v1::Job cancelled = wait_for(job.id(), terminal, 5s);
  EXPECT_EQ(cancelled.state(), v1::JOB_STATE_CANCELLED);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 1s);
  EXPECT_EQ(store_->get_job(job.id())->state(), v1::JOB_STATE_CANCELLED);
  // What the run produced before it stopped is kept, marked partial, without a summary: every
  // sample up to the last one streamed, in order from t = 0.
  const v1::Result partial = m.result(job.id(), kOperator);
  EXPECT_TRUE(partial.partial());
  EXPECT_EQ(partial.summary_size(), 0);
  EXPECT_GT(partial.columns_size(), 0);
  ASSERT_GT(partial.samples_size(), 0);
  EXPECT_EQ(partial.samples(0).t_s(), 0.0);
  for (int k = 1; k < partial.samples_size(); ++k) EXPECT_GT(partial.samples(k).t_s(), partial.samples(k - 1).t_s());
  EXPECT_LT(partial.samples(partial.samples_size() - 1).t_s(), long_spec().duration_s());
}

TEST_F(JobManagerTest, AJobCancelledWhileQueuedHasNoResult) {
  JobManager& m = start(1);
  const v1::Job running = m.submit(long_spec(), kOperator);
  const v1::Job queued = m.submit(long_spec(), kOperator);
  m.cancel(queued.id(), kOperator);
  m.cancel(running.id(), kOperator);
  ASSERT_EQ(wait_for(queued.id(), terminal).state(), v1::JOB_STATE_CANCELLED);
  try {
    m.result(queued.id(), kOperator);
    FAIL() << "a job cancelled before it ran has a result";
  } catch (const JobError& e) {
    EXPECT_EQ(e.code(), JobError::Code::kFailedPrecondition);
  }
}

TEST_F(JobManagerTest, FullQueueRefusesAndQueuedJobCanBeCancelled) {
  JobManager& m = start(/*workers=*/1, /*capacity=*/1);
  const v1::Job running = m.submit(long_spec(), kOperator);
  wait_for(running.id(), [](const v1::Job& j) { return j.state() == v1::JOB_STATE_RUNNING; });
  const v1::Job queued = m.submit(long_spec(), kOperator);
  try {
    m.submit(long_spec(), kOperator);
    FAIL() << "a full queue accepted a job";
  } catch (const JobError& e) {
    EXPECT_EQ(e.code(), JobError::Code::kQueueFull);
  }
  EXPECT_EQ(m.cancel(queued.id(), kOperator).state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(m.queue_depth(), 0u);
  m.cancel(running.id(), kOperator);
  EXPECT_EQ(wait_for(running.id(), terminal).state(), v1::JOB_STATE_CANCELLED);
  try {
    m.cancel(running.id(), kOperator);
    FAIL() << "cancelled a finished job twice";
  } catch (const JobError& e) {
    EXPECT_EQ(e.code(), JobError::Code::kFailedPrecondition);
  }
  EXPECT_THROW(m.get("no-such-job", kOperator), JobError);
}

// #14 item 5: two of one tenant's long jobs no longer hold both workers while another tenant's
// short job waits, and one tenant cannot fill the queue for everyone.
TEST_F(JobManagerTest, TenantsShareTheWorkersAndTheQueue) {
  JobManager& m = start(/*workers=*/2, /*capacity=*/8, {}, /*queued_per_tenant=*/3, /*running_per_tenant=*/1);
  const Caller red{"red", false}, blue{"blue", false};
  std::vector<v1::Job> reds = {m.submit(long_spec(), red)};
  wait_for(reds[0].id(), [](const v1::Job& j) { return j.state() == v1::JOB_STATE_RUNNING; });
  for (int k = 0; k < 3; ++k) reds.push_back(m.submit(long_spec(), red));
  try {
    m.submit(long_spec(), red);
    FAIL() << "red queued more than its 3";
  } catch (const JobError& e) {
    EXPECT_EQ(e.code(), JobError::Code::kQueueFull);
    EXPECT_NE(std::string(e.what()).find("--max-queued-per-tenant"), std::string::npos);
  }
  const v1::Job short_one = m.submit(orbit_spec(600, 60), blue);  // blue still may queue
  EXPECT_EQ(wait_for(short_one.id(), terminal, 10s).state(), v1::JOB_STATE_SUCCEEDED);
  // All the while red ran one job at a time, and the second worker was free for blue.
  EXPECT_EQ(m.get(reds[1].id(), red).state(), v1::JOB_STATE_QUEUED);
  EXPECT_EQ(m.get(reds[0].id(), red).state(), v1::JOB_STATE_RUNNING);
  // Blue's worker counts itself free just after its job's final state: wait for it, bounded.
  for (const auto until = std::chrono::steady_clock::now() + 10s;
       m.busy_workers() != 1u && std::chrono::steady_clock::now() < until;) {
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_EQ(m.busy_workers(), 1u);
  for (const auto& job : reds) m.cancel(job.id(), red);
  EXPECT_EQ(wait_for(reds[0].id(), terminal).state(), v1::JOB_STATE_CANCELLED);
}

// A run that throws, or whose state turns to NaN (the engine throws then, as orbit and attitude
// scenarios do), is FAILED with the reason, and the same worker goes on with the next job.
TEST_F(JobManagerTest, AFailingRunIsFailedWithItsReasonAndTheWorkerGoesOn) {
  JobManager& m = start(1, 16, [](const v1::JobSpec& spec, scenario::SampleSink& sink, scenario::RunControl& control) {
    if (spec.name() == "throws") throw std::logic_error("engine bug");
    if (spec.name() == "nan") {
      sink.on_columns({{"x", "m"}});
      const double finite[] = {1.5};
      sink.on_sample(0, finite);
      const double values[] = {std::numeric_limits<double>::quiet_NaN()};
      sink.on_sample(60, values);
      throw std::runtime_error("state became non-finite at t = 60 s");
    }
    return run_spec(spec, sink, control);
  });
  v1::JobSpec throws = orbit_spec(600, 60), nan = orbit_spec(600, 60), good = orbit_spec(600, 60);
  throws.set_name("throws");
  nan.set_name("nan");
  const v1::Job a = m.submit(throws, kOperator), b = m.submit(nan, kOperator), c = m.submit(good, kOperator);
  const v1::Job failed_a = wait_for(a.id(), terminal), failed_b = wait_for(b.id(), terminal);
  EXPECT_EQ(failed_a.state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(failed_a.error(), "run failed: engine bug");
  EXPECT_EQ(failed_b.state(), v1::JOB_STATE_FAILED);
  EXPECT_NE(failed_b.error().find("non-finite"), std::string::npos);
  // The run's samples up to its failure are its partial result; a run that failed before any
  // sample has none.
  const v1::Result partial = m.result(b.id(), kOperator);
  EXPECT_TRUE(partial.partial());
  ASSERT_EQ(partial.samples_size(), 2);
  EXPECT_EQ(partial.samples(0).values(0), 1.5);
  EXPECT_TRUE(std::isnan(partial.samples(1).values(0)));
  EXPECT_THROW(m.result(a.id(), kOperator), JobError);
  EXPECT_EQ(wait_for(c.id(), terminal).state(), v1::JOB_STATE_SUCCEEDED);
}

TEST_F(JobManagerTest, RecoveryRerunsInterruptedJobsAndGivesUpAfterMaxAttempts) {
  v1::Job interrupted;
  interrupted.set_id("interrupted");
  interrupted.set_state(v1::JOB_STATE_RUNNING);
  interrupted.set_attempt(1);
  interrupted.set_kind("orbit");
  *interrupted.mutable_spec() = orbit_spec(600, 60);
  store_->insert_job(interrupted);
  v1::Job hopeless = interrupted;
  hopeless.set_id("hopeless");
  hopeless.set_attempt(3);
  store_->insert_job(hopeless);

  start();
  const v1::Job rerun = wait_for("interrupted", terminal);
  EXPECT_EQ(rerun.state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(rerun.attempt(), 2u);
  const v1::Job failed = manager_->get("hopeless", kOperator);
  EXPECT_EQ(failed.state(), v1::JOB_STATE_FAILED);
  EXPECT_NE(failed.error().find("interrupted"), std::string::npos) << failed.error();
}

TEST_F(JobManagerTest, ShutdownPutsARunningJobBackInTheQueue) {
  JobManager& m = start();
  const v1::Job job = m.submit(long_spec(), kOperator);
  wait_for(job.id(), [](const v1::Job& j) { return j.state() == v1::JOB_STATE_RUNNING; });
  const auto t0 = std::chrono::steady_clock::now();
  m.shutdown(0ms);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 2s);
  EXPECT_EQ(store_->get_job(job.id())->state(), v1::JOB_STATE_QUEUED);
  try {
    m.submit(orbit_spec(60, 60), kOperator);
    FAIL() << "accepted a job while shut down";
  } catch (const JobError& e) {
    EXPECT_EQ(e.code(), JobError::Code::kUnavailable);
  }
}

// A run longer than a few chunks streams to the store: the live channel never retains more than
// a chunk or so, a watcher that joins mid-run still gets every sample once and in order (the
// start from the store, the rest live), and the stored result and a replay after the end agree.
TEST_F(JobManagerTest, LongRunStreamsToTheStoreAndWatchersStillSeeEverySampleInOrder) {
  JobManager& m = start();
  // 60 days sampled every 60 s: 86401 samples, about 85 chunks.
  const v1::Job job = m.submit(orbit_spec(60 * 86400.0, 60, 10), kOperator);
  wait_for(job.id(), [&](const v1::Job&) {
    auto channel = m.channel(job.id());
    return channel && channel->retained_from() > 4096;  // several chunks already in the store
  });
  std::size_t max_retained = 0;
  std::vector<double> watched;
  JobWatch watch(m, job.id(), kOperator);
  while (!watch.finished()) {
    if (auto channel = m.channel(job.id())) max_retained = std::max(max_retained, channel->retained_count());
    auto event = watch.next(1000ms);
    if (event && event->has_samples()) {
      if (watched.empty()) {
        EXPECT_GT(event->samples().columns_size(), 0);
      }
      for (const auto& s : event->samples().samples()) watched.push_back(s.t_s());
    }
  }
  ASSERT_EQ(watched.size(), 86401u);
  for (std::size_t k = 0; k < watched.size(); ++k) ASSERT_EQ(watched[k], 60.0 * k) << k;
  EXPECT_GT(max_retained, 0u);  // the watch followed the live channel, not a replay
  EXPECT_LE(max_retained, 2048u);
  ASSERT_EQ(wait_for(job.id(), terminal).state(), v1::JOB_STATE_SUCCEEDED);

  const v1::Result result = m.result(job.id(), kOperator);
  ASSERT_EQ(result.samples_size(), 86401);
  std::vector<double> replayed;
  JobWatch replay(m, job.id(), kOperator);
  while (!replay.finished()) {
    auto event = replay.next(1000ms);
    if (event && event->has_samples()) {
      for (const auto& s : event->samples().samples()) replayed.push_back(s.t_s());
    }
  }
  EXPECT_EQ(replayed, watched);
}

// A live watcher that falls too far behind skips to the latest samples and is told how many it
// missed; the run, its stored result and other watchers are unaffected.
TEST_F(JobManagerTest, ASlowLiveWatcherSkipsToTheLatestSamplesAndIsToldHowMany) {
  JobManager& m = start();
  const v1::Job job = m.submit(orbit_spec(60 * 86400.0, 60, 10), kOperator);
  JobWatch watch(m, job.id(), kOperator);
  watch.set_max_lag(3000);
  std::vector<double> seen;
  std::uint64_t dropped = 0;
  int batches = 0;
  while (!watch.finished()) {
    auto event = watch.next(1000ms);
    if (!event || !event->has_samples()) continue;
    dropped += event->samples().dropped();
    for (const auto& s : event->samples().samples()) seen.push_back(s.t_s());
    if (++batches < 20) std::this_thread::sleep_for(50ms);  // a slow reader while the run goes on
  }
  EXPECT_GT(dropped, 0u);
  EXPECT_EQ(seen.size() + dropped, 86401u);
  for (std::size_t k = 1; k < seen.size(); ++k) ASSERT_GT(seen[k], seen[k - 1]) << k;  // in order, no repeats
  ASSERT_EQ(wait_for(job.id(), terminal).state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(m.result(job.id(), kOperator).samples_size(), 86401);
}

// #14 item 7: a job whose QUEUED -> RUNNING write fails (the disk filled after it was accepted)
// waits in the queue, not lost off it until a restart; the manager says the store is failing
// (/readyz answers 503) and the job runs once the store takes writes again.
TEST_F(JobManagerTest, AJobTheStoreCannotMarkRunningWaitsAndRunsWhenWritesSucceedAgain) {
  RefusingStore& refusing = refusing_store();
  JobManagerConfig config;
  config.workers = 1;
  config.store_retry_interval = 20ms;
  manager_ = std::make_unique<JobManager>(refusing, metrics_, config);
  manager_->start();
  EXPECT_TRUE(manager_->store_writable());
  refusing.refuse_updates = true;
  const v1::Job job = manager_->submit(orbit_spec(600, 60), kOperator);
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (manager_->store_writable() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(5ms);
  ASSERT_FALSE(manager_->store_writable());
  EXPECT_EQ(manager_->get(job.id(), kOperator).state(), v1::JOB_STATE_QUEUED);
  EXPECT_EQ(manager_->queue_depth(), 1u);
  refusing.refuse_updates = false;
  EXPECT_EQ(wait_for(job.id(), terminal).state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_TRUE(manager_->store_writable());
}

// A claim committed whose reply never came: nobody here runs it, so its lease must run out
// (not be renewed with the others) and the job run again.
TEST_F(JobManagerTest, AClaimWhoseReplyWasLostRunsAgainAfterItsLease) {
  RefusingStore& refusing = refusing_store();
  refusing.claim_replies_to_lose = 1;
  const v1::Job job = start_on(refusing, {.lease = 1s, .heartbeat = 100ms}).submit(orbit_spec(600, 60), kOperator);
  const v1::Job done = wait_for(job.id(), terminal);
  EXPECT_EQ(done.state(), v1::JOB_STATE_SUCCEEDED) << done.error();
  EXPECT_EQ(done.attempt(), 2u);
}

// A blip shorter than the lease at the very end of a run: the final state is written once the
// store answers, with the result the run produced.
TEST_F(JobManagerTest, AResultWhoseFinalWriteMetABlipIsStoredWhole) {
  RefusingStore& refusing = refusing_store();
  refusing.finishes_to_fail = 1;
  const v1::Job job = start_on(refusing, {.lease = 30s, .heartbeat = 10s}).submit(orbit_spec(3600, 60), kOperator);
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (std::chrono::steady_clock::now() < deadline &&
         (!store_->get_job(job.id()) || store_->get_job(job.id())->state() != v1::JOB_STATE_SUCCEEDED)) {
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_EQ(store_->get_job(job.id())->state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(store_->get_job(job.id())->attempt(), 1u);
  const auto result = store_->get_result(job.id());
  ASSERT_TRUE(result.has_value());
  EXPECT_EQ(result->samples_size(), 61);
  EXPECT_GT(result->summary_size(), 0);
}

// #16 item 2: a campaign run as units through the store (claimed one by one, outputs stored,
// merged by whoever commits the last) stores the result, byte for byte, of its run whole in one
// worker (the in-process path).
TEST_F(JobManagerTest, ACampaignRunAsUnitsStoresTheResultOfItsRunInOneWorker) {
  auto preset = PresetCatalog::built_in().find("s1-mc-circular-a10km");
  ASSERT_TRUE(preset.has_value());
  v1::JobSpec spec = preset->spec();
  spec.set_duration_s(2 * 86400.0);
  spec.mutable_inspection()->mutable_monte_carlo()->set_runs(40);  // 5 units of 8 trials

  JobManager& m = start(2);
  const v1::Job submitted = m.submit(spec, kOperator);
  EXPECT_EQ(submitted.units_total(), 5u);
  const v1::Job done = wait_for(submitted.id(), terminal, 60s);
  ASSERT_EQ(done.state(), v1::JOB_STATE_SUCCEEDED) << done.error();
  EXPECT_EQ(done.units_done(), 5u);
  EXPECT_EQ(done.attempt(), 1u);
  v1::Result as_units = m.result(submitted.id(), kOperator);
  manager_.reset();

  SqliteJobStore whole_store(dir_ / "whole.db");
  JobManagerConfig config;
  config.workers = 2;
  config.run = run_spec;
  JobManager whole(whole_store, metrics_, config);
  whole.start();
  const v1::Job reference = whole.submit(spec, kOperator);
  EXPECT_EQ(reference.units_total(), 0u);
  for (const auto until = std::chrono::steady_clock::now() + 60s;
       !terminal(whole.get(reference.id(), kOperator)) && std::chrono::steady_clock::now() < until;) {
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_EQ(whole.get(reference.id(), kOperator).state(), v1::JOB_STATE_SUCCEEDED);
  v1::Result in_one_worker = whole.result(reference.id(), kOperator);
  whole.shutdown(5s);
  as_units.clear_job_id();
  in_one_worker.clear_job_id();
  EXPECT_GT(as_units.samples_size(), 0);
  EXPECT_EQ(as_units.SerializeAsString(), in_one_worker.SerializeAsString());
}

// The live view of a campaign: its units' rows as they commit (commit order, each named by its
// unit, the columns on the first), then the merged result replayed and the final status.
TEST_F(JobManagerTest, AWatcherOfACampaignSeesEachUnitsRowsAsItCommitsThenTheResult) {
  auto preset = PresetCatalog::built_in().find("s1-mc-circular-a10km");
  ASSERT_TRUE(preset.has_value());
  v1::JobSpec spec = preset->spec();
  spec.set_duration_s(3 * 86400.0);
  auto& mc = *spec.mutable_inspection()->mutable_monte_carlo();
  mc.set_runs(48);  // 6 units of 8 trials, each flown its 3 days: a fraction of a second a unit
  mc.set_run_to_cap(true);
  JobManager& m = start(1);
  const v1::Job job = m.submit(spec, kOperator);
  JobWatch watch(m, job.id(), kOperator);
  std::vector<v1::UnitRows> units;
  std::vector<v1::Sample> replayed;
  std::optional<v1::Job> final;
  for (const auto until = std::chrono::steady_clock::now() + 60s; !watch.finished() && std::chrono::steady_clock::now() < until;) {
    const auto event = watch.next(100ms);
    if (!event) continue;
    if (event->has_unit_rows()) {
      EXPECT_TRUE(replayed.empty()) << "unit " << event->unit_rows().unit() << " after the merged samples";
      units.push_back(event->unit_rows());
    }
    if (event->has_samples()) replayed.insert(replayed.end(), event->samples().samples().begin(), event->samples().samples().end());
    if (event->has_status()) final = event->status();
  }
  ASSERT_TRUE(final.has_value());
  ASSERT_EQ(final->state(), v1::JOB_STATE_SUCCEEDED) << final->error();
  ASSERT_GE(units.size(), 2u) << "the watch began before the first unit committed";
  EXPECT_GT(units[0].columns_size(), 0);
  EXPECT_EQ(units[1].columns_size(), 0);
  std::set<std::uint32_t> seen;
  const v1::Result result = m.result(job.id(), kOperator);
  for (const v1::UnitRows& u : units) {
    EXPECT_TRUE(seen.insert(u.unit()).second) << "unit " << u.unit() << " twice";
    EXPECT_LT(u.unit(), 6u);
    ASSERT_GT(u.samples_size(), 0);
    // Its rows are in the result, as they were sent.
    const auto found = std::find_if(result.samples().begin(), result.samples().end(), [&](const v1::Sample& s) {
      return s.SerializeAsString() == u.samples(0).SerializeAsString();
    });
    ASSERT_NE(found, result.samples().end()) << "unit " << u.unit();
    for (int k = 0; k < u.samples_size(); ++k) {
      EXPECT_EQ((found + k)->SerializeAsString(), u.samples(k).SerializeAsString());
    }
  }
  ASSERT_EQ(replayed.size(), static_cast<std::size_t>(result.samples_size()));  // then the result itself
}

// A campaign run as units and cancelled once some units committed keeps their rows, in unit
// order and as they were sent, as its partial result: no summary, the merge never ran.
TEST_F(JobManagerTest, ACancelledCampaignKeepsItsCommittedUnitsRowsAsItsPartialResult) {
  auto preset = PresetCatalog::built_in().find("s1-mc-circular-a10km");
  ASSERT_TRUE(preset.has_value());
  v1::JobSpec spec = preset->spec();
  spec.set_duration_s(3 * 86400.0);
  auto& mc = *spec.mutable_inspection()->mutable_monte_carlo();
  mc.set_runs(160);  // 20 units of 8 trials, a fraction of a second each: cancelled well before the end
  mc.set_run_to_cap(true);
  JobManager& m = start(1);
  const v1::Job job = m.submit(spec, kOperator);
  JobWatch watch(m, job.id(), kOperator);
  std::vector<v1::UnitRows> units;
  for (const auto until = std::chrono::steady_clock::now() + 60s;
       units.size() < 2 && !watch.finished() && std::chrono::steady_clock::now() < until;) {
    const auto event = watch.next(100ms);
    if (event && event->has_unit_rows()) units.push_back(event->unit_rows());
  }
  ASSERT_GE(units.size(), 2u);
  m.cancel(job.id(), kOperator);
  const v1::Job done = wait_for(job.id(), terminal, 30s);
  ASSERT_EQ(done.state(), v1::JOB_STATE_CANCELLED);
  ASSERT_GE(done.units_done(), 2u);
  ASSERT_LT(done.units_done(), 20u);

  const v1::Result partial = m.result(job.id(), kOperator);
  EXPECT_TRUE(partial.partial());
  EXPECT_EQ(partial.summary_size(), 0);
  ASSERT_EQ(partial.columns_size(), units[0].columns_size());
  for (int k = 0; k < partial.columns_size(); ++k) EXPECT_EQ(partial.columns(k).name(), units[0].columns(k).name());
  std::ptrdiff_t previous = -1;
  std::sort(units.begin(), units.end(), [](const auto& a, const auto& b) { return a.unit() < b.unit(); });
  for (const v1::UnitRows& u : units) {
    const auto found = std::find_if(partial.samples().begin(), partial.samples().end(), [&](const v1::Sample& s) {
      return s.SerializeAsString() == u.samples(0).SerializeAsString();
    });
    ASSERT_NE(found, partial.samples().end()) << "unit " << u.unit();
    EXPECT_GT(found - partial.samples().begin(), previous) << "unit " << u.unit() << " out of order";
    previous = found - partial.samples().begin();
    for (int k = 0; k < u.samples_size(); ++k) EXPECT_EQ((found + k)->SerializeAsString(), u.samples(k).SerializeAsString());
  }
  // A second end does not replace it.
  v1::Result other = partial;
  other.clear_samples();
  EXPECT_FALSE(store_->keep_partial_result(job.id(), other));
}

}  // namespace
}  // namespace orbitlab::server
