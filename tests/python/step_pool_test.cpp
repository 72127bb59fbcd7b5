#include "python/step_pool.hpp"

#include <gtest/gtest.h>

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace headstart::python {
namespace {

TEST(StepPool, RunsEveryItemOnceInEveryBatchForAnyThreadCount) {
  for (int threads : {1, 2, 3, 4}) {
    StepPool pool(threads);
    EXPECT_EQ(pool.threads(), threads);
    for (std::size_t n : {0u, 1u, 3u, 7u, 64u}) {
      for (int batch = 0; batch < 20; ++batch) {  // the same workers, batch after batch
        std::vector<int> runs(n, 0);  // each item writes only its own slot, as a world does
        pool.Run(n, [&](std::size_t i) { runs[i] += 1; });
        EXPECT_EQ(runs, std::vector<int>(n, 1)) << threads << " threads, " << n << " items";
      }
    }
  }
}

TEST(StepPool, RethrowsTheLowestFailingItemAndStaysUsable) {
  StepPool pool(2);
  std::vector<int> runs(8, 0);
  try {
    pool.Run(8, [&](std::size_t i) {
      runs[i] += 1;
      if (i == 5 || i == 3) throw std::runtime_error("item " + std::to_string(i));
    });
    ADD_FAILURE() << "expected the failure of item 3";
  } catch (const std::runtime_error& error) {
    EXPECT_STREQ(error.what(), "item 3");
  }
  EXPECT_EQ(runs, std::vector<int>(8, 1));  // a failing item does not stop the others
  std::vector<int> again(8, 0);
  pool.Run(8, [&](std::size_t i) { again[i] = static_cast<int>(i); });
  for (int i = 0; i < 8; ++i) EXPECT_EQ(again[static_cast<std::size_t>(i)], i);
}

TEST(StepPool, FewerThanOneThreadMeansOne) {
  StepPool pool(0);
  EXPECT_EQ(pool.threads(), 1);
  int sum = 0;
  pool.Run(4, [&](std::size_t i) { sum += static_cast<int>(i); });
  EXPECT_EQ(sum, 6);
}

}  // namespace
}  // namespace headstart::python
