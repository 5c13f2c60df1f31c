#pragma once
// JobWatch: the event stream of one job as WatchJob and the SSE route deliver it. For a queued
// or running job it follows the live channel from its start (history first, then live); for a
// finished job it replays the stored result and the final status. Sequence numbers count up
// from 1 within one watch.

#include <chrono>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include "server/jobs/job_manager.h"

namespace orbitlab::server {

class JobWatch {
 public:
  // Throws JobError(kNotFound) for an unknown id.
  JobWatch(JobManager& manager, const std::string& id);
  // The next event, or nullopt if none arrived within `timeout` (or the stream is finished).
  std::optional<v1::JobEvent> next(std::chrono::milliseconds timeout);
  bool finished() const { return finished_; }

 private:
  void replay_stored(JobManager& manager, const v1::Job& job);

  std::shared_ptr<const JobChannel> channel_;
  JobChannel::Cursor cursor_;
  std::deque<v1::JobEvent> replay_;
  std::uint64_t sequence_ = 0;
  bool finished_ = false;
};

}  // namespace orbitlab::server
