#include "server/store/job_store.h"

#include <algorithm>
#include <chrono>

namespace orbitlab::server {

std::uint64_t JobStore::version_locked(const std::string& key) const {
  const auto it = change_versions_.find(key);
  // A cleared map starts every key again above what any waiter saw before.
  return (change_epoch_ << 32) + (it == change_versions_.end() ? 0 : it->second);
}

std::uint64_t JobStore::change_version(const std::string& key) const {
  std::lock_guard lock(change_mutex_);
  return version_locked(key);
}

std::uint64_t JobStore::wait_for_change(const std::string& key, std::uint64_t seen, std::chrono::milliseconds timeout) {
  std::unique_lock lock(change_mutex_);
  change_cv_.wait_for(lock, timeout, [&] { return version_locked(key) != seen; });
  return version_locked(key);
}

void JobStore::note_change(const std::string& key) {
  {
    std::lock_guard lock(change_mutex_);
    // Ids of jobs long finished would pile up: past a bound, start again (every waiter wakes once).
    constexpr std::size_t kKeysKept = 10000;
    if (change_versions_.size() >= kKeysKept) {
      change_versions_.clear();
      ++change_epoch_;
    }
    ++change_versions_[key];
  }
  change_cv_.notify_all();
}

}  // namespace orbitlab::server

namespace orbitlab::server::store_rules {

std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string serialize(const google::protobuf::Message& message) {
  std::string bytes;
  if (!message.SerializeToString(&bytes)) throw StoreError("cannot serialize record");
  return bytes;
}

bool is_finished(v1::JobState state) {
  return state == v1::JOB_STATE_SUCCEEDED || state == v1::JOB_STATE_FAILED || state == v1::JOB_STATE_CANCELLED;
}

std::int64_t finished_ms_column(const v1::Job& job) {
  return is_finished(job.state()) ? std::max<std::int64_t>(job.finished_unix_ms(), 1) : 0;
}

std::string name_prefix_upper_bound(const std::string& prefix) { return prefix + "\xF4\x8F\xBF\xBF"; }

std::int64_t parse_page_token(const std::string& token) {
  if (token.empty()) return INT64_MAX;
  try {
    std::size_t used = 0;
    const std::int64_t before = std::stoll(token, &used);
    if (used != token.size() || before <= 0) throw std::invalid_argument("token");
    return before;
  } catch (const std::exception&) {
    throw std::invalid_argument("page_token is not a token this server issued");
  }
}

void mark_claimed(v1::Job& job, std::int64_t now_unix_ms) {
  job.set_state(v1::JOB_STATE_RUNNING);
  job.set_attempt(job.attempt() + 1);
  job.clear_error();
  if (job.units_total() > 0 && job.started_unix_ms() != 0) return;  // its units have run
  job.set_started_unix_ms(now_unix_ms);
  job.set_progress(0);
}

void mark_unit_committed(v1::Job& job, double weight_done, double weight_total) {
  job.set_units_done(job.units_done() + 1);
  job.set_progress(weight_total > 0 ? 0.99 * weight_done / weight_total : 0.99);
}

void mark_unit_failed(v1::Job& job, const std::string& reason, std::int64_t now_unix_ms) {
  job.set_state(v1::JOB_STATE_FAILED);
  job.set_error(reason);
  job.set_finished_unix_ms(now_unix_ms);
}

std::string unit_interrupted_reason(int unit, std::uint32_t attempt) {
  return "unit " + std::to_string(unit) + " was interrupted in " + std::to_string(attempt) +
         " attempts (its runners stopped or lost their lease); not retried again";
}

void mark_reaped(v1::Job& job, bool cancel_requested, std::uint32_t max_attempts, std::int64_t now_unix_ms) {
  if (cancel_requested) {
    job.set_state(v1::JOB_STATE_CANCELLED);
    job.set_error("cancelled by request while running (its runner stopped answering)");
    job.set_finished_unix_ms(now_unix_ms);
  } else if (job.attempt() >= max_attempts) {
    job.set_state(v1::JOB_STATE_FAILED);
    job.set_error("interrupted in " + std::to_string(job.attempt()) +
                  " attempts (server stopped or lost its lease); not retried again");
    job.set_finished_unix_ms(now_unix_ms);
  } else {
    job.set_state(v1::JOB_STATE_QUEUED);
    if (job.units_total() == 0) job.set_progress(0);  // a merge's units stay done
  }
}

std::string encode_chunk(const v1::Sample* first, std::size_t count) {
  v1::SampleBatch batch;
  for (std::size_t k = 0; k < count; ++k) *batch.add_samples() = first[k];
  std::string bytes;
  if (!batch.SerializeToString(&bytes)) throw StoreError("cannot serialize a sample chunk");
  return bytes;
}

bool continue_from_chunk(const std::string& bytes, std::int64_t first, std::int64_t end, std::int64_t& next,
                         std::vector<v1::Sample>& out, const std::string& id) {
  if (first > next) return false;
  v1::SampleBatch batch;
  if (!batch.ParseFromString(bytes)) throw StoreError("job store holds an unreadable sample chunk for " + id);
  for (std::int64_t k = next - first; k < batch.samples_size() && next < end; ++k, ++next) {
    out.push_back(batch.samples(static_cast<int>(k)));
  }
  return true;
}

}  // namespace orbitlab::server::store_rules
