#include "server/store/store_import.h"

#include <algorithm>

namespace orbitlab::server {

ImportCounts import_sqlite_store(SqliteJobStore& from, PostgresJobStore& to,
                                 const std::function<void(const ImportCounts&, std::int64_t total)>& progress) {
  // Job records only (results are read one at a time below): newest first as listed, then
  // reversed so that the target numbers them in submission order.
  std::vector<v1::Job> jobs;
  std::string token;
  do {
    JobPage page = from.list_jobs({}, 500, token);
    for (auto& job : page.jobs) jobs.push_back(std::move(job));
    token = page.next_page_token;
  } while (!token.empty());
  std::reverse(jobs.begin(), jobs.end());

  ImportCounts counts;
  constexpr std::int64_t kPage = 16 * 1024;
  for (v1::Job& job : jobs) {
    const bool finished = job.state() == v1::JOB_STATE_SUCCEEDED || job.state() == v1::JOB_STATE_FAILED ||
                          job.state() == v1::JOB_STATE_CANCELLED;
    if (!finished) {
      // Its units are not carried over: it runs again whole (a campaign's own in-process path).
      job.clear_units_total();
      job.clear_units_done();
    }
    std::optional<v1::Result> header;
    if (finished) header = from.get_result_header(job.id());  // a failed or cancelled job's partial one too
    std::int64_t copied = 0;
    const bool imported = to.import_job(job, header, [&](std::int64_t offset) {
      std::vector<v1::Sample> page = from.read_samples(job.id(), offset, kPage);
      copied = offset + static_cast<std::int64_t>(page.size());
      return page;
    });
    if (imported) {
      ++counts.jobs;
      if (header) ++counts.results;
      counts.samples += copied;
    } else {
      ++counts.skipped;
    }
    if (progress) progress(counts, static_cast<std::int64_t>(jobs.size()));
  }
  return counts;
}

}  // namespace orbitlab::server
