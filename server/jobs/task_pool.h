#pragma once
// TaskPool: helper threads on which a running job spreads independent work (Monte Carlo
// trials) through RunControl::parallel_for. The calling worker takes part, so a job progresses
// even when every helper is busy with another job's tasks; a call returns only after each of its
// tasks has finished, and helpers that start late find nothing left and never touch it.

#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace orbitlab::server {

class TaskPool {
 public:
  explicit TaskPool(unsigned helpers);
  ~TaskPool();
  TaskPool(const TaskPool&) = delete;
  TaskPool& operator=(const TaskPool&) = delete;

  // task(0) .. task(count - 1) on the helpers and the calling thread; rethrows the first
  // exception a task threw, after all have finished.
  void run(int count, const std::function<void(int)>& task);
  unsigned helpers() const { return static_cast<unsigned>(threads_.size()); }

 private:
  struct Call;
  static void work(Call& call);

  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::shared_ptr<Call>> queue_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace orbitlab::server
