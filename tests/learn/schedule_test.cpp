#include "learn/schedule.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"

namespace headstart::learn {
namespace {

TEST(Schedule, EachKindFollowsItsFormula) {
  EXPECT_DOUBLE_EQ(Schedule::Constant(0.3).Value(1000), 0.3);

  const Schedule linear = Schedule::Linear(1.0, 0.2, 4);
  EXPECT_DOUBLE_EQ(linear.Value(0), 1.0);
  EXPECT_DOUBLE_EQ(linear.Value(2), 0.6);
  EXPECT_DOUBLE_EQ(linear.Value(4), 0.2);
  EXPECT_DOUBLE_EQ(linear.Value(400), 0.2);

  const Schedule exponential = Schedule::Exponential(0.8, 0.5, 0.15);
  EXPECT_DOUBLE_EQ(exponential.Value(0), 0.8);
  EXPECT_DOUBLE_EQ(exponential.Value(2), 0.2);
  EXPECT_DOUBLE_EQ(exponential.Value(3), 0.15);  // 0.1 is below the floor

  const Schedule inverse = Schedule::Inverse(0.5, 0.25);
  EXPECT_DOUBLE_EQ(inverse.Value(0), 0.5);
  EXPECT_DOUBLE_EQ(inverse.Value(4), 0.25);
}

TEST(Schedule, RejectsBadParametersAndNegativeSteps) {
  EXPECT_THROW(Schedule::Linear(1.0, 0.0, 0).Value(0), InputError);
  EXPECT_THROW(Schedule::Exponential(1.0, 1.5).Value(0), InputError);
  EXPECT_THROW(Schedule::Exponential(1.0, 0.0).Value(0), InputError);
  EXPECT_THROW(Schedule::Inverse(1.0, -1.0).Value(0), InputError);
  EXPECT_THROW(Schedule::Constant(std::nan("")).Value(0), InputError);
  EXPECT_THROW(Schedule::Constant(1.0).Value(-1), InternalError);
}

}  // namespace
}  // namespace headstart::learn
