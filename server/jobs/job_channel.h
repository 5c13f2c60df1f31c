#pragma once
// JobChannel: the live stream of one job while it is queued or running. The worker appends
// samples and status snapshots; any number of subscribers read with their own cursor, so a
// slow subscriber never blocks the worker (the worker only takes a short lock to append).
// Samples are indexed from 0 in run order; the channel keeps only those not yet durable in the
// store (the worker discards the rest as it streams them there), so its memory is one chunk.
// A subscriber whose cursor is behind the retained window reads the gap from the store
// (JobWatch does); next() never serves it a later sample first.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <vector>

#include "orbitlab/v1/orbitlab.pb.h"

namespace orbitlab::server {

class JobChannel {
 public:
  explicit JobChannel(v1::Job initial_status);

  void set_columns(std::vector<v1::Column> columns);
  // What the samples are indexed by when not time (sent with the columns).
  void set_abscissa(v1::Column abscissa);
  std::optional<v1::Column> abscissa() const;
  void append_sample(v1::Sample sample);
  // Drops the retained samples with index < `index` (they are durable in the store).
  void discard_before(std::size_t index);
  // Index of the oldest retained sample (= number appended when none is retained).
  std::size_t retained_from() const;
  std::size_t retained_count() const;
  std::vector<v1::Column> columns() const;
  void publish_status(const v1::Job& status);
  // Marks the stream finished after `final_status`; no further events.
  void close(const v1::Job& final_status);

  v1::Job latest_status() const;

  struct Cursor {
    std::size_t samples_sent = 0;
    std::uint64_t status_version_seen = 0;
    bool columns_sent = false;
    bool finished = false;  // the final status was delivered
  };

  // Next event for a subscriber at `cursor`: a batch of at most `max_batch` samples, else a
  // status change. Waits up to `timeout`; nullopt when nothing new arrived in time, the stream
  // is finished (check cursor.finished), or the cursor is behind retained_from().
  std::optional<v1::JobEvent> next(Cursor& cursor, std::chrono::milliseconds timeout,
                                   std::size_t max_batch = 2000) const;

 private:
  std::optional<v1::JobEvent> take_locked(Cursor& cursor, std::size_t max_batch) const;

  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::vector<v1::Column> columns_;
  std::optional<v1::Column> abscissa_;
  std::deque<v1::Sample> samples_;
  std::size_t first_index_ = 0;  // index of samples_.front()
  v1::Job status_;
  std::uint64_t status_version_ = 1;
  bool closed_ = false;
};

}  // namespace orbitlab::server
