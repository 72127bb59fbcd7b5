#pragma once
// Persistent worker threads that run one batch of independent items at a time (a VectorEnv step:
// item i steps world i). The calling thread works too, so `threads` is the total. Items are dealt
// statically (thread t runs items t, t + T, ...) and each writes only its own slots, so results
// never depend on the thread count; an exception is rethrown for the lowest failing item.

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
    for (int t = 1; t < threads_; ++t) workers_.emplace_back([this, t] { Work(t); });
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
      pending_ = threads_ - 1;
      ++generation_;
    }
    start_.notify_all();
    Share(0);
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
  void Share(int t) {
    for (std::size_t i = static_cast<std::size_t>(t); i < n_;
         i += static_cast<std::size_t>(threads_)) {
      try {
        (*run_)(i);
      } catch (...) {
        errors_[i] = std::current_exception();
      }
    }
  }

  void Work(int t) {
    std::size_t seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        start_.wait(lock, [&] { return quit_ || generation_ != seen; });
        if (quit_) return;
        seen = generation_;
      }
      Share(t);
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
  std::size_t generation_ = 0;
  int pending_ = 0;
  bool quit_ = false;
  std::vector<std::exception_ptr> errors_;
};

}  // namespace headstart::python
