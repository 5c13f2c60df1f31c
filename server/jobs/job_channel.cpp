#include "server/jobs/job_channel.h"

namespace orbitlab::server {

JobChannel::JobChannel(v1::Job initial_status) : status_(std::move(initial_status)) {}

void JobChannel::set_columns(std::vector<v1::Column> columns) {
  std::lock_guard lock(mutex_);
  columns_ = std::move(columns);
}

void JobChannel::set_abscissa(v1::Column abscissa) {
  std::lock_guard lock(mutex_);
  abscissa_ = std::move(abscissa);
}

std::optional<v1::Column> JobChannel::abscissa() const {
  std::lock_guard lock(mutex_);
  return abscissa_;
}

void JobChannel::append_sample(v1::Sample sample) {
  {
    std::lock_guard lock(mutex_);
    samples_.push_back(std::move(sample));
  }
  changed_.notify_all();
}

void JobChannel::discard_before(std::size_t index) {
  std::lock_guard lock(mutex_);
  while (!samples_.empty() && first_index_ < index) {
    samples_.pop_front();
    ++first_index_;
  }
}

std::size_t JobChannel::retained_from() const {
  std::lock_guard lock(mutex_);
  return first_index_;
}

std::size_t JobChannel::retained_count() const {
  std::lock_guard lock(mutex_);
  return samples_.size();
}

std::vector<v1::Column> JobChannel::columns() const {
  std::lock_guard lock(mutex_);
  return columns_;
}

void JobChannel::publish_status(const v1::Job& status) {
  {
    std::lock_guard lock(mutex_);
    if (closed_) return;
    status_ = status;
    ++status_version_;
  }
  changed_.notify_all();
}

void JobChannel::close(const v1::Job& final_status) {
  {
    std::lock_guard lock(mutex_);
    status_ = final_status;
    ++status_version_;
    closed_ = true;
  }
  changed_.notify_all();
}

v1::Job JobChannel::latest_status() const {
  std::lock_guard lock(mutex_);
  return status_;
}

std::optional<v1::JobEvent> JobChannel::take_locked(Cursor& cursor, std::size_t max_batch) const {
  // Samples first, so that a terminal status always follows every sample of the run; a cursor
  // behind the retained window gets nothing until it has read the gap from the store.
  if (cursor.samples_sent < first_index_) return std::nullopt;
  const std::size_t appended = first_index_ + samples_.size();
  if (cursor.samples_sent < appended) {
    v1::JobEvent event;
    v1::SampleBatch* batch = event.mutable_samples();
    if (!cursor.columns_sent) {
      for (const auto& c : columns_) *batch->add_columns() = c;
      if (abscissa_) *batch->mutable_abscissa() = *abscissa_;
      cursor.columns_sent = true;
    }
    const std::size_t end = std::min(appended, cursor.samples_sent + max_batch);
    for (std::size_t k = cursor.samples_sent; k < end; ++k) *batch->add_samples() = samples_[k - first_index_];
    cursor.samples_sent = end;
    return event;
  }
  if (cursor.status_version_seen < status_version_) {
    cursor.status_version_seen = status_version_;
    if (closed_) cursor.finished = true;
    v1::JobEvent event;
    *event.mutable_status() = status_;
    return event;
  }
  return std::nullopt;
}

std::optional<v1::JobEvent> JobChannel::next(Cursor& cursor, std::chrono::milliseconds timeout,
                                             std::size_t max_batch) const {
  std::unique_lock lock(mutex_);
  if (cursor.finished) return std::nullopt;
  if (auto event = take_locked(cursor, max_batch)) return event;
  if (cursor.samples_sent < first_index_) return std::nullopt;
  // A zero wait is a look, not a wait: wait_for(0) still enters the kernel and gives up the CPU.
  if (timeout <= std::chrono::milliseconds(0)) return std::nullopt;
  changed_.wait_for(lock, timeout, [&] {
    return cursor.samples_sent < first_index_ + samples_.size() || cursor.samples_sent < first_index_ ||
           cursor.status_version_seen < status_version_;
  });
  return take_locked(cursor, max_batch);
}

}  // namespace orbitlab::server
