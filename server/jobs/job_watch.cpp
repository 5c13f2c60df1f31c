#include "server/jobs/job_watch.h"


namespace orbitlab::server {

namespace {
constexpr std::size_t kBatch = 2000;

bool is_terminal(v1::JobState s) {
  return s == v1::JOB_STATE_SUCCEEDED || s == v1::JOB_STATE_FAILED ||
         s == v1::JOB_STATE_CANCELLED;
}
}  // namespace

JobWatch::JobWatch(JobManager& manager, const std::string& id, const Caller& caller)
    : manager_(manager), id_(id) {
  attach(manager.get(id, caller));  // throws kNotFound, for another tenant's job too
}

void JobWatch::attach(const v1::Job& job) {
  channel_ = manager_.channel(id_);
  if (channel_) {
    elsewhere_.reset();
    return;
  }
  if (!is_terminal(job.state())) {
    elsewhere_ = job;
    return;
  }
  if (job.state() == v1::JOB_STATE_SUCCEEDED) {
    stored_header_ = manager_.result_header(id_);
  } else {
    try {
      stored_header_ = manager_.result_header(id_);  // the partial result a failed or cancelled run kept
    } catch (const JobError&) {
      // none: the job ended before its first sample, or was cancelled while queued
    }
  }
  stored_job_ = job;
  elsewhere_.reset();
}

std::optional<v1::JobEvent> JobWatch::next_elsewhere(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (bool first = true;; first = false) {
    const std::uint64_t version = manager_.change_version(id_);  // a change after this wakes the wait
    const v1::Job before = *elsewhere_;
    const v1::Job now = manager_.get(id_, Caller::operator_of(""));
    // Read now: the units' outputs go once the job is merged, and this may be its last look.
    fetch_units(now);
    attach(now);
    if (!elsewhere_) return std::nullopt;  // here now, or ended: the caller goes on with that
    if (first && sequence_ == 0) {
      // The first event of a watch is the job's status.
      v1::JobEvent event;
      *event.mutable_status() = now;
      return event;
    }
    if (now.state() != before.state() || now.progress() != before.progress() || now.attempt() != before.attempt()) {
      v1::JobEvent event;
      *event.mutable_status() = now;
      return event;
    }
    if (auto unit = next_unit()) return unit;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left <= std::chrono::milliseconds(0)) return std::nullopt;
    // Woken by a change here or (NOTIFY) on another replica; the poll is for changes not heard.
    manager_.wait_for_change(id_, version, std::min(left, kStorePoll));
  }
}

void JobWatch::fetch_units(const v1::Job& job) {
  if (job.units_total() == 0 || static_cast<std::int64_t>(job.units_done()) <= units_seen_) return;
  // All that are new (a bounded wait for a watcher: units_total at most), so that none is lost
  // when the merge removes the outputs.
  for (;;) {
    constexpr int kUnitsPerRead = 64;
    auto fetched = manager_.committed_units(job, units_seen_, kUnitsPerRead);
    for (auto& [ordinal, rows] : fetched) {
      units_seen_ = ordinal;
      if (!unit_columns_sent_) {
        try {
          manager_.describe_rows(job, rows);
        } catch (const std::exception&) {
          // A spec that plans no more (a later release's): the rows go without their header.
        }
        unit_columns_sent_ = true;
      }
      units_pending_.push_back(std::move(rows));
    }
    if (fetched.size() < static_cast<std::size_t>(kUnitsPerRead)) return;
  }
}

std::optional<v1::JobEvent> JobWatch::next_unit() {
  if (units_pending_.empty()) return std::nullopt;
  v1::JobEvent event;
  *event.mutable_unit_rows() = std::move(units_pending_.front());
  units_pending_.pop_front();
  return event;
}

namespace {
// The first batch a watcher gets carries the columns (and the abscissa, if any).
void add_header_once(v1::SampleBatch& batch, const std::vector<v1::Column>& columns,
                     const std::optional<v1::Column>& abscissa, JobChannel::Cursor& cursor) {
  if (cursor.columns_sent) return;
  for (const auto& c : columns) *batch.add_columns() = c;
  if (abscissa) *batch.mutable_abscissa() = *abscissa;
  cursor.columns_sent = true;
}
}  // namespace

