#include "server/jobs/fair_queue.h"

#include <map>
#include <vector>

#include <gtest/gtest.h>

namespace orbitlab::server {
namespace {

const auto anyone = [](const std::string&) { return true; };

std::vector<std::string> drain(FairQueue& queue) {
  std::vector<std::string> order;
  while (auto next = queue.pop(anyone)) order.push_back(next->tenant + ":" + next->id);
  return order;
}

TEST(FairQueue, TenantsTakeTurnsAndEachKeepsItsOrder) {
  FairQueue queue;
  for (const char* id : {"a1", "a2", "a3", "a4"}) queue.push_back(id, "red");
  queue.push_back("b1", "blue");
  queue.push_back("c1", "green");
  queue.push_back("b2", "blue");
  EXPECT_EQ(queue.size(), 7u);
  EXPECT_EQ(queue.size_of("red"), 4u);
  EXPECT_EQ(drain(queue), (std::vector<std::string>{"red:a1", "blue:b1", "green:c1", "red:a2", "blue:b2",
                                                     "red:a3", "red:a4"}));
  EXPECT_TRUE(queue.empty());
}

TEST(FairQueue, ATenantAtItsCapIsSkippedNotBlocking) {
  FairQueue queue;
  queue.push_back("a1", "red");
  queue.push_back("a2", "red");
  queue.push_back("b1", "blue");
  std::map<std::string, int> running;
  const auto under_one = [&](const std::string& t) { return running[t] < 1; };
  auto first = queue.pop(under_one);
  ASSERT_TRUE(first);
  EXPECT_EQ(first->id, "a1");
  ++running["red"];
  EXPECT_TRUE(queue.any_may_start(under_one));
  auto second = queue.pop(under_one);
  ASSERT_TRUE(second);
  EXPECT_EQ(second->id, "b1") << "red is at its cap: blue goes first";
  ++running["blue"];
  EXPECT_FALSE(queue.any_may_start(under_one));
  EXPECT_FALSE(queue.pop(under_one));
  --running["red"];
  EXPECT_EQ(queue.pop(under_one)->id, "a2");
}

TEST(FairQueue, EraseAndPushFront) {
  FairQueue queue;
  queue.push_back("a1", "red");
  queue.push_back("a2", "red");
  queue.push_back("b1", "blue");
  EXPECT_TRUE(queue.erase("a1"));
  EXPECT_FALSE(queue.erase("a1"));
  EXPECT_TRUE(queue.erase("b1"));
  EXPECT_EQ(queue.size(), 1u);
  queue.push_back("b2", "blue");
  queue.push_front("a0", "red");  // a job that could not start goes first again, red's turn first
  EXPECT_EQ(drain(queue), (std::vector<std::string>{"red:a0", "blue:b2", "red:a2"}));
}

}  // namespace
}  // namespace orbitlab::server
