#include "farm/statistics.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace headstart::farm {
namespace {

TEST(Statistics, MeanAndStudentTHalfWidth) {
  // n = 4, sd = 1.2910, t(0.975, 3) = 3.1824: half width = 3.1824 * 1.2910 / 2.
  const MeanCi stat = MeanWithCi({1.0, 2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(stat.mean, 2.5);
  EXPECT_NEAR(stat.half_width, 3.182446 * std::sqrt(5.0 / 3.0) / 2.0, 1e-5);
  EXPECT_EQ(stat.count, 4);
}

TEST(Statistics, NanValuesAreIgnoredAndOneValueHasNoInterval) {
  const MeanCi stat = MeanWithCi({std::nan(""), 3.0});
  EXPECT_DOUBLE_EQ(stat.mean, 3.0);
  EXPECT_TRUE(std::isnan(stat.half_width));
  EXPECT_TRUE(std::isnan(MeanWithCi({}).mean));
}

}  // namespace
}  // namespace headstart::farm
