#pragma once
// JobWatch: the event stream of one job as WatchJob and the SSE route deliver it. For a job
// running here it follows the live channel from its start (history first, read from the store
// where the channel has already let it go, then live); for a finished job it replays the stored
// result in batches and the final status. A job that is queued, or runs on another replica,
// is followed through the store: a status event whenever its state or progress changes, until
// it runs here (then live) or ends (then the replay). A campaign run as units is followed so
// while its units run (on any replica): after each status, the units committed since, one
// UnitRows event each (orbitlab.proto's live view of a campaign). It holds one batch at a time.
// Sequence numbers count up from 1 within one watch.

#include <chrono>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include "server/jobs/job_manager.h"

namespace orbitlab::server {

class JobWatch {
 public:
  // Throws JobError(kNotFound) for an unknown id or a job the caller may not see.
  JobWatch(JobManager& manager, const std::string& id, const Caller& caller);
  // The next event, or nullopt if none arrived within `timeout` (or the stream is finished).
  std::optional<v1::JobEvent> next(std::chrono::milliseconds timeout);
  bool finished() const { return finished_; }
  // A live watcher more than `samples` behind the run skips to the latest samples and is told
  // how many it missed (SampleBatch.dropped); 0: never skip (a stored replay never skips).
  void set_max_lag(std::size_t samples) { max_lag_ = samples; }

 private:
  std::optional<v1::JobEvent> next_stored();
  // Waits (up to `timeout`) for a job that is neither here nor finished to change.
  std::optional<v1::JobEvent> next_elsewhere(std::chrono::milliseconds timeout);
  // Starts following `job`: its live channel if it runs here, the replay if it ended.
  void attach(const v1::Job& job);
  static constexpr std::chrono::milliseconds kStorePoll{1000};  // when no change is heard of
  // The next batch of stored samples from cursor_.samples_sent, with the columns if not yet sent.
  std::optional<v1::JobEvent> stored_batch(const std::vector<v1::Column>& columns,
                                           const std::optional<v1::Column>& abscissa, std::size_t until);
  // Reads the units a campaign committed since the last look into units_pending_.
  void fetch_units(const v1::Job& job);
  std::optional<v1::JobEvent> next_unit();

  JobManager& manager_;
  std::string id_;
  std::shared_ptr<const JobChannel> channel_;
  JobChannel::Cursor cursor_;
  // A finished job: its final status, its result's columns and inline samples (schema-1 stores).
  std::optional<v1::Job> stored_job_;
  std::optional<v1::Job> elsewhere_;  // queued, or running on another replica: last reported
  std::optional<v1::Result> stored_header_;
  bool stored_chunks_done_ = false;
  int inline_sent_ = 0;
  std::uint64_t sequence_ = 0;
  std::size_t max_lag_ = 0;
  std::uint64_t dropped_ = 0;  // skipped, not yet reported
  std::int64_t units_seen_ = 0;  // a campaign's commits delivered (their ordinal)
  std::deque<v1::UnitRows> units_pending_;
  bool unit_columns_sent_ = false;
  bool finished_ = false;
};

}  // namespace orbitlab::server
