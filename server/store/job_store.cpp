#include "server/store/job_store.h"

namespace orbitlab::server::store_rules {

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
  job.set_started_unix_ms(now_unix_ms);
  job.set_progress(0);
  job.clear_error();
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
    job.set_progress(0);
  }
}

}  // namespace orbitlab::server::store_rules
