#include "core/geometry.hpp"

#include <gtest/gtest.h>

#include "core/field.hpp"

namespace headstart {
namespace {

TEST(Geometry, WrapAngleIntoHalfOpenRange) {
  EXPECT_NEAR(WrapAngle(3 * kPi), -kPi, 1e-12);
  EXPECT_NEAR(WrapAngle(-3 * kPi / 2), kPi / 2, 1e-12);
  EXPECT_NEAR(AngleDifference(0.1, 2 * kPi - 0.1), 0.2, 1e-12);
}

TEST(Geometry, PoseFramesAreInverse) {
  const Pose2 pose{1.0, -2.0, 0.7};
  const Vec2 p(0.3, 4.0);
  EXPECT_TRUE(pose.ToParent(pose.ToLocal(p)).isApprox(p, 1e-12));
  const RangeBearing rb = ToRangeBearing(Pose2{0, 0, kPi / 2}, Vec2(0, 2));
  EXPECT_NEAR(rb.range, 2.0, 1e-12);
  EXPECT_NEAR(rb.bearing, 0.0, 1e-12);
}

TEST(Field, PostsStandOnTheGoalLinesOutsideTheGoalMouth) {
  const FieldSpec field;
  EXPECT_DOUBLE_EQ(field.PostPosition(0).x(), -3.0);
  EXPECT_DOUBLE_EQ(field.PostPosition(3).x(), 3.0);
  EXPECT_NEAR(field.PostPosition(0).y() - field.PostPosition(1).y(),
              field.goal_width_m + field.post_diameter_m, 1e-12);
  EXPECT_GT(field.PostPosition(2).y(), 0.0);
}

}  // namespace
}  // namespace headstart
