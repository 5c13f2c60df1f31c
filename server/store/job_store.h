#pragma once
// JobStore: the durable record of every accepted job and every finished result.
// Promises: insert_job returns only after the job is on disk (a job is never acknowledged
// before it is durable); complete_job commits the final state and the result atomically (a
// reader sees either no result and a non-terminal state, or both). Thread-safe.
// Failures throw StoreError; the store never terminates the process.

#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "orbitlab/v1/orbitlab.pb.h"

namespace orbitlab::server {

class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct JobPage {
  std::vector<v1::Job> jobs;
  std::string next_page_token;  // empty on the last page
};

class JobStore {
 public:
  virtual ~JobStore() = default;
  virtual void insert_job(const v1::Job& job) = 0;
  // Replaces the stored job record (state, progress, attempt, timestamps, error).
  virtual void update_job(const v1::Job& job) = 0;
  virtual void complete_job(const v1::Job& job, const v1::Result& result) = 0;
  virtual std::optional<v1::Job> get_job(const std::string& id) = 0;
  virtual std::optional<v1::Result> get_result(const std::string& id) = 0;
  // Newest first; state UNSPECIFIED means all. page_token comes from a previous page.
  virtual JobPage list_jobs(v1::JobState state, int page_size, const std::string& page_token) = 0;
  // Oldest first: the order in which recovered jobs are re-queued.
  virtual std::vector<v1::Job> jobs_in_state(v1::JobState state) = 0;
  virtual std::map<v1::JobState, std::int64_t> count_by_state() = 0;
};

}  // namespace orbitlab::server
