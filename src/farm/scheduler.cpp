#include "farm/scheduler.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>

#include "core/error.hpp"

namespace headstart::farm {

int ResolveThreadCount(int requested) {
  if (requested > 0) return requested;
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

std::size_t RunWorkItems(const std::vector<WorkItem>& items,
                         const std::function<void(std::size_t)>& run,
                         const SchedulerOptions& options, const std::atomic<bool>& stop) {
  const std::size_t n = items.size();
  std::vector<std::size_t> waiting_on(n, 0);
  std::vector<std::vector<std::size_t>> dependants(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (const std::size_t d : items[i].dependencies) {
      HEADSTART_DEMAND(d < n && d != i, "work item dependency out of range");
      ++waiting_on[i];
      dependants[d].push_back(i);
    }
  }
  // Cycle check up front (Kahn's algorithm) so a bad graph fails before any work is done.
  {
    std::vector<std::size_t> pending = waiting_on, queue;
    for (std::size_t i = 0; i < n; ++i)
      if (pending[i] == 0) queue.push_back(i);
    std::size_t seen = 0;
    while (!queue.empty()) {
      const std::size_t i = queue.back();
      queue.pop_back();
      ++seen;
      for (const std::size_t d : dependants[i])
        if (--pending[d] == 0) queue.push_back(d);
    }
    HEADSTART_DEMAND(seen == n, "the job graph has a dependency cycle");
  }

  std::mutex mutex;
  std::condition_variable changed;
  std::vector<std::size_t> ready;
  for (std::size_t i = 0; i < n; ++i)
    if (waiting_on[i] == 0) ready.push_back(i);
  std::size_t running = 0, completed = 0, finished_or_skipped = 0;
  std::exception_ptr failure;

  // Longest first; ties by index so the order is reproducible.
  const auto take_costliest = [&]() {
    auto best = std::max_element(ready.begin(), ready.end(), [&](std::size_t a, std::size_t b) {
      if (items[a].cost != items[b].cost) return items[a].cost < items[b].cost;
      return a > b;
    });
    const std::size_t index = *best;
    ready.erase(best);
    return index;
  };

  // Marks i and everything downstream of it as done without running (a failure or a stop).
  std::function<void(std::size_t)> skip_dependants = [&](std::size_t i) {
    for (const std::size_t d : dependants[i]) {
      if (waiting_on[d] == static_cast<std::size_t>(-1)) continue;
      waiting_on[d] = static_cast<std::size_t>(-1);
      ++finished_or_skipped;
      skip_dependants(d);
    }
  };

  const auto worker = [&]() {
    std::unique_lock lock(mutex);
    while (true) {
      changed.wait(lock, [&] {
        return !ready.empty() || finished_or_skipped == n || failure || stop.load();
      });
      if (failure || stop.load() || (ready.empty() && finished_or_skipped == n)) return;
      const std::size_t index = take_costliest();
      ++running;
      lock.unlock();
      std::exception_ptr error;
      try {
        run(index);
      } catch (...) {
        error = std::current_exception();
      }
      lock.lock();
      --running;
      ++finished_or_skipped;
      if (error) {
        if (!failure) failure = error;
        skip_dependants(index);
      } else {
        ++completed;
        for (const std::size_t d : dependants[index]) {
          if (waiting_on[d] != static_cast<std::size_t>(-1) && --waiting_on[d] == 0)
            ready.push_back(d);
        }
      }
      changed.notify_all();
    }
  };

  const int threads = std::max(1, options.threads);
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads));
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  {
    std::unique_lock lock(mutex);
    const auto period = std::chrono::duration<double>(std::max(0.01, options.poll_seconds));
    while (!(finished_or_skipped == n || ((failure || stop.load()) && running == 0))) {
      changed.wait_for(lock, period);
      if (options.poll) {
        lock.unlock();
        options.poll();
        lock.lock();
      }
      if (stop.load()) changed.notify_all();
    }
  }
  changed.notify_all();
  for (auto& thread : pool) thread.join();
  if (options.poll) options.poll();
  if (failure) std::rethrow_exception(failure);
  return completed;
}

std::size_t InlineExecutor::Run(const std::vector<WorkItem>& items,
                                const std::function<void(std::size_t)>& run,
                                const std::atomic<bool>& stop) {
  std::size_t completed = 0;
  for (std::size_t i = 0; i < items.size(); ++i) {
    for (const std::size_t d : items[i].dependencies) {
      HEADSTART_DEMAND(d < i, "inline executor: a work item must come after its dependencies");
    }
    if (stop.load()) break;
    run(i);
    ++completed;
  }
  return completed;
}

}  // namespace headstart::farm
