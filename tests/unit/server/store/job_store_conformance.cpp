#include "tests/unit/server/store/job_store_conformance.h"

#include <algorithm>
#include <chrono>
#include <thread>

namespace orbitlab::server::testing {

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

void run_with_samples(JobStore& store, const std::string& id, int count) {
  ClaimRules rules;
  rules.owner = "test";
  const auto claimed = store.claim_job(rules);
  ASSERT_TRUE(claimed.has_value());
  ASSERT_EQ(claimed->job.id(), id);
  for (int first = 0; first < count; first += 1000) {
    std::vector<v1::Sample> batch;
    for (int k = first; k < std::min(count, first + 1000); ++k) {
      v1::Sample s;
      s.set_t_s(k);
      for (int v = 0; v < 12; ++v) s.add_values(k * 1.000001 + v);
      batch.push_back(std::move(s));
    }
    store.append_samples(id, claimed->token, first, batch);
  }
  v1::Result header;
  header.set_job_id(id);
  v1::Job done = claimed->job;
  done.set_state(v1::JOB_STATE_SUCCEEDED);
  store.finish_run(done, claimed->token, &header);
}

namespace {

using namespace std::chrono_literals;

v1::Job job(const std::string& id, const std::string& tenant = "", v1::JobState state = v1::JOB_STATE_QUEUED) {
  v1::Job j;
  j.set_id(id);
  j.set_state(state);
  j.set_kind("orbit");
  j.set_tenant(tenant);
  j.mutable_spec()->set_duration_s(60);
  return j;
}

ClaimRules rules(const std::string& owner = "replica-a", std::chrono::milliseconds lease = 30s, unsigned cap = 0) {
  ClaimRules r;
  r.owner = owner;
  r.lease = lease;
  r.max_running_per_tenant = cap;
  return r;
}

// Waits (bounded) until `owner` no longer holds the lease of `id`: leases end on the store's
// clock, so the test waits on the store, not on a sleep of its own.
bool wait_until_expired(JobStore& store, const std::string& owner, std::int64_t token) {
  for (const auto until = std::chrono::steady_clock::now() + 10s; std::chrono::steady_clock::now() < until;) {
    if (store.renew_leases(owner, {token}, 0ms).held.empty()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return false;
}

TEST_P(JobStoreConformance, AnInsertedJobIsReadBackAndADuplicateIdRefused) {
  store_->insert_job(job("a", "red"));
  const auto a = store_->get_job("a");
  ASSERT_TRUE(a.has_value());
  EXPECT_EQ(a->state(), v1::JOB_STATE_QUEUED);
  EXPECT_EQ(a->tenant(), "red");
  EXPECT_EQ(a->spec().duration_s(), 60);
  EXPECT_FALSE(store_->get_job("b").has_value());
  EXPECT_THROW(store_->insert_job(job("a")), StoreError);
  EXPECT_EQ(store_->count_queued(std::nullopt), 1);
  EXPECT_EQ(store_->count_queued(std::string("red")), 1);
  EXPECT_EQ(store_->count_queued(std::string("blue")), 0);
}

TEST_P(JobStoreConformance, ListsNewestFirstByStateAndTenantInPages) {
  for (int k = 0; k < 7; ++k) {
    store_->insert_job(job("j" + std::to_string(k), k % 2 ? "blue" : "red",
                           k % 3 == 2 ? v1::JOB_STATE_SUCCEEDED : v1::JOB_STATE_QUEUED));
  }
  const auto ids = [](const JobPage& p) {
    std::vector<std::string> v;
    for (const auto& j : p.jobs) v.push_back(j.id());
    return v;
  };
  const JobPage first = store_->list_jobs({}, 3, "");
  EXPECT_EQ(ids(first), (std::vector<std::string>{"j6", "j5", "j4"}));
  ASSERT_FALSE(first.next_page_token.empty());
  const JobPage second = store_->list_jobs({}, 3, first.next_page_token);
  EXPECT_EQ(ids(second), (std::vector<std::string>{"j3", "j2", "j1"}));
  const JobPage third = store_->list_jobs({}, 3, second.next_page_token);
  EXPECT_EQ(ids(third), std::vector<std::string>{"j0"});
  EXPECT_TRUE(third.next_page_token.empty());
  EXPECT_EQ(ids(store_->list_jobs({.state = v1::JOB_STATE_SUCCEEDED}, 10, "")), (std::vector<std::string>{"j5", "j2"}));
  EXPECT_EQ(ids(store_->list_jobs({.state = v1::JOB_STATE_QUEUED, .tenant = "red"}, 10, "")),
            (std::vector<std::string>{"j6", "j4", "j0"}));
  EXPECT_EQ(ids(store_->list_jobs({.tenant = "green"}, 10, "")), std::vector<std::string>{});
  EXPECT_THROW(store_->list_jobs({}, 3, "garbage"), std::invalid_argument);
  EXPECT_EQ(store_->count_by_state()[v1::JOB_STATE_QUEUED], 5);
  const auto queued = store_->jobs_in_state(v1::JOB_STATE_QUEUED);
  ASSERT_EQ(queued.size(), 5u);
  EXPECT_EQ(queued.front().id(), "j0");  // oldest first
}

// Filters by kind and name prefix (#19) combine with state, tenant and pages; the prefix is
// bytewise, so case matters and a multi-byte character is matched whole.
TEST_P(JobStoreConformance, ListsFilterByKindAndNamePrefix) {
  const struct {
    const char* id;
    const char* kind;
    const char* name;
    const char* tenant;
  } rows[] = {{"a", "orbit", "orbit-leo-j2-1day", "red"},   {"b", "inspection", "s1-table-2-1", "red"},
              {"c", "orbit", "orbit-leo-drag", "blue"},     {"d", "orbit", "Orbit-leo", "red"},
              {"e", "attitude", "s0-law17", "red"},         {"f", "orbit", "orbit-leo-j2-1day", "red"},
              {"g", "orbit", "\xCE\xB4v-sweep", "red"},     {"h", "orbit", "", "red"}};
  for (const auto& r : rows) {
    v1::Job j = job(r.id, r.tenant);
    j.set_kind(r.kind);
    j.mutable_spec()->set_name(r.name);
    store_->insert_job(j);
  }
  const auto ids = [&](const JobFilter& filter, int page_size = 20, const std::string& token = "") {
    std::vector<std::string> v;
    for (const auto& j : store_->list_jobs(filter, page_size, token).jobs) v.push_back(j.id());
    return v;
  };
  using Ids = std::vector<std::string>;
  EXPECT_EQ(ids({.kind = "orbit"}), (Ids{"h", "g", "f", "d", "c", "a"}));
  EXPECT_EQ(ids({.kind = "inspection"}), Ids{"b"});
  EXPECT_EQ(ids({.kind = "attitude_analysis"}), Ids{});
  EXPECT_EQ(ids({.name_prefix = "orbit-leo"}), (Ids{"f", "c", "a"}));
  EXPECT_EQ(ids({.name_prefix = "orbit-leo-j2-1day"}), (Ids{"f", "a"}));
  EXPECT_EQ(ids({.name_prefix = "Orbit"}), Ids{"d"});
  EXPECT_EQ(ids({.name_prefix = "\xCE\xB4"}), Ids{"g"});
  EXPECT_EQ(ids({.name_prefix = "s"}), (Ids{"e", "b"}));
  EXPECT_EQ(ids({.name_prefix = "x"}), Ids{});
  EXPECT_EQ(ids({.kind = "orbit", .name_prefix = "orbit-leo", .tenant = "red"}), (Ids{"f", "a"}));
  EXPECT_EQ(ids({.state = v1::JOB_STATE_SUCCEEDED, .kind = "orbit"}), Ids{});
  // Pages of a filtered list.
  const JobPage first = store_->list_jobs({.kind = "orbit"}, 4, "");
  ASSERT_EQ(first.jobs.size(), 4u);
  EXPECT_EQ(ids({.kind = "orbit"}, 4, first.next_page_token), (Ids{"c", "a"}));
}

// A finished job is deleted with its result, samples and units' outputs; a queued or running
// one is refused until it ends.
TEST_P(JobStoreConformance, ADeletedJobGoesWithItsResultAndAnUnfinishedOneIsKept) {
  store_->insert_job(job("a"));
  EXPECT_EQ(store_->delete_job("a"), DeleteOutcome::kNotFinished);
  const auto c = store_->claim_job(rules());
  ASSERT_TRUE(c.has_value());
  store_->append_samples("a", c->token, 0, samples(0, 3000));
  EXPECT_EQ(store_->delete_job("a"), DeleteOutcome::kNotFinished);
  v1::Result header;
  header.set_job_id("a");
  header.add_columns()->set_name("x");
  v1::Job done = c->job;
  done.set_state(v1::JOB_STATE_SUCCEEDED);
  done.set_finished_unix_ms(store_rules::now_ms());
  store_->finish_run(done, c->token, &header);
  store_->insert_job(job("b"));
  EXPECT_EQ(store_->delete_job("a"), DeleteOutcome::kDeleted);
  EXPECT_FALSE(store_->get_job("a").has_value());
  EXPECT_FALSE(store_->get_result("a").has_value());
  EXPECT_EQ(store_->count_samples("a"), 0);
  EXPECT_EQ(store_->delete_job("a"), DeleteOutcome::kNotFound);
  EXPECT_TRUE(store_->get_job("b").has_value());
  // A cancelled campaign with committed units' outputs.
  ASSERT_TRUE(store_->request_cancel("b", "by request").has_value());
  v1::Job campaign = job("u");
  campaign.set_units_total(2);
  store_->insert_job_as_units(campaign, {1, 1});
  const auto unit = store_->claim_job(rules());
  ASSERT_TRUE(unit.has_value());
  ASSERT_EQ(unit->job.id(), "u");
  store_->commit_unit(*unit, "output", rules());
  ASSERT_TRUE(store_->request_cancel("u", "by request").has_value());
  EXPECT_EQ(store_->delete_job("u"), DeleteOutcome::kDeleted);
  EXPECT_TRUE(store_->unit_outputs("u").empty());
  store_->reclaim_space();
  EXPECT_EQ(store_->list_jobs({}, 10, "").jobs.size(), 1u);
}

// Retention deletes the jobs that finished before the cut-off, earliest first, in batches;
// unfinished ones stay whatever their age.
TEST_P(JobStoreConformance, RetentionDeletesJobsFinishedBeforeTheCutOffEarliestFirst) {
  const std::int64_t now = store_rules::now_ms();
  const struct {
    const char* id;
    v1::JobState state;
    std::int64_t finished_ago_ms;
  } rows[] = {{"old-1", v1::JOB_STATE_SUCCEEDED, 5000}, {"old-2", v1::JOB_STATE_FAILED, 9000},
              {"old-3", v1::JOB_STATE_CANCELLED, 7000}, {"new", v1::JOB_STATE_SUCCEEDED, 10},
              {"queued", v1::JOB_STATE_QUEUED, 0}};
  for (const auto& r : rows) {
    v1::Job j = job(r.id, "", r.state);
    j.set_created_unix_ms(now - 20000);
    if (r.state != v1::JOB_STATE_QUEUED) j.set_finished_unix_ms(now - r.finished_ago_ms);
    store_->insert_job(j);
  }
  EXPECT_EQ(store_->delete_finished_before(now - 1000, 2), (std::vector<std::string>{"old-2", "old-3"}));
  EXPECT_EQ(store_->delete_finished_before(now - 1000, 2), std::vector<std::string>{"old-1"});
  EXPECT_TRUE(store_->delete_finished_before(now - 1000, 2).empty());
  EXPECT_TRUE(store_->get_job("new").has_value());
  EXPECT_TRUE(store_->get_job("queued").has_value());
  // A job that ends now is past no cut-off yet; cancelled later, it counts from its end.
  ASSERT_TRUE(store_->request_cancel("queued", "by request").has_value());
  EXPECT_TRUE(store_->delete_finished_before(now - 1000, 10).empty());
}

// A periodic task is run by one claimer per period, whoever asks first once it is due.
TEST_P(JobStoreConformance, APeriodicTaskIsHeldByOneClaimerPerPeriod) {
  // A period far longer than these calls take, however busy the machine.
  EXPECT_TRUE(store_->claim_periodic_task("retention", "replica-a", 60s));
  EXPECT_FALSE(store_->claim_periodic_task("retention", "replica-b", 60s));
  EXPECT_FALSE(store_->claim_periodic_task("retention", "replica-a", 60s));
  EXPECT_TRUE(store_->claim_periodic_task("other", "replica-b", 60s));
  // Once due, the next to ask takes it, and holds the others off in turn.
  EXPECT_TRUE(store_->claim_periodic_task("short", "replica-a", 200ms));
  bool taken = false;
  for (const auto until = std::chrono::steady_clock::now() + 10s; !taken && std::chrono::steady_clock::now() < until;) {
    taken = store_->claim_periodic_task("short", "replica-b", 60s);
    if (!taken) std::this_thread::sleep_for(20ms);
  }
  EXPECT_TRUE(taken);
  EXPECT_FALSE(store_->claim_periodic_task("short", "replica-a", 60s));
}

// Claims take the tenant with the fewest running jobs, then the one served longest ago, then
// the oldest job: red's three jobs submitted first do not make blue's wait.
TEST_P(JobStoreConformance, ClaimsTakeTenantsInTurnAndKeepTheRunningCap) {
  for (const auto& [id, tenant] : std::vector<std::pair<std::string, std::string>>{
           {"r1", "red"}, {"r2", "red"}, {"r3", "red"}, {"b1", "blue"}, {"b2", "blue"}}) {
    store_->insert_job(job(id, tenant));
  }
  std::vector<std::string> order;
  std::vector<ClaimedJob> claimed;
  for (int k = 0; k < 2; ++k) {
    auto c = store_->claim_job(rules("a", 30s, /*cap=*/1));
    ASSERT_TRUE(c.has_value());
    order.push_back(c->job.id());
    claimed.push_back(*c);
  }
  EXPECT_EQ(order, (std::vector<std::string>{"r1", "b1"}));
  EXPECT_FALSE(store_->claim_job(rules("b", 30s, 1)).has_value()) << "a tenant at its cap was given a second job";
  // One worker (no cap, one job at a time): red and blue alternate.
  for (auto& c : claimed) {
    c.job.set_state(v1::JOB_STATE_SUCCEEDED);
    store_->finish_run(c.job, c.token, nullptr);
  }
  order.clear();
  std::int64_t last_token = claimed.back().token;
  while (auto c = store_->claim_job(rules())) {
    EXPECT_GT(c->token, last_token);  // tokens only grow
    last_token = c->token;
    order.push_back(c->job.id());
    EXPECT_EQ(c->job.state(), v1::JOB_STATE_RUNNING);
    EXPECT_EQ(c->job.attempt(), 1u);
    EXPECT_GT(c->job.started_unix_ms(), 0);
    EXPECT_EQ(store_->get_job(c->job.id())->state(), v1::JOB_STATE_RUNNING);
    c->job.set_state(v1::JOB_STATE_SUCCEEDED);
    store_->finish_run(c->job, c->token, nullptr);
  }
  EXPECT_EQ(order, (std::vector<std::string>{"r2", "b2", "r3"}));
  EXPECT_EQ(store_->count_queued(std::nullopt), 0);
}

TEST_P(JobStoreConformance, StreamedChunksAreReadAcrossTheirBordersAndJoinTheResult) {
  store_->insert_job(job("a"));
  const auto c = store_->claim_job(rules());
  ASSERT_TRUE(c.has_value());
  store_->append_samples("a", c->token, 0, samples(0, 4));
  store_->append_samples("a", c->token, 4, samples(4, 4));
  store_->append_samples("a", c->token, 8, samples(8, 2));
  EXPECT_EQ(store_->count_samples("a"), 10);
  EXPECT_EQ(times(store_->read_samples("a", 3, 3)), (std::vector<double>{3, 4, 5}));
  EXPECT_EQ(times(store_->read_samples("a", 7, 100)), (std::vector<double>{7, 8, 9}));
  EXPECT_TRUE(store_->read_samples("a", 10, 5).empty());
  EXPECT_TRUE(store_->read_samples("b", 0, 5).empty());
  EXPECT_FALSE(store_->get_result("a").has_value());  // not before the run finishes

  v1::Result header;
  header.set_job_id("a");
  header.add_columns()->set_name("x");
  v1::Job done = c->job;
  done.set_state(v1::JOB_STATE_SUCCEEDED);
  store_->finish_run(done, c->token, &header);
  EXPECT_EQ(store_->get_job("a")->state(), v1::JOB_STATE_SUCCEEDED);
  const auto result = store_->get_result("a");
  ASSERT_TRUE(result.has_value());
  ASSERT_EQ(result->samples_size(), 10);
  for (int k = 0; k < 10; ++k) EXPECT_EQ(result->samples(k).values(0), 10.0 * k);
  EXPECT_EQ(store_->get_result_header("a")->samples_size(), 0);
  EXPECT_EQ(store_->get_result_header("a")->columns(0).name(), "x");
  // The lease ended with the run.
  EXPECT_THROW(store_->append_samples("a", c->token, 10, samples(10, 1)), LeaseLost);
}

// A partial result handed whole (a campaign's committed units, kept after its end): only for a
// FAILED or CANCELLED job without a result, read back across chunk borders, never replaced.
TEST_P(JobStoreConformance, APartialResultIsKeptOnceForAnEndedJobOnly) {
  store_->insert_job(job("p"));
  v1::Result partial;
  partial.set_job_id("p");
  partial.set_partial(true);
  partial.add_columns()->set_name("x");
  for (const v1::Sample& s : samples(0, 2500)) *partial.add_samples() = s;  // three chunks
  EXPECT_FALSE(store_->keep_partial_result("p", partial));  // still queued
  EXPECT_FALSE(store_->get_result("p").has_value());
  ASSERT_TRUE(store_->request_cancel("p", "by request").has_value());
  EXPECT_TRUE(store_->keep_partial_result("p", partial));
  const auto kept = store_->get_result("p");
  ASSERT_TRUE(kept.has_value());
  EXPECT_TRUE(kept->partial());
  ASSERT_EQ(kept->samples_size(), 2500);
  EXPECT_EQ(kept->samples(2499).values(0), 24990.0);
  EXPECT_EQ(store_->count_samples("p"), 2500);
  EXPECT_EQ(times(store_->read_samples("p", 1023, 3)), (std::vector<double>{1023, 1024, 1025}));
  EXPECT_EQ(store_->get_result_header("p")->samples_size(), 0);

  v1::Result other = partial;
  other.clear_samples();
  EXPECT_FALSE(store_->keep_partial_result("p", other));
  EXPECT_EQ(store_->count_samples("p"), 2500);
  EXPECT_FALSE(store_->keep_partial_result("absent", partial));

  // A job that succeeded has its own result.
  store_->insert_job(job("s"));
  const auto c = store_->claim_job(rules());
  ASSERT_TRUE(c.has_value());
  v1::Job done = c->job;
  done.set_state(v1::JOB_STATE_SUCCEEDED);
  v1::Result header;
  header.set_job_id("s");
  store_->finish_run(done, c->token, &header);
  EXPECT_FALSE(store_->keep_partial_result("s", partial));
}

// The fencing promise: once a lease has expired, nothing its holder writes lands, and after a
// re-claim only the new run's writes count.
TEST_P(JobStoreConformance, WritesOfAnExpiredOrReplacedLeaseAreRefused) {
  store_->insert_job(job("a"));
  const auto first = store_->claim_job(rules("paused", 300ms));
  ASSERT_TRUE(first.has_value());
  store_->append_samples("a", first->token, 0, samples(0, 3));
  ASSERT_TRUE(wait_until_expired(*store_, "paused", first->token));
  EXPECT_THROW(store_->append_samples("a", first->token, 3, samples(3, 3)), LeaseLost);
  v1::Job progressed = first->job;
  progressed.set_progress(0.5);
  EXPECT_THROW(store_->update_run(progressed, first->token), LeaseLost);
  EXPECT_FALSE(store_->claim_job(rules("live")).has_value()) << "a RUNNING job was claimed before it was reaped";

  const auto reaped = store_->reap_expired(3);
  ASSERT_EQ(reaped.size(), 1u);
  EXPECT_EQ(reaped[0].state, v1::JOB_STATE_QUEUED);
  const auto second = store_->claim_job(rules("live"));
  ASSERT_TRUE(second.has_value());
  EXPECT_GT(second->token, first->token);
  EXPECT_EQ(second->job.attempt(), 2u);
  EXPECT_EQ(store_->count_samples("a"), 0);  // the first run's samples are gone

  store_->append_samples("a", second->token, 0, samples(100, 2));
  EXPECT_THROW(store_->append_samples("a", first->token, 2, samples(2, 1)), LeaseLost);
  v1::Job late = first->job;
  late.set_state(v1::JOB_STATE_FAILED);
  EXPECT_THROW(store_->finish_run(late, first->token, nullptr), LeaseLost);
  EXPECT_EQ(store_->get_job("a")->state(), v1::JOB_STATE_RUNNING);
  v1::Job done = second->job;
  done.set_state(v1::JOB_STATE_SUCCEEDED);
  v1::Result header;
  header.set_job_id("a");
  store_->finish_run(done, second->token, &header);
  const auto result = store_->get_result("a");
  ASSERT_TRUE(result.has_value());
  EXPECT_EQ(times({result->samples().begin(), result->samples().end()}), (std::vector<double>{100, 101}));
  EXPECT_TRUE(store_->renew_leases("paused", {first->token, second->token}, 30s).held.empty());
}

TEST_P(JobStoreConformance, ARenewedLeaseOutlivesItsFirstExpiryAndCarriesCancelRequests) {
  store_->insert_job(job("a"));
  store_->insert_job(job("b"));
  const auto claimed_at = std::chrono::steady_clock::now();
  const auto a = store_->claim_job(rules("me", 2s));
  ASSERT_TRUE(a.has_value());
  const std::vector<std::int64_t> mine{a->token};
  EXPECT_EQ(store_->renew_leases("me", mine, 30s).held, mine);
  // Past the first expiry (with a margin for the store's clock): the renewal is what holds it.
  std::this_thread::sleep_until(claimed_at + 2500ms);
  EXPECT_EQ(store_->renew_leases("me", mine, 0ms).held, mine);
  EXPECT_TRUE(store_->reap_expired(3).empty());
  EXPECT_TRUE(store_->renew_leases("someone-else", mine, 30s).held.empty());

  const auto flagged = store_->request_cancel("a", "cancelled by request before it started");
  ASSERT_TRUE(flagged.has_value());
  EXPECT_EQ(flagged->outcome, CancelRequest::Outcome::kFlagged);
  EXPECT_EQ(flagged->job.state(), v1::JOB_STATE_RUNNING);
  EXPECT_EQ(store_->renew_leases("me", mine, 0ms).cancel_requested, mine);

  const auto queued = store_->request_cancel("b", "cancelled by request before it started");
  ASSERT_TRUE(queued.has_value());
  EXPECT_EQ(queued->outcome, CancelRequest::Outcome::kCancelled);
  EXPECT_EQ(store_->get_job("b")->state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(store_->get_job("b")->error(), "cancelled by request before it started");
  EXPECT_EQ(store_->request_cancel("b", "again")->outcome, CancelRequest::Outcome::kAlreadyFinished);
  EXPECT_FALSE(store_->request_cancel("nobody", "x").has_value());
}

// A claim whose holder lost track of it (its commit went through, the reply did not arrive) is
// not kept alive by the holder's renewals of its other runs: it expires and is run again.
TEST_P(JobStoreConformance, OnlyTheNamedRunsAreRenewed) {
  store_->insert_job(job("a"));
  store_->insert_job(job("b"));
  const auto claimed_at = std::chrono::steady_clock::now();
  const auto a = store_->claim_job(rules("me", 1s));
  const auto orphan = store_->claim_job(rules("me", 1s));
  ASSERT_TRUE(a && orphan);
  EXPECT_EQ(store_->renew_leases("me", {a->token}, 30s).held, std::vector<std::int64_t>{a->token});
  std::this_thread::sleep_until(claimed_at + 1500ms);
  ASSERT_TRUE(wait_until_expired(*store_, "me", orphan->token));
  const auto reaped = store_->reap_expired(3);
  ASSERT_EQ(reaped.size(), 1u);
  EXPECT_EQ(reaped[0].id, orphan->job.id());
  EXPECT_EQ(store_->get_job(a->job.id())->state(), v1::JOB_STATE_RUNNING);
}

TEST_P(JobStoreConformance, ExpiredRunsAreRequeuedUntilTheirLastAttemptAndCancelledOnesEnd) {
  store_->insert_job(job("a"));
  for (std::uint32_t attempt = 1; attempt <= 2; ++attempt) {
    const auto c = store_->claim_job(rules("dies", 200ms));
    ASSERT_TRUE(c.has_value());
    EXPECT_EQ(c->job.attempt(), attempt);
    ASSERT_TRUE(wait_until_expired(*store_, "dies", c->token));
    const auto reaped = store_->reap_expired(2);
    ASSERT_EQ(reaped.size(), 1u);
    EXPECT_EQ(reaped[0].state, attempt < 2 ? v1::JOB_STATE_QUEUED : v1::JOB_STATE_FAILED);
  }
  EXPECT_EQ(store_->get_job("a")->state(), v1::JOB_STATE_FAILED);
  EXPECT_NE(store_->get_job("a")->error().find("2 attempts"), std::string::npos);

  store_->insert_job(job("b"));
  const auto b = store_->claim_job(rules("dies", 200ms));
  ASSERT_TRUE(b.has_value());
  ASSERT_EQ(store_->request_cancel("b", "x")->outcome, CancelRequest::Outcome::kFlagged);
  ASSERT_TRUE(wait_until_expired(*store_, "dies", b->token));
  ASSERT_EQ(store_->reap_expired(3).size(), 1u);
  EXPECT_EQ(store_->get_job("b")->state(), v1::JOB_STATE_CANCELLED);  // not run again

  // A job RUNNING with no lease at all (a store from before leases) is reaped at once.
  store_->insert_job(job("c", "", v1::JOB_STATE_RUNNING));
  const auto reaped = store_->reap_expired(3);
  ASSERT_EQ(reaped.size(), 1u);
  EXPECT_EQ(reaped[0].id, "c");
  EXPECT_EQ(store_->get_job("c")->state(), v1::JOB_STATE_QUEUED);
}

TEST_P(JobStoreConformance, ARunEndedWithoutResultLeavesNoSamplesAndARerunStartsAfresh) {
  store_->insert_job(job("a"));
  auto c = store_->claim_job(rules());
  ASSERT_TRUE(c.has_value());
  store_->append_samples("a", c->token, 0, samples(0, 5));
  c->job.set_state(v1::JOB_STATE_QUEUED);  // a drain that gave it back
  store_->finish_run(c->job, c->token, nullptr);
  EXPECT_EQ(store_->count_samples("a"), 0);
  EXPECT_EQ(store_->get_job("a")->state(), v1::JOB_STATE_QUEUED);
  auto again = store_->claim_job(rules());
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->job.attempt(), 2u);
  store_->append_samples("a", again->token, 0, samples(100, 2));
  EXPECT_EQ(times(store_->read_samples("a", 0, 10)), (std::vector<double>{100, 101}));
  again->job.set_state(v1::JOB_STATE_FAILED);
  again->job.set_error("run failed: x");
  store_->finish_run(again->job, again->token, nullptr);
  EXPECT_EQ(store_->count_samples("a"), 0);
  EXPECT_FALSE(store_->get_result("a").has_value());
  EXPECT_EQ(store_->get_job("a")->error(), "run failed: x");
}

TEST_P(JobStoreConformance, ProgressOfARunIsStoredUnderItsLease) {
  store_->insert_job(job("a"));
  auto c = store_->claim_job(rules());
  ASSERT_TRUE(c.has_value());
  c->job.set_progress(0.25);
  store_->update_run(c->job, c->token);
  EXPECT_DOUBLE_EQ(store_->get_job("a")->progress(), 0.25);
  EXPECT_EQ(store_->get_job("a")->state(), v1::JOB_STATE_RUNNING);
  EXPECT_THROW(store_->update_run(c->job, c->token + 1000), LeaseLost);
}


// --- units (#16) ---

v1::Job campaign(const std::string& id, int units, const std::string& tenant = "") {
  v1::Job j = job(id, tenant);
  j.set_kind("inspection");
  j.set_units_total(static_cast<std::uint32_t>(units));
  return j;
}

// Commits a claimed unit with the output "out-<unit>"; the merge claim if it was the last.
std::optional<ClaimedJob> commit(JobStore& store, const ClaimedJob& unit, const std::string& owner = "replica-a") {
  return store.commit_unit(unit, "out-" + std::to_string(unit.unit), rules(owner));
}

TEST_P(JobStoreConformance, UnitsAreClaimedOneByOneAndWhoeverCommitsTheLastMerges) {
  store_->insert_job_as_units(campaign("c", 3), {1, 1, 2});
  EXPECT_EQ(store_->get_job("c")->state(), v1::JOB_STATE_QUEUED);
  std::vector<ClaimedJob> units;
  for (int k = 0; k < 3; ++k) {
    auto u = store_->claim_job(rules(k == 1 ? "replica-b" : "replica-a"));
    ASSERT_TRUE(u.has_value());
    EXPECT_EQ(u->unit, k);
    EXPECT_EQ(u->unit_attempt, 1u);
    EXPECT_FALSE(u->merge);
    units.push_back(*u);
  }
  EXPECT_FALSE(store_->claim_job(rules()).has_value());
  const v1::Job running = *store_->get_job("c");
  EXPECT_EQ(running.state(), v1::JOB_STATE_RUNNING);
  EXPECT_EQ(running.attempt(), 1u);
  EXPECT_GT(running.started_unix_ms(), 0);
  // Held by their claimers, each renewable by its own owner only.
  EXPECT_EQ(store_->renew_leases("replica-b", {units[0].token, units[1].token}, 30s).held,
            std::vector<std::int64_t>{units[1].token});

  EXPECT_FALSE(commit(*store_, units[2]).has_value());
  EXPECT_NEAR(store_->get_job("c")->progress(), 0.99 * 2 / 4, 1e-12);  // by weight
  EXPECT_EQ(store_->get_job("c")->units_done(), 1u);
  EXPECT_FALSE(commit(*store_, units[0]).has_value());
  EXPECT_THROW(commit(*store_, units[0]), LeaseLost);  // once only
  const auto merge = commit(*store_, units[1], "replica-b");
  ASSERT_TRUE(merge.has_value());
  EXPECT_TRUE(merge->merge);
  EXPECT_EQ(merge->unit, -1);
  EXPECT_EQ(store_->get_job("c")->units_done(), 3u);
  EXPECT_EQ(store_->renew_leases("replica-b", {merge->token}, 30s).held, std::vector<std::int64_t>{merge->token});
  EXPECT_FALSE(store_->claim_job(rules()).has_value());
  EXPECT_EQ(store_->unit_outputs("c"), (std::vector<std::string>{"out-0", "out-1", "out-2"}));
  // In commit order, for live views: 2, 0, 1.
  const auto committed = store_->committed_units("c", 0, 10);
  ASSERT_EQ(committed.size(), 3u);
  EXPECT_EQ((std::vector<int>{committed[0].unit, committed[1].unit, committed[2].unit}), (std::vector<int>{2, 0, 1}));
  EXPECT_EQ((std::vector<std::int64_t>{committed[0].ordinal, committed[2].ordinal}), (std::vector<std::int64_t>{1, 3}));
  EXPECT_EQ(committed[1].output, "out-0");
  const auto after_two = store_->committed_units("c", 2, 10);
  ASSERT_EQ(after_two.size(), 1u);
  EXPECT_EQ(after_two[0].unit, 1);
  EXPECT_EQ(store_->committed_units("c", 0, 1).size(), 1u);

  // The merge is a run of the job: fenced writes, then its result.
  store_->append_samples("c", merge->token, 0, samples(0, 2));
  v1::Job done = merge->job;
  done.set_state(v1::JOB_STATE_SUCCEEDED);
  v1::Result header;
  header.set_job_id("c");
  store_->finish_run(done, merge->token, &header);
  EXPECT_EQ(store_->get_job("c")->state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(store_->get_result("c")->samples_size(), 2);
  EXPECT_TRUE(store_->reap_expired(3).empty());  // nothing of it runs again
  // The outputs stay readable a while (kUnitOutputsKept) for a watcher's last look.
  EXPECT_EQ(store_->committed_units("c", 2, 10).size(), 1u);
}

TEST_P(JobStoreConformance, ALostUnitRunsAgainAloneUntilItsLastAttemptFailsTheJob) {
  store_->insert_job_as_units(campaign("c", 2), {1, 1});
  const auto lost = store_->claim_job(rules("dies", 200ms));
  const auto kept = store_->claim_job(rules("lives"));
  ASSERT_TRUE(lost && kept);
  EXPECT_FALSE(commit(*store_, *kept, "lives").has_value());
  ASSERT_TRUE(wait_until_expired(*store_, "dies", lost->token));
  const auto reaped = store_->reap_expired(2);
  ASSERT_EQ(reaped.size(), 1u);
  EXPECT_EQ(reaped[0].unit, 0);
  EXPECT_EQ(reaped[0].state, v1::JOB_STATE_QUEUED);
  EXPECT_EQ(store_->get_job("c")->state(), v1::JOB_STATE_RUNNING);  // the job goes on

  const auto again = store_->claim_job(rules("dies", 200ms));
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->unit, 0);
  EXPECT_EQ(again->unit_attempt, 2u);
  EXPECT_GT(again->token, lost->token);
  EXPECT_THROW(commit(*store_, *lost, "dies"), LeaseLost);  // the first run's output is refused
  ASSERT_TRUE(wait_until_expired(*store_, "dies", again->token));
  ASSERT_EQ(store_->reap_expired(2).size(), 1u);
  const v1::Job failed = *store_->get_job("c");
  EXPECT_EQ(failed.state(), v1::JOB_STATE_FAILED);
  EXPECT_NE(failed.error().find("unit 0 was interrupted in 2 attempts"), std::string::npos) << failed.error();
  EXPECT_EQ(store_->committed_units("c", 0, 10).size(), 1u);  // the unit that committed, for watchers
  EXPECT_FALSE(store_->claim_job(rules()).has_value());
}

TEST_P(JobStoreConformance, CancellingAJobWhoseUnitsRunEndsItAndTheirLeases) {
  store_->insert_job_as_units(campaign("c", 3), {1, 1, 1});
  const auto u0 = store_->claim_job(rules());
  ASSERT_TRUE(u0.has_value());
  const auto request = store_->request_cancel("c", "cancelled by request while running");
  ASSERT_TRUE(request.has_value());
  EXPECT_EQ(request->outcome, CancelRequest::Outcome::kCancelled);
  EXPECT_EQ(store_->get_job("c")->state(), v1::JOB_STATE_CANCELLED);
  EXPECT_TRUE(store_->renew_leases("replica-a", {u0->token}, 30s).held.empty());
  EXPECT_THROW(commit(*store_, *u0), LeaseLost);
  EXPECT_FALSE(store_->claim_job(rules()).has_value());
  EXPECT_TRUE(store_->reap_expired(3).empty());

  store_->insert_job_as_units(campaign("q", 2), {1, 1});  // queued: cancelled before any unit ran
  EXPECT_EQ(store_->request_cancel("q", "x")->outcome, CancelRequest::Outcome::kCancelled);
  EXPECT_FALSE(store_->claim_job(rules()).has_value());
}

TEST_P(JobStoreConformance, AFailedUnitFailsItsJobAndAReleasedOneIsClaimedAgainUncounted) {
  store_->insert_job_as_units(campaign("c", 2), {1, 1});
  const auto u0 = store_->claim_job(rules());
  ASSERT_TRUE(u0.has_value());
  store_->release_unit(*u0);  // its runner shuts down
  const auto again = store_->claim_job(rules());
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->unit, 0);
  EXPECT_EQ(again->unit_attempt, 1u);
  EXPECT_THROW(store_->release_unit(*u0), LeaseLost);
  store_->fail_unit(*again, "unit 0 failed: no convergence");
  const v1::Job failed = *store_->get_job("c");
  EXPECT_EQ(failed.state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(failed.error(), "unit 0 failed: no convergence");
  EXPECT_GT(failed.finished_unix_ms(), 0);
  EXPECT_FALSE(store_->claim_job(rules()).has_value());
}

// The fairness of #15 holds for units: a tenant's many units are its work, like jobs, and a
// tenant with fewer running goes first (#16: "a 10 000-unit job of one tenant does not starve
// another's single job").
TEST_P(JobStoreConformance, ATenantsManyUnitsDoNotStarveAnotherTenantsJob) {
  store_->insert_job_as_units(campaign("big", 10000, "red"), std::vector<double>(10000, 1.0));
  store_->insert_job(job("small", "blue"));
  const auto first = store_->claim_job(rules());
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->job.id(), "big");  // the oldest work
  const auto second = store_->claim_job(rules());
  ASSERT_TRUE(second.has_value());
  EXPECT_EQ(second->job.id(), "small");  // blue had none running
  EXPECT_EQ(second->unit, -1);
  // At the per-tenant cap, red's units wait for red's running ones.
  EXPECT_FALSE(store_->claim_job(rules("replica-a", 30s, 1)).has_value());
  EXPECT_TRUE(store_->claim_job(rules("replica-a", 30s, 2)).has_value());
}

TEST_P(JobStoreConformance, AMergeWhoseLeaseRunsOutIsClaimedAgainAsAMerge) {
  store_->insert_job_as_units(campaign("c", 1), {1});
  const auto u = store_->claim_job(rules());
  ASSERT_TRUE(u.has_value());
  const auto merge = store_->commit_unit(*u, "out-0", rules("dies", 200ms));
  ASSERT_TRUE(merge.has_value());
  ASSERT_TRUE(wait_until_expired(*store_, "dies", merge->token));
  ASSERT_EQ(store_->reap_expired(3).size(), 1u);
  EXPECT_EQ(store_->get_job("c")->state(), v1::JOB_STATE_QUEUED);
  const auto again = store_->claim_job(rules());
  ASSERT_TRUE(again.has_value());
  EXPECT_TRUE(again->merge);
  EXPECT_EQ(again->job.attempt(), 2u);
  EXPECT_EQ(store_->unit_outputs("c"), std::vector<std::string>{"out-0"});
  EXPECT_NEAR(again->job.progress(), 0.99, 1e-12);
}

}  // namespace
}  // namespace orbitlab::server::testing
