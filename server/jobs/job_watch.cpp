#include "server/jobs/job_watch.h"

namespace orbitlab::server {

namespace {
constexpr int kReplayBatch = 2000;

bool is_terminal(v1::JobState s) {
  return s == v1::JOB_STATE_SUCCEEDED || s == v1::JOB_STATE_FAILED ||
         s == v1::JOB_STATE_CANCELLED;
}
}  // namespace

JobWatch::JobWatch(JobManager& manager, const std::string& id) {
  channel_ = manager.channel(id);
  if (channel_) return;
  v1::Job job = manager.get(id);  // throws kNotFound
  if (!is_terminal(job.state())) {
    // The job finished or started between the two looks; its channel is authoritative if any.
    channel_ = manager.channel(id);
    if (channel_) return;
    job = manager.get(id);
  }
  replay_stored(manager, job);
}

void JobWatch::replay_stored(JobManager& manager, const v1::Job& job) {
  if (job.state() == v1::JOB_STATE_SUCCEEDED) {
    const v1::Result result = manager.result(job.id());
    for (int start = 0; start < result.samples_size(); start += kReplayBatch) {
      v1::JobEvent event;
      v1::SampleBatch* batch = event.mutable_samples();
      if (start == 0) *batch->mutable_columns() = result.columns();
      const int end = std::min(result.samples_size(), start + kReplayBatch);
      for (int k = start; k < end; ++k) *batch->add_samples() = result.samples(k);
      replay_.push_back(std::move(event));
    }
  }
  v1::JobEvent status;
  *status.mutable_status() = job;
  replay_.push_back(std::move(status));
}

std::optional<v1::JobEvent> JobWatch::next(std::chrono::milliseconds timeout) {
  if (finished_) return std::nullopt;
  std::optional<v1::JobEvent> event;
  if (channel_) {
    event = channel_->next(cursor_, timeout);
    finished_ = cursor_.finished;
  } else if (!replay_.empty()) {
    event = std::move(replay_.front());
    replay_.pop_front();
    finished_ = replay_.empty();
  }
  if (event) event->set_sequence(++sequence_);
  return event;
}

}  // namespace orbitlab::server
