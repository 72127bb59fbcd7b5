// Two robots driven into each other touch through real Bullet contacts and never pass through each
// other: their bodies stay apart by about their radii while both keep pushing.

#include <gtest/gtest.h>

#include <cmath>

#include "sim/world.hpp"
#include "sim_test_util.hpp"

namespace headstart::sim {
namespace {

using testing::DefaultSpec;

struct Pair {
  RobotKind a, b;
};

class RobotContact : public ::testing::TestWithParam<Pair> {};

TEST_P(RobotContact, HeadOnRobotsTouchAndDoNotPassThrough) {
  WorldStart start;
  start.robots = {{GetParam().a, {-0.6, 0.0, 0.0}, 0}, {GetParam().b, {0.6, 0.0, kPi}, 1}};
  start.ball_position = {0.0, 1.5};  // out of the way
  World world(DefaultSpec(), start, 5);
  EXPECT_EQ(world.ContactPoints(0, 1), 0);
  int touching_steps = 0;
  double closest = 1e9;
  for (int step = 0; step < 240 * 10; ++step) {  // 10 s of walking at each other
    world.SetWalk(0, {1.0, 0.0, 0.0});
    world.SetWalk(1, {1.0, 0.0, 0.0});
    world.Step();
    const Pose2 p0 = world.RobotPose(0), p1 = world.RobotPose(1);
    ASSERT_LT(p0.x, p1.x) << "passed through each other at step " << step;
    closest = std::min(closest, (p1.position() - p0.position()).norm());
    touching_steps += world.ContactPoints(0, 1) > 0 ? 1 : 0;
    ASSERT_FALSE(world.stats().diverged);
  }
  // They met (each walks 0.6 m in 3-6 s) and kept pushing against each other for seconds.
  EXPECT_GT(touching_steps, 240 * 4);
  // Still in contact at the end, with their centres held apart by their bodies.
  EXPECT_GT(world.ContactPoints(0, 1), 0);
  EXPECT_GT(closest, 0.1);
  // Driven apart they separate: no contact is left over.
  for (int step = 0; step < 240 * 2; ++step) {
    world.SetWalk(0, {0.0, 0.0, 0.0});
    world.SetWalk(1, {0.0, 0.0, 0.0});
    world.PlaceRobot(1, {1.5, 0.0, kPi});
    world.Step();
  }
  EXPECT_EQ(world.ContactPoints(0, 1), 0);
}

INSTANTIATE_TEST_SUITE_P(Kinds, RobotContact,
                         ::testing::Values(Pair{RobotKind::kRoboSapien, RobotKind::kRoboSapien},
                                           Pair{RobotKind::kRoboSapien, RobotKind::kHumanoid}),
                         [](const auto& param_info) {
                           return RobotName(param_info.param.a) + "_vs_" +
                                  RobotName(param_info.param.b);
                         });

}  // namespace
}  // namespace headstart::sim
