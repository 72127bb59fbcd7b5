#pragma once
// Runs a graph of work items on N worker threads: an item starts once every item it depends on
// has finished, the costliest ready item first. Results are the caller's business (each item writes
// its own slot), so output never depends on which thread ran what.

#include <atomic>
#include <cstddef>
#include <functional>
#include <utility>
#include <vector>

namespace headstart::farm {

struct WorkItem {
  double cost = 1.0;
  std::vector<std::size_t> dependencies;  // indices into the item list
};

struct SchedulerOptions {
  int threads = 1;
  double poll_seconds = 0.5;
  // Called on the calling thread about every poll_seconds while items run, and once at the end.
  std::function<void()> poll;
};

/// Runs every item once with run(index) on worker threads. The first exception thrown by an item
/// stops new items from starting; once the running ones return it is rethrown. Items whose
/// dependencies failed or that were never started because `stop` was set are skipped.
/// Returns the number of items that ran to completion. Throws InternalError on a dependency cycle.
std::size_t RunWorkItems(const std::vector<WorkItem>& items,
                         const std::function<void(std::size_t)>& run,
                         const SchedulerOptions& options, const std::atomic<bool>& stop);

/// Worker threads for `requested` (0 = all cores, at least 1).
int ResolveThreadCount(int requested);

/// Where a run's job graph executes. The runner hands its work items to one of these and does not
/// care which; every implementation keeps RunWorkItems' contract (dependencies first, the first
/// exception rethrown once running items return, nothing new started after `stop`).
class Executor {
 public:
  virtual ~Executor() = default;
  /// Returns the number of items that ran to completion.
  virtual std::size_t Run(const std::vector<WorkItem>& items,
                          const std::function<void(std::size_t)>& run,
                          const std::atomic<bool>& stop) = 0;
};

/// Worker threads on this machine (RunWorkItems).
class ThreadPoolExecutor final : public Executor {
 public:
  explicit ThreadPoolExecutor(SchedulerOptions options) : options_(std::move(options)) {}
  std::size_t Run(const std::vector<WorkItem>& items, const std::function<void(std::size_t)>& run,
                  const std::atomic<bool>& stop) override {
    return RunWorkItems(items, run, options_, stop);
  }

 private:
  SchedulerOptions options_;
};

/// Every item on the calling thread, in index order (items list their dependencies before
/// themselves): for tests and for tools that need no threads.
class InlineExecutor final : public Executor {
 public:
  std::size_t Run(const std::vector<WorkItem>& items, const std::function<void(std::size_t)>& run,
                  const std::atomic<bool>& stop) override;
};

}  // namespace headstart::farm
