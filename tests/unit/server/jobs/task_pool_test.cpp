#include "server/jobs/task_pool.h"

#include <atomic>
#include <chrono>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace orbitlab::server {
namespace {

TEST(TaskPool, RunsEveryTaskOnceAcrossTheHelpersAndTheCaller) {
  TaskPool pool(2);
  std::vector<std::atomic<int>> runs(200);
  std::mutex mutex;
  std::set<std::thread::id> threads;
  pool.run(200, [&](int k) {
    runs[k]++;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
    std::lock_guard lock(mutex);
    threads.insert(std::this_thread::get_id());
  });
  for (const auto& r : runs) EXPECT_EQ(r.load(), 1);
  EXPECT_GE(threads.size(), 2u);  // the work was shared
}

TEST(TaskPool, RethrowsAfterEveryTaskFinished) {
  TaskPool pool(1);
  std::atomic<int> finished{0};
  EXPECT_THROW(pool.run(50,
                        [&](int k) {
                          finished++;
                          if (k == 7) throw std::runtime_error("trial 7 failed");
                        }),
               std::runtime_error);
  EXPECT_EQ(finished.load(), 50);
}

// Two jobs sharing one helper both complete; the caller alone suffices when the helper is busy.
TEST(TaskPool, ConcurrentCallersShareTheHelpers) {
  TaskPool pool(1);
  std::atomic<int> a{0}, b{0};
  std::thread other([&] { pool.run(100, [&](int) { a++; std::this_thread::sleep_for(std::chrono::microseconds(100)); }); });
  pool.run(100, [&](int) { b++; std::this_thread::sleep_for(std::chrono::microseconds(100)); });
  other.join();
  EXPECT_EQ(a.load(), 100);
  EXPECT_EQ(b.load(), 100);
  pool.run(0, [](int) { FAIL(); });
}

}  // namespace
}  // namespace orbitlab::server
