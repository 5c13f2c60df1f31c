#include "server/jobs/job_channel.h"

#include <thread>

#include <gtest/gtest.h>

namespace orbitlab::server {
namespace {

using std::chrono::milliseconds;

v1::Job status(v1::JobState state) {
  v1::Job job;
  job.set_id("j");
  job.set_state(state);
  return job;
}

v1::Sample sample(double t) {
  v1::Sample s;
  s.set_t_s(t);
  return s;
}

// Drains a channel the way a watcher does; returns (samples seen, states in order).
std::pair<int, std::vector<v1::JobState>> drain(const JobChannel& channel) {
  JobChannel::Cursor cursor;
  int samples = 0;
  std::vector<v1::JobState> states;
  while (!cursor.finished) {
    auto event = channel.next(cursor, milliseconds(2000), 3);
    if (!event) continue;
    if (event->has_samples()) {
      if (samples == 0) {
        EXPECT_EQ(event->samples().columns_size(), 1);
      }
      samples += event->samples().samples_size();
    } else {
      states.push_back(event->status().state());
    }
  }
  return {samples, states};
}

TEST(JobChannel, LateSubscriberGetsHistoryThenFinalStatusAfterAllSamples) {
  JobChannel channel(status(v1::JOB_STATE_QUEUED));
  v1::Column column;
  column.set_name("x");
  channel.set_columns({column});
  channel.publish_status(status(v1::JOB_STATE_RUNNING));
  for (int k = 0; k < 10; ++k) channel.append_sample(sample(k));
  channel.close(status(v1::JOB_STATE_SUCCEEDED));

  const auto [samples, states] = drain(channel);
  EXPECT_EQ(samples, 10);
  ASSERT_FALSE(states.empty());
  EXPECT_EQ(states.back(), v1::JOB_STATE_SUCCEEDED);
}

TEST(JobChannel, LiveSubscriberSeesEverySampleWhileTheProducerRuns) {
  JobChannel channel(status(v1::JOB_STATE_RUNNING));
  v1::Column column;
  column.set_name("x");
  channel.set_columns({column});
  std::thread producer([&] {
    for (int k = 0; k < 500; ++k) channel.append_sample(sample(k));
    channel.close(status(v1::JOB_STATE_SUCCEEDED));
  });
  const auto [samples, states] = drain(channel);
  producer.join();
  EXPECT_EQ(samples, 500);
  EXPECT_EQ(states.back(), v1::JOB_STATE_SUCCEEDED);
}

TEST(JobChannel, NextTimesOutWhenNothingHappens) {
  JobChannel channel(status(v1::JOB_STATE_QUEUED));
  JobChannel::Cursor cursor;
  ASSERT_TRUE(channel.next(cursor, milliseconds(10)).has_value());  // the current status
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(channel.next(cursor, milliseconds(50)).has_value());
  EXPECT_GE(std::chrono::steady_clock::now() - t0, milliseconds(45));
  EXPECT_FALSE(cursor.finished);
}

// Samples durable in the store leave the channel; a cursor behind what is retained is told so
// at once (nullopt without waiting) and never handed a later sample first.
TEST(JobChannel, DiscardedSamplesAreNotServedAndABehindCursorIsNotKeptWaiting) {
  JobChannel channel(status(v1::JOB_STATE_RUNNING));
  channel.set_columns({v1::Column()});
  for (int k = 0; k < 10; ++k) channel.append_sample(sample(k));
  channel.discard_before(6);
  EXPECT_EQ(channel.retained_from(), 6u);
  EXPECT_EQ(channel.retained_count(), 4u);

  JobChannel::Cursor behind;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(channel.next(behind, milliseconds(2000)).has_value());
  EXPECT_LT(std::chrono::steady_clock::now() - t0, milliseconds(500));
  EXPECT_EQ(behind.samples_sent, 0u);

  JobChannel::Cursor caught_up;
  caught_up.samples_sent = 6;  // as after reading 0..5 from the store
  const auto event = channel.next(caught_up, milliseconds(100));
  ASSERT_TRUE(event && event->has_samples());
  ASSERT_EQ(event->samples().samples_size(), 4);
  EXPECT_EQ(event->samples().samples(0).t_s(), 6);
  EXPECT_EQ(event->samples().columns_size(), 1);  // the first batch this cursor gets
  channel.discard_before(100);  // more than retained: drops all, keeps the count
  EXPECT_EQ(channel.retained_from(), 10u);
  EXPECT_EQ(channel.retained_count(), 0u);
}

}  // namespace
}  // namespace orbitlab::server