std::optional<v1::JobEvent> JobWatch::stored_batch(const std::vector<v1::Column>& columns,
                                                   const std::optional<v1::Column>& abscissa, std::size_t until) {
  std::vector<v1::Sample> samples =
      manager_.stored_samples(id_, cursor_.samples_sent, std::min(kBatch, until - cursor_.samples_sent));
  if (samples.empty()) return std::nullopt;
  v1::JobEvent event;
  v1::SampleBatch* batch = event.mutable_samples();
  add_header_once(*batch, columns, abscissa, cursor_);
  for (auto& s : samples) *batch->add_samples() = std::move(s);
  cursor_.samples_sent += samples.size();
  return event;
}

std::optional<v1::JobEvent> JobWatch::next_stored() {
  const std::vector<v1::Column> columns =
      stored_header_ ? std::vector<v1::Column>(stored_header_->columns().begin(), stored_header_->columns().end())
                     : std::vector<v1::Column>();
  const std::optional<v1::Column> abscissa =
      stored_header_ && stored_header_->has_abscissa() ? std::optional<v1::Column>(stored_header_->abscissa()) : std::nullopt;
  if (stored_header_ && !stored_chunks_done_) {
    if (auto event = stored_batch(columns, abscissa, SIZE_MAX)) return event;
    stored_chunks_done_ = true;
  }
  if (stored_header_ && inline_sent_ < stored_header_->samples_size()) {
    v1::JobEvent event;
    v1::SampleBatch* batch = event.mutable_samples();
    add_header_once(*batch, columns, abscissa, cursor_);
    const int end = std::min(stored_header_->samples_size(), inline_sent_ + static_cast<int>(kBatch));
    for (; inline_sent_ < end; ++inline_sent_) *batch->add_samples() = stored_header_->samples(inline_sent_);
    return event;
  }
  v1::JobEvent status;
  *status.mutable_status() = *stored_job_;
  finished_ = true;
  return status;
}

std::optional<v1::JobEvent> JobWatch::next(std::chrono::milliseconds timeout) {
  if (finished_) return std::nullopt;
  std::optional<v1::JobEvent> event;
  if (elsewhere_) {
    event = next_elsewhere(timeout);
    if (event || elsewhere_) {
      if (event) event->set_sequence(++sequence_);
      return event;
    }
    // Attached to the live channel or the replay: go on with it now.
  }
  // Units read before the job left "elsewhere" come before its samples.
  if ((event = next_unit())) {
    event->set_sequence(++sequence_);
    return event;
  }
  if (channel_) {
    for (;;) {
      if (max_lag_ > 0) {
        const std::size_t head = channel_->retained_from() + channel_->retained_count();
        if (head > cursor_.samples_sent + max_lag_) {
          const std::size_t resume = head - max_lag_ / 2;  // half the allowance left to catch up
          dropped_ += resume - cursor_.samples_sent;
          cursor_.samples_sent = resume;
        }
      }
      const std::size_t retained = channel_->retained_from();
      if (cursor_.samples_sent < retained) {
        // The channel has let these go: they are durable in the store. If the run was
        // discarded meanwhile (cancelled, failed), they are gone; skip to what is retained.
        event = stored_batch(channel_->columns(), channel_->abscissa(), retained);
        if (event) break;
        cursor_.samples_sent = retained;
      }
      event = channel_->next(cursor_, timeout);
      if (event || cursor_.finished || cursor_.samples_sent >= channel_->retained_from()) break;
    }
    finished_ = cursor_.finished;
    if (finished_) {
      const v1::Job last = channel_->latest_status();
      if (!is_terminal(last.state())) {
        // The run here ended without ending the job (its lease passed to another replica, or
        // it was given back): follow the job on, from its next run's start.
        finished_ = false;
        channel_.reset();
        cursor_ = {};
        elsewhere_ = last;
      }
    }
  } else {
    event = next_stored();
  }
  if (event && event->has_samples() && dropped_ > 0) {
    event->mutable_samples()->set_dropped(dropped_);
    dropped_ = 0;
  }
  if (event) event->set_sequence(++sequence_);
  return event;
}

}  // namespace orbitlab::server
