#include "farm/scheduler.hpp"

#include <gtest/gtest.h>

#include <mutex>
#include <stdexcept>
#include <thread>

#include "core/error.hpp"

namespace headstart::farm {
namespace {

TEST(Scheduler, RunsEveryItemOnceAfterItsDependencies) {
  // A diamond plus independent items: 0 -> {1, 2} -> 3.
  std::vector<WorkItem> items(6);
  items[1].dependencies = {0};
  items[2].dependencies = {0};
  items[3].dependencies = {1, 2};
  std::mutex mutex;
  std::vector<std::size_t> order;
  std::vector<int> runs(items.size(), 0);
  std::atomic<bool> stop{false};
  for (int threads : {1, 2, 3}) {
    order.clear();
    std::fill(runs.begin(), runs.end(), 0);
    const std::size_t done = RunWorkItems(
        items,
        [&](std::size_t i) {
          std::lock_guard lock(mutex);
          order.push_back(i);
          ++runs[i];
        },
        {threads, 0.01, nullptr}, stop);
    EXPECT_EQ(done, items.size());
    for (int r : runs) EXPECT_EQ(r, 1);
    const auto pos = [&](std::size_t i) {
      return std::find(order.begin(), order.end(), i) - order.begin();
    };
    EXPECT_LT(pos(0), pos(1));
    EXPECT_LT(pos(0), pos(2));
    EXPECT_LT(pos(1), pos(3));
    EXPECT_LT(pos(2), pos(3));
  }
}

TEST(Scheduler, OneThreadStartsTheCostliestReadyItemFirst) {
  std::vector<WorkItem> items(4);
  items[0].cost = 1;
  items[1].cost = 5;
  items[2].cost = 3;
  items[3].cost = 5;
  std::vector<std::size_t> order;
  std::atomic<bool> stop{false};
  RunWorkItems(
      items, [&](std::size_t i) { order.push_back(i); }, {1, 0.01, nullptr}, stop);
  EXPECT_EQ(order, (std::vector<std::size_t>{1, 3, 2, 0}));
}

TEST(Scheduler, AFailureIsRethrownAndItsDependantsDoNotRun) {
  std::vector<WorkItem> items(3);
  items[1].dependencies = {0};
  std::atomic<int> ran_dependant{0};
  std::atomic<bool> stop{false};
  EXPECT_THROW(RunWorkItems(
                   items,
                   [&](std::size_t i) {
                     if (i == 0) throw std::runtime_error("boom");
                     if (i == 1) ++ran_dependant;
                   },
                   {2, 0.01, nullptr}, stop),
               std::runtime_error);
  EXPECT_EQ(ran_dependant.load(), 0);
}

TEST(Scheduler, StopPreventsNewItems) {
  std::vector<WorkItem> items(10);
  std::atomic<bool> stop{false};
  std::atomic<int> ran{0};
  const std::size_t done = RunWorkItems(
      items,
      [&](std::size_t) {
        ++ran;
        stop.store(true);
      },
      {1, 0.01, nullptr}, stop);
  EXPECT_EQ(done, 1u);
  EXPECT_EQ(ran.load(), 1);
}

TEST(Scheduler, ACycleIsRefusedBeforeAnythingRuns) {
  std::vector<WorkItem> items(2);
  items[0].dependencies = {1};
  items[1].dependencies = {0};
  std::atomic<bool> stop{false};
  int ran = 0;
  EXPECT_THROW(RunWorkItems(
                   items, [&](std::size_t) { ++ran; }, {1, 0.01, nullptr}, stop),
               InternalError);
  EXPECT_EQ(ran, 0);
}

}  // namespace
}  // namespace headstart::farm
