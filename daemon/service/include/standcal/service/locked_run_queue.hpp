#pragma once
// The daemon's run queue shared by two threads: the control server's (queue
// requests, queue_requests.hpp) and the queue loop's (queue_daemon.hpp). One
// mutex serialises every use of the RunQueue (one SQLite connection); a
// condition variable lets the loop sleep until something changes (a
// submission, a resume, a cancel) instead of polling the file.
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <utility>

#include "standcal/store/run_queue.hpp"

namespace standcal::service {

class LockedRunQueue {
 public:
  explicit LockedRunQueue(store::RunQueue queue) : queue_(std::move(queue)) {}

  // Calls `use(RunQueue&)` under the lock and returns what it returns.
  template <typename F>
  auto With(F&& use) {
    std::lock_guard lock(mutex_);
    return use(queue_);
  }
  // Something changed: wake the loop.
  void Changed() {
    {
      std::lock_guard lock(mutex_);
      ++generation_;
    }
    changed_.notify_all();
  }
  // Waits until Changed() is called or `timeout` passes.
  void WaitForChange(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    const uint64_t seen = generation_;
    changed_.wait_for(lock, timeout, [&] { return generation_ != seen; });
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  uint64_t generation_ = 0;
  store::RunQueue queue_;
};

}  // namespace standcal::service
