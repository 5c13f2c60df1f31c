#pragma once
// FairQueue: the queued job ids of every tenant, taken round robin between tenants (#14 item 5):
// one tenant's hundred jobs do not make another's single job wait behind them. Within a tenant,
// submission order. A tenant at its running cap is skipped until one of its jobs ends.
// Not thread-safe: the JobManager holds its lock around every call.

#include <cstddef>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <string>

namespace orbitlab::server {

class FairQueue {
 public:
  void push_back(const std::string& id, const std::string& tenant);
  // Back to the head of its tenant's line, and that tenant next in turn (a job that could not
  // start, e.g. the store refused the write).
  void push_front(const std::string& id, const std::string& tenant);
  // Removes a queued job; false if it was not queued.
  bool erase(const std::string& id);

  struct Entry {
    std::string id;
    std::string tenant;
  };
  // The next job of the first tenant in turn for which `may_start(tenant)` holds; that tenant
  // goes to the end of the turn. nullopt when nothing may start.
  std::optional<Entry> pop(const std::function<bool(const std::string& tenant)>& may_start);
  bool any_may_start(const std::function<bool(const std::string& tenant)>& may_start) const;

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  std::size_t size_of(const std::string& tenant) const;

 private:
  std::map<std::string, std::deque<std::string>> lines_;  // tenant -> its queued ids
  std::deque<std::string> turn_;                          // tenants with queued jobs, next first
  std::map<std::string, std::string> tenant_of_;          // queued id -> tenant
  std::size_t size_ = 0;
};

}  // namespace orbitlab::server
