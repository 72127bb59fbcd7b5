#include "sim/kinematics.hpp"

#include <gtest/gtest.h>

#include "sim/world.hpp"
#include "sim_test_util.hpp"

namespace headstart::sim {
namespace {

TEST(Kinematics, RpyFollowsUrdfConvention) {
  // Yaw 90 deg maps x to y; pitch 90 deg maps x to -z (REP-103, fixed axes).
  EXPECT_TRUE((RotationFromRpy({0, 0, kPi / 2}) * Vec3::UnitX()).isApprox(Vec3::UnitY(), 1e-12));
  EXPECT_TRUE((RotationFromRpy({0, kPi / 2, 0}) * Vec3::UnitX()).isApprox(-Vec3::UnitZ(), 1e-12));
  const Vec3 rpy(0.1, -0.4, 1.3);
  const Eigen::Matrix3d expected =
      (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
       Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
          .toRotationMatrix();
  EXPECT_TRUE(RotationFromRpy(rpy).isApprox(expected, 1e-12));
}

TEST(Kinematics, RevoluteJointRotatesAboutItsAxisAfterItsOrigin) {
  JointModel joint;
  joint.type = JointModel::Type::kRevolute;
  joint.origin_m = {1, 0, 0};
  joint.axis = {0, 0, 2};  // not unit on purpose
  const Eigen::Isometry3d t = JointTransform(joint, kPi / 2);
  EXPECT_TRUE((t * Vec3(1, 0, 0)).isApprox(Vec3(1, 1, 0), 1e-12));
  joint.type = JointModel::Type::kFixed;
  EXPECT_TRUE((JointTransform(joint, kPi / 2) * Vec3(1, 0, 0)).isApprox(Vec3(2, 0, 0), 1e-12));
}

TEST(Kinematics, HumanoidHeadJointsMoveTheCamera) {
  const RobotModel& m = testing::DefaultSpec()->humanoid;
  KinematicTree tree(m);
  const int camera = tree.LinkIndex("camera");
  ASSERT_GE(camera, 0);
  EXPECT_TRUE(tree.LinkMoves(camera));
  EXPECT_TRUE(tree.LinkMoves(tree.LinkIndex("head")));
  EXPECT_FALSE(tree.LinkMoves(tree.LinkIndex("left_foot")));
  const Vec3 rest = tree.LinkInBase(camera).translation();
  EXPECT_GT(rest.x(), 0.0);  // in front of the neck
  std::vector<double> q(m.joints.size(), 0.0);
  q[tree.JointIndex("head_pan")] = kPi / 2;
  tree.Update(q);
  const Vec3 panned = tree.LinkInBase(camera).translation();
  EXPECT_NEAR(panned.y(), rest.x(), 1e-12);  // swung to the left
  EXPECT_NEAR(panned.z(), rest.z(), 1e-12);
  EXPECT_TRUE(tree.LinkInBase(camera).linear().col(0).isApprox(Vec3::UnitY(), 1e-12));
  q.assign(q.size(), 0.0);
  q[tree.JointIndex("head_tilt")] = 0.5;
  tree.Update(q);
  EXPECT_LT(tree.LinkInBase(camera).linear().col(0).z(), -0.4);  // positive tilt looks down
}

TEST(Kinematics, StanceHeightPutsTheFeetOnTheCarpet) {
  const auto spec = testing::DefaultSpec();
  // Foot soles: humanoid torso centre 0.29 m up, RoboSapien 0.20 m (the URDF comments).
  EXPECT_NEAR(StanceHeight(spec->humanoid), 0.29 + kStanceGapM, 1e-9);
  EXPECT_NEAR(StanceHeight(spec->robosapien), 0.20 + kStanceGapM, 1e-9);
  World world(spec, WorldStart{}, 1);
  EXPECT_NEAR(world.BodyPose3(RobotKind::kHumanoid).translation().z(), StanceHeight(spec->humanoid),
              1e-6);
}

TEST(Kinematics, AimHeadPutsThePointOnTheOpticalAxis) {
  const auto spec = testing::DefaultSpec();
  World world(spec, WorldStart{}, 1);
  const Pose2 body{-1.0, 0.5, 0.4};
  world.PlaceRobot(RobotKind::kHumanoid, body);
  for (const Vec3& point : {Vec3(0.5, -0.5, 0.065), Vec3(3.0, 0.8, 0.4), Vec3(-0.6, 0.9, 0.065),
                            Vec3(-1.5, 1.5, 0.065)}) {
    const HeadAim aim = AimHead(spec->humanoid, body, point);
    ASSERT_TRUE(aim.reachable) << point.transpose();
    world.SetHeadTarget(RobotKind::kHumanoid, aim.pan_rad, aim.tilt_rad);
    world.Advance(1.5);
    const Vec3 p = world.CameraPose(RobotKind::kHumanoid).inverse() * point;
    EXPECT_GT(p.x(), 0.0);
    EXPECT_NEAR(std::atan2(p.y(), p.x()), 0.0, 1e-5) << point.transpose();
    EXPECT_NEAR(std::atan2(p.z(), p.x()), 0.0, 1e-5) << point.transpose();
  }
  // Straight behind: beyond the +-135 deg pan limit.
  const HeadAim behind =
      AimHead(spec->humanoid, body,
              {body.x - 2.0 * std::cos(body.phi), body.y - 2.0 * std::sin(body.phi), 0.4});
  EXPECT_FALSE(behind.reachable);
  EXPECT_LE(std::abs(behind.pan_rad), DegToRad(135) + 1e-9);
}

}  // namespace
}  // namespace headstart::sim
