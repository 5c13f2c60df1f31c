#pragma once
// JobStore: the durable record of every accepted job and every finished result.
// Promises: insert_job returns only after the job is on disk (a job is never acknowledged
// before it is durable); complete_job commits the final state and the result atomically (a
// reader sees either no result and a non-terminal state, or both). Thread-safe.
// A run streams its samples here in chunks (append_samples) while it runs, so that no one holds
// a long run's whole history in memory; the chunks become part of the result only when
// complete_job commits it, and a run that starts again first discards its predecessor's.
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
  // `result` carries the summary and columns; its samples are the appended chunks followed by
  // any samples it holds itself.
  virtual void complete_job(const v1::Job& job, const v1::Result& result) = 0;
  // Samples first_index, first_index + 1, ... of the job's current run.
  virtual void append_samples(const std::string& id, std::int64_t first_index,
                              const std::vector<v1::Sample>& samples) = 0;
  virtual void discard_samples(const std::string& id) = 0;
  // Up to max_count appended samples from index `from` on (fewer at the end, none past it).
  virtual std::vector<v1::Sample> read_samples(const std::string& id, std::int64_t from,
                                               std::int64_t max_count) = 0;
  // How many appended samples the job's current run has (without reading them).
  virtual std::int64_t count_samples(const std::string& id) = 0;
  virtual std::optional<v1::Job> get_job(const std::string& id) = 0;
  // The complete result (summary, columns, every sample) of a SUCCEEDED job.
  virtual std::optional<v1::Result> get_result(const std::string& id) = 0;
  // The same without the appended samples (those are read with read_samples).
  virtual std::optional<v1::Result> get_result_header(const std::string& id) = 0;
  // Newest first; state UNSPECIFIED means all, no tenant every tenant's. page_token comes from a
  // previous page.
  virtual JobPage list_jobs(v1::JobState state, int page_size, const std::string& page_token,
                            const std::optional<std::string>& tenant) = 0;
  // Oldest first: the order in which recovered jobs are re-queued.
  virtual std::vector<v1::Job> jobs_in_state(v1::JobState state) = 0;
  virtual std::map<v1::JobState, std::int64_t> count_by_state() = 0;
  // After a failed write (a full disk): gives back what space it can (e.g. a write-ahead log)
  // so that the next small write may succeed. Best effort, never throws.
  virtual void release_space() {}
};

}  // namespace orbitlab::server
