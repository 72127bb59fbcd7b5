#pragma once
// Persistent worker threads that run one batch of independent items at a time (a VectorEnv step:
// item i steps world i). The calling thread works too, so `threads` is the total. A thread takes
// the next item not yet taken (a world's step costs anything from one decision to a new episode's
// world, so a fixed deal leaves one thread waiting for the other); each item writes only its own
// slots, so results never depend on the thread count or on who ran what. An exception is rethrown
// for the lowest failing item.

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace headstart::python {

class StepPool {
 public:
  explicit StepPool(int threads) : threads_(threads < 1 ? 1 : threads) {
    for (int t = 1; t < threads_; ++t) workers_.emplace_back([this] { Work(); });
  }
  ~StepPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
    }
    start_.notify_all();
    for (std::thread& w : workers_) w.join();
  }
  StepPool(const StepPool&) = delete;
  StepPool& operator=(const StepPool&) = delete;

  int threads() const { return threads_; }

  /// Runs run(i) for i in [0, n) and returns when all are done.
  void Run(std::size_t n, const std::function<void(std::size_t)>& run) {
    errors_.assign(n, nullptr);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      run_ = &run;
      n_ = n;
      next_.store(0, std::memory_order_relaxed);
      pending_ = threads_ - 1;
      ++generation_;
    }
    start_.notify_all();
    Share();
    {
      std::unique_lock<std::mutex> lock(mutex_);
      done_.wait(lock, [this] { return pending_ == 0; });
      run_ = nullptr;
    }
    for (const std::exception_ptr& error : errors_) {
      if (error) std::rethrow_exception(error);
    }
  }

 private:
  void Share() {
    for (std::size_t i = next_.fetch_add(1, std::memory_order_relaxed); i < n_;
         i = next_.fetch_add(1, std::memory_order_relaxed)) {
      try {
        (*run_)(i);
      } catch (...) {
        errors_[i] = std::current_exception();
      }
    }
  }

  void Work() {
    std::size_t seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        start_.wait(lock, [&] { return quit_ || generation_ != seen; });
        if (quit_) return;
        seen = generation_;
      }
      Share();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (--pending_ == 0) done_.notify_one();
      }
    }
  }

  const int threads_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  const std::function<void(std::size_t)>* run_ = nullptr;
  std::size_t n_ = 0;
  std::atomic<std::size_t> next_{0};  // the next item to take
  std::size_t generation_ = 0;
  int pending_ = 0;
  bool quit_ = false;
  std::vector<std::exception_ptr> errors_;
};

}  // namespace headstart::python
