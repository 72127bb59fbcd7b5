// A few simulated minutes of play: the humanoid chases the ball, the RoboSapien wanders, the ball
// is kicked hard now and then. Nothing may tip over, leave the carpet or pass through anything.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/random.hpp"
#include "sim/kinematics.hpp"
#include "sim/world.hpp"
#include "sim_test_util.hpp"

namespace headstart::sim {
namespace {

// Allowed penetration of any two bodies, m. Bullet sweeps the ball (continuous collision) against
// static objects only: against a robot a fast ball may sink in by up to one step's travel before
// the contact pushes it out, so that pair also allows speed x dt (no tunnelling: a robot's links
// are thicker than that).
constexpr double kTolerance = 0.01;

struct Box {
  Eigen::Isometry3d frame;
  Vec3 half;
};

// Collision shapes of a robot as oriented boxes in the field frame (cylinders as their bounding
// box, which only errs towards reporting contact).
std::vector<Box> RobotBoxes(const World& world, RobotKind kind) {
  const RobotModel& model =
      kind == RobotKind::kHumanoid ? world.spec().humanoid : world.spec().robosapien;
  KinematicTree tree(model);
  if (kind == RobotKind::kHumanoid) {
    std::vector<double> q(model.joints.size(), 0.0);
    q[tree.JointIndex("head_pan")] = world.head(RobotKind::kHumanoid).pan_rad;
    q[tree.JointIndex("head_tilt")] = world.head(RobotKind::kHumanoid).tilt_rad;
    tree.Update(q);
  }
  const Eigen::Isometry3d body = world.BodyPose3(kind);
  std::vector<Box> boxes;
  for (int l = 0; l < tree.link_count(); ++l) {
    const LinkModel& link = model.links[l];
    const Vec3 half = link.shape == LinkModel::Shape::kBox
                          ? Vec3(0.5 * link.size_m)
                          : Vec3(link.size_m.x(), link.size_m.x(),
                                 link.shape == LinkModel::Shape::kSphere ? link.size_m.x()
                                                                         : 0.5 * link.size_m.z());
    boxes.push_back({body * tree.CollisionInBase(l), half});
  }
  return boxes;
}

double PointToBox(const Box& box, const Vec3& point) {
  const Vec3 p = box.frame.inverse() * point;
  const Vec3 q = p.cwiseMax(-box.half).cwiseMin(box.half);
  return (p - q).norm();
}

// Penetration depth of two oriented boxes by the separating-axis test (<= 0: apart).
double BoxPenetration(const Box& a, const Box& b) {
  const Eigen::Matrix3d ra = a.frame.linear(), rb = b.frame.linear();
  const Vec3 d = b.frame.translation() - a.frame.translation();
  std::vector<Vec3> axes;
  for (int i = 0; i < 3; ++i) {
    axes.push_back(ra.col(i));
    axes.push_back(rb.col(i));
    for (int j = 0; j < 3; ++j) {
      const Vec3 c = ra.col(i).cross(rb.col(j));
      if (c.norm() > 1e-6) axes.push_back(c.normalized());
    }
  }
  double depth = 1e9;
  for (const Vec3& axis : axes) {
    const double pa = (ra.transpose() * axis).cwiseAbs().dot(a.half);
    const double pb = (rb.transpose() * axis).cwiseAbs().dot(b.half);
    depth = std::min(depth, pa + pb - std::abs(d.dot(axis)));
  }
  return depth;
}

TEST(WorldLongRun, MinutesOfPlayWithoutTipOversOrTunnelling) {
  const auto spec = testing::DefaultSpec();
  const FieldSpec& f = spec->field;
  World world(spec, WorldStart{}, 7);
  RandomStream random(2024);
  const double r = f.ball_radius_m, pr = 0.5 * f.post_diameter_m;
  const double hx = 0.5 * f.length_m + f.border_m, hy = 0.5 * f.width_m + f.border_m;
  Vec2 waypoint{0, 0}, last_check{0, 0};
  bool wedged = false;
  int out_steps = 0, throw_ins = 0;
  double worst_ball_robot = 1e9, worst_ball_post = 1e9, worst_robot_robot = -1e9,
         worst_robot_post = 1e9;
  double worst_wall = -1e9, worst_ball_wall = -1e9;
  const int steps = static_cast<int>(180.0 / world.dt_s());
  for (int step = 0; step < steps; ++step) {
    const double t = step * world.dt_s();
    const Vec2 ball = world.BallPosition();
    // Humanoid: walk at the ball, keep the head on it.
    {
      const Pose2 pose = world.RobotPose(RobotKind::kHumanoid);
      const RangeBearing rb = ToRangeBearing(pose, ball);
      // Turn on the spot first; back off for a second when wedged (no progress for 4 s).
      if (step % 960 == 0) {
        wedged = (pose.position() - last_check).norm() < 0.05 && rb.range > 0.3;
        last_check = pose.position();
      }
      const bool backing = wedged && step % 960 < 240;
      world.SetWalk(RobotKind::kHumanoid,
                    {backing ? -0.1 : (std::abs(rb.bearing) < 0.6 ? 0.25 : 0.0), 0.0,
                     backing ? 0.0 : 2.0 * rb.bearing});
      world.SetHeadTarget(RobotKind::kHumanoid, rb.bearing,
                          std::atan2(0.35, std::max(rb.range, 0.1)));
    }
    // RoboSapien: in turns of 20 s it walks into a post, at a point beyond the wall, after the ball
    // and into the humanoid.
    {
      const int phase = static_cast<int>(t / 20.0) % 4;
      if (step % static_cast<int>(20.0 / world.dt_s()) == 0) {
        const double angle = random.Uniform(-kPi, kPi);
        waypoint = phase == 0 ? f.PostPosition(static_cast<int>(t / 80.0) % kPostCount)
                              : Vec2(5.0 * std::cos(angle), 5.0 * std::sin(angle));
      }
      const Vec2 goal = phase < 2    ? waypoint
                        : phase == 2 ? ball
                                     : world.RobotPose(RobotKind::kHumanoid).position();
      const RangeBearing rb = ToRangeBearing(world.RobotPose(RobotKind::kRoboSapien), goal);
      world.SetWalk(RobotKind::kRoboSapien, {rb.range > 0.5 ? 0.2 : 0.1, 0.0,
                                             std::abs(rb.bearing) > 0.4 ? rb.bearing : 0.0});
    }
    // The referee puts a ball that has been out (or in a goal) for a second back on a random spot,
    // as the ball handler does in a game; robots would otherwise squeeze it into a corner.
    out_steps = f.InsideLines(ball) ? 0 : out_steps + 1;
    if (out_steps > static_cast<int>(1.0 / world.dt_s())) {
      Vec2 spot;
      do {
        spot = {random.Uniform(-2.5, 2.5), random.Uniform(-1.7, 1.7)};
      } while ((spot - world.RobotPose(RobotKind::kHumanoid).position()).norm() < 0.5 ||
               (spot - world.RobotPose(RobotKind::kRoboSapien).position()).norm() < 0.5);
      world.PlaceBall(spot);
      out_steps = 0;
      ++throw_ins;
    }
    // A hard kick in a random direction every 8 s (up to 4 m/s, at posts and walls alike).
    if (step % static_cast<int>(8.0 / world.dt_s()) == 0) {
      const double angle = random.Uniform(-kPi, kPi), speed = random.Uniform(1.0, 4.0);
      world.PlaceBall3(world.BallPosition3(), speed * Vec3(std::cos(angle), std::sin(angle), 0.0));
    }
    world.Step();
    ASSERT_FALSE(world.stats().diverged) << "t = " << t;

    const Vec3 b = world.BallPosition3();
    const double step_travel = (b.head<2>() - ball).norm();
    worst_ball_wall =
        std::max({worst_ball_wall, std::abs(b.x()) + r - hx, std::abs(b.y()) + r - hy});
    // Back net: the ball is in front of it or behind it, never in it.
    if (std::abs(b.y()) < 0.5 * f.goal_width_m && b.z() < f.goal_height_m) {
      const double net = 0.5 * f.length_m + f.goal_depth_m + 0.01;  // net centre plane
      worst_ball_wall = std::max(worst_ball_wall, r + 0.01 - std::abs(std::abs(b.x()) - net));
    }
    for (int p = 0; p < kPostCount; ++p) {
      const Vec2 post = f.PostPosition(p);
      if (b.z() < f.goal_height_m)
        worst_ball_post = std::min(worst_ball_post, (b.head<2>() - post).norm() - r - pr);
    }
    const std::vector<Box> h = RobotBoxes(world, RobotKind::kHumanoid);
    const std::vector<Box> s = RobotBoxes(world, RobotKind::kRoboSapien);
    for (const std::vector<Box>* boxes : {&h, &s}) {
      for (const Box& box : *boxes) {
        worst_ball_robot = std::min(worst_ball_robot, PointToBox(box, b) - r + step_travel);
        for (int p = 0; p < kPostCount; ++p) {
          const Vec2 post = f.PostPosition(p);
          if ((box.frame.translation().head<2>() - post).norm() > 0.4) continue;
          for (const double z : {0.05, 0.15, 0.25, 0.35, 0.45}) {
            worst_robot_post =
                std::min(worst_robot_post, PointToBox(box, {post.x(), post.y(), z}) - pr);
          }
        }
        for (int corner = 0; corner < 8; ++corner) {
          const Vec3 sign((corner & 1) ? 1 : -1, (corner & 2) ? 1 : -1, (corner & 4) ? 1 : -1);
          const Vec3 c = box.frame * Vec3(sign.cwiseProduct(box.half));
          worst_wall = std::max({worst_wall, std::abs(c.x()) - hx, std::abs(c.y()) - hy});
        }
      }
    }
    const bool robots_close = (world.RobotPose(RobotKind::kHumanoid).position() -
                               world.RobotPose(RobotKind::kRoboSapien).position())
                                  .norm() < 0.6;
    for (const Box& a : robots_close ? h : std::vector<Box>{}) {
      for (const Box& c : s) worst_robot_robot = std::max(worst_robot_robot, BoxPenetration(a, c));
    }
    ASSERT_GT(worst_ball_robot, -kTolerance) << "ball inside a robot at t = " << t;
    ASSERT_GT(worst_ball_post, -kTolerance) << "ball inside a post at t = " << t;
    ASSERT_GT(worst_robot_post, -kTolerance) << "robot inside a post at t = " << t;
    ASSERT_LT(worst_robot_robot, kTolerance) << "robots inside each other at t = " << t;
    ASSERT_LT(worst_wall, kTolerance) << "a robot left the carpet at t = " << t;
    ASSERT_LT(worst_ball_wall, kTolerance)
        << "the ball went into a wall or net at t = " << t << " ball " << b.transpose() << " v "
        << world.BallVelocity().transpose() << " h "
        << world.RobotPose(RobotKind::kHumanoid).position().transpose() << " s "
        << world.RobotPose(RobotKind::kRoboSapien).position().transpose();
  }
  EXPECT_EQ(world.stats().tip_overs, 0);
  EXPECT_GT(world.RobotUpAxis(RobotKind::kHumanoid).z(), 0.999);
  EXPECT_GT(world.stats().robots[0].walked_m, 10.0);  // the humanoid
  EXPECT_GT(world.stats().robots[1].walked_m, 5.0);   // the RoboSapien
  EXPECT_GT(world.stats().ball_travel_m, 20.0);
  // The script made every kind of contact happen (within 1 cm).
  EXPECT_LT(worst_ball_robot, kTolerance);
  EXPECT_LT(worst_ball_post, kTolerance);
  EXPECT_LT(worst_robot_post, kTolerance);
  EXPECT_GT(worst_robot_robot, -kTolerance);
  EXPECT_GT(worst_wall, -kTolerance);
  EXPECT_GT(worst_ball_wall, -kTolerance);
  EXPECT_GT(throw_ins, 0);
  RecordProperty("throw_ins", throw_ins);
  RecordProperty("worst_ball_robot_gap_mm", std::to_string(1000 * worst_ball_robot));
  RecordProperty("worst_ball_post_gap_mm", std::to_string(1000 * worst_ball_post));
  RecordProperty("worst_robot_post_gap_mm", std::to_string(1000 * worst_robot_post));
  RecordProperty("worst_robot_robot_overlap_mm", std::to_string(1000 * worst_robot_robot));
  RecordProperty("worst_robot_wall_overshoot_mm", std::to_string(1000 * worst_wall));
  RecordProperty("worst_ball_wall_overshoot_mm", std::to_string(1000 * worst_ball_wall));
}

}  // namespace
}  // namespace headstart::sim
