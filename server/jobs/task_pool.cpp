#include "server/jobs/task_pool.h"

#include <atomic>
#include <exception>

namespace orbitlab::server {

struct TaskPool::Call {
  int count = 0;
  const std::function<void(int)>* task = nullptr;  // valid while done < count
  std::atomic<int> next{0};
  std::mutex mutex;
  std::condition_variable finished;
  int done = 0;
  std::exception_ptr error;
};

TaskPool::TaskPool(unsigned helpers) {
  for (unsigned k = 0; k < helpers; ++k) {
    threads_.emplace_back([this] {
      for (;;) {
        std::shared_ptr<Call> call;
        {
          std::unique_lock lock(mutex_);
          changed_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
          if (stopping_) return;
          call = std::move(queue_.front());
          queue_.pop_front();
        }
        work(*call);
      }
    });
  }
}

TaskPool::~TaskPool() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  for (auto& t : threads_) t.join();
}

void TaskPool::work(Call& call) {
  for (int i = call.next.fetch_add(1); i < call.count; i = call.next.fetch_add(1)) {
    std::exception_ptr error;
    try {
      (*call.task)(i);
    } catch (...) {
      error = std::current_exception();
    }
    std::lock_guard lock(call.mutex);
    if (error && !call.error) call.error = error;
    if (++call.done == call.count) call.finished.notify_all();
  }
}

void TaskPool::run(int count, const std::function<void(int)>& task) {
  if (count <= 0) return;
  auto call = std::make_shared<Call>();
  call->count = count;
  call->task = &task;
  {
    std::lock_guard lock(mutex_);
    for (std::size_t k = 0; k < threads_.size() && static_cast<int>(k) + 1 < count; ++k) queue_.push_back(call);
  }
  changed_.notify_all();
  work(*call);
  std::unique_lock lock(call->mutex);
  call->finished.wait(lock, [&] { return call->done == call->count; });
  if (call->error) std::rethrow_exception(call->error);
}

}  // namespace orbitlab::server
