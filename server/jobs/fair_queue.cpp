#include "server/jobs/fair_queue.h"

#include <algorithm>

namespace orbitlab::server {

void FairQueue::push_back(const std::string& id, const std::string& tenant) {
  auto& line = lines_[tenant];
  if (line.empty()) turn_.push_back(tenant);
  line.push_back(id);
  tenant_of_[id] = tenant;
  ++size_;
}

void FairQueue::push_front(const std::string& id, const std::string& tenant) {
  auto& line = lines_[tenant];
  if (!line.empty()) std::erase(turn_, tenant);
  turn_.push_front(tenant);
  line.push_front(id);
  tenant_of_[id] = tenant;
  ++size_;
}

bool FairQueue::erase(const std::string& id) {
  const auto found = tenant_of_.find(id);
  if (found == tenant_of_.end()) return false;
  const std::string tenant = found->second;
  tenant_of_.erase(found);
  auto& line = lines_[tenant];
  std::erase(line, id);
  if (line.empty()) {
    lines_.erase(tenant);
    std::erase(turn_, tenant);
  }
  --size_;
  return true;
}

std::optional<FairQueue::Entry> FairQueue::pop(const std::function<bool(const std::string& tenant)>& may_start) {
  for (auto it = turn_.begin(); it != turn_.end(); ++it) {
    if (!may_start(*it)) continue;
    const std::string tenant = *it;
    turn_.erase(it);
    auto& line = lines_[tenant];
    std::string id = line.front();
    line.pop_front();
    tenant_of_.erase(id);
    --size_;
    if (line.empty()) {
      lines_.erase(tenant);
    } else {
      turn_.push_back(tenant);
    }
    return Entry{std::move(id), tenant};
  }
  return std::nullopt;
}

bool FairQueue::any_may_start(const std::function<bool(const std::string& tenant)>& may_start) const {
  return std::any_of(turn_.begin(), turn_.end(), may_start);
}

std::size_t FairQueue::size_of(const std::string& tenant) const {
  const auto it = lines_.find(tenant);
  return it == lines_.end() ? 0 : it->second.size();
}

}  // namespace orbitlab::server
