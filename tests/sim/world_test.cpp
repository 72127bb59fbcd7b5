#include "sim/world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "core/random.hpp"
#include "sim/kinematics.hpp"
#include "sim_test_util.hpp"

namespace headstart::sim {
namespace {

using testing::DefaultSpec;
using testing::MutableSpec;
using testing::Start;

constexpr double kG = 9.81;

TEST(World, BuildsWithDefaultsAndPlacesEverything) {
  World world(DefaultSpec(), WorldStart{}, 1);
  EXPECT_TRUE(world.present(RobotKind::kHumanoid));
  EXPECT_TRUE(world.present(RobotKind::kRoboSapien));
  EXPECT_DOUBLE_EQ(world.dt_s(), 1.0 / 240.0);
  const Pose2 h = world.RobotPose(RobotKind::kHumanoid);
  EXPECT_NEAR(h.x, -1.0, 1e-6);
  EXPECT_NEAR(h.y, 0.0, 1e-6);
  const Pose2 r = world.RobotPose(RobotKind::kRoboSapien);
  EXPECT_NEAR(std::abs(r.phi), kPi, 1e-6);
  EXPECT_NEAR(world.BallPosition3().z(), DefaultSpec()->field.ball_radius_m, 1e-6);
  World alone(DefaultSpec(), Start(false, true), 1);
  EXPECT_FALSE(alone.present(RobotKind::kHumanoid));
  EXPECT_THROW(alone.RobotPose(RobotKind::kHumanoid), InternalError);
}

TEST(World, BadSpecIsAnInputErrorNamingTheField) {
  auto spec = MutableSpec();
  spec->physics.physics_hz = 0.0;
  try {
    World world(spec, WorldStart{}, 1);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("physics.physics_hz"), std::string::npos) << e.what();
  }
}

// Semi-implicit Euler (Bullet's integrator) from rest: z_n = z0 - g dt^2 n (n + 1) / 2, which is
// within g dt t of the closed form z0 - g t^2 / 2.
TEST(World, FreeFallFollowsGravityThenTheBallSettlesAtItsRadius) {
  auto spec = MutableSpec();
  spec->physics.ball_linear_damping = 0.0;  // no air drag: compare with the closed form
  World world(spec, Start(false, false), 1);
  const double z0 = 1.0, dt = world.dt_s(), r = spec->field.ball_radius_m;
  world.PlaceBall3({0.5, 0.5, z0});
  for (int n = 1; n <= 72; ++n) {  // 0.3 s, before it lands
    world.Step();
    const double t = n * dt;
    const double euler = z0 - kG * dt * dt * n * (n + 1) / 2.0;
    ASSERT_NEAR(world.BallPosition3().z(), euler, 2e-5) << "step " << n;
    ASSERT_NEAR(world.BallPosition3().z(), z0 - 0.5 * kG * t * t, kG * dt * t + 2e-5);
  }
  world.Advance(3.0);
  EXPECT_NEAR(world.BallPosition3().z(), r, 0.002);
  EXPECT_LT(world.BallVelocity().norm(), 1e-3);
  EXPECT_NEAR(world.BallPosition().x(), 0.5, 1e-3);  // straight down, no drift
}

// Rolling without slipping with rolling resistance mu (torque mu r N) and linear damping d:
// dv/dt = -k v - a with a = mu g / (1 + I / (m r^2)) = mu g / 1.4 for a solid sphere and
// k = -ln(1 - d). It stops after t* = ln(1 + k v0 / a) / k, having rolled (v0 - a t*) / k.
TEST(World, PushedBallRollsThePredictedDistanceAndStops) {
  const auto spec = DefaultSpec();
  const double v0 = 1.0;
  const double mu = spec->physics.ball_rolling_friction;
  const double a = mu * kG / 1.4;
  const double k = -std::log(1.0 - spec->physics.ball_linear_damping);
  const double t_stop = std::log(1.0 + k * v0 / a) / k;
  const double expected = (v0 - a * t_stop) / k;
  World world(spec, Start(false, false), 1);
  world.PlaceBall({-2.0, 0.0}, {v0, 0.0});
  world.Advance(t_stop + 3.0);
  const double rolled = world.BallPosition().x() + 2.0;
  EXPECT_NEAR(rolled, expected, 0.15 * expected) << "expected " << expected << " m";
  EXPECT_LT(world.BallVelocity().norm(), 1e-3);
  EXPECT_NEAR(world.BallPosition().y(), 0.0, 1e-3);
  EXPECT_NEAR(world.stats().ball_travel_m, rolled, 1e-3);
  EXPECT_FALSE(world.stats().ball_out);
}

TEST(World, BallBouncesOffAPost) {
  const auto spec = DefaultSpec();
  const Vec2 post = spec->field.PostPosition(2);  // goal B, +y
  World world(spec, Start(false, false), 1);
  world.PlaceBall({post.x() - 0.6, post.y()}, {1.5, 0.0});
  double min_vx = 0.0;
  for (int i = 0; i < 240; ++i) {
    world.Step();
    min_vx = std::min(min_vx, world.BallVelocity().x());
    const double gap = (world.BallPosition() - post).norm();
    ASSERT_GT(gap, spec->field.ball_radius_m + 0.5 * spec->field.post_diameter_m - 0.005);
  }
  // The normal is -x at a head-on hit: the velocity along it reversed, damped by restitution.
  EXPECT_LT(min_vx, -0.2);
  EXPECT_GT(min_vx, -1.5 * 0.9);
  EXPECT_LT(world.BallPosition().x(), post.x() - 0.2);
}

TEST(World, BallIntoTheGoalCountsOnceAndBallOverTheTouchlineIsOut) {
  const auto spec = DefaultSpec();
  World world(spec, Start(false, false), 1);
  world.PlaceBall({2.5, 0.0}, {2.0, 0.0});
  world.Advance(3.0);
  EXPECT_EQ(world.stats().goals_b, 1);
  EXPECT_EQ(world.stats().goals_a, 0);
  EXPECT_FALSE(world.stats().ball_out);
  // Held by the net.
  EXPECT_LT(world.BallPosition().x(), 0.5 * spec->field.length_m + spec->field.goal_depth_m);
  World out(spec, Start(false, false), 1);
  out.PlaceBall({0.0, 1.8}, {0.0, 1.5});
  out.Advance(2.0);
  EXPECT_TRUE(out.stats().ball_out);
  EXPECT_EQ(out.stats().goals_a + out.stats().goals_b, 0);
  EXPECT_LT(out.BallPosition().y(), 0.5 * spec->field.width_m + spec->field.border_m);  // wall
}

// Body-frame displacement over a window after the acceleration ramp.
struct Motion {
  double forward, left, turn;
};
Motion Measure(World& world, RobotKind robot, const WalkCommand& command, double settle_s,
               double window_s) {
  world.SetWalk(robot, command);
  world.Advance(settle_s);
  const Pose2 a = world.RobotPose(robot);
  double turned = 0.0, last = a.phi;
  const int steps = static_cast<int>(std::lround(window_s / world.dt_s()));
  for (int i = 0; i < steps; ++i) {
    world.Step();
    const double phi = world.RobotPose(robot).phi;
    turned += AngleDifference(phi, last);
    last = phi;
  }
  const Pose2 b = world.RobotPose(robot);
  const Vec2 local = a.ToLocal(b.position());
  return {local.x() / window_s, local.y() / window_s, turned / window_s};
}

TEST(World, RobotsWalkAtTheirConfiguredSpeeds) {
  const auto spec = DefaultSpec();
  {
    World world(spec, Start(true, false), 1);
    world.PlaceRobot(RobotKind::kHumanoid, {-1.5, 0.0, 0.0});
    const Motion m = Measure(world, RobotKind::kHumanoid, {1.0, 0.0, 0.0}, 1.0, 3.0);
    EXPECT_NEAR(m.forward, 0.25, 0.025);
    EXPECT_NEAR(m.left, 0.0, 0.005);
    const Motion side = Measure(world, RobotKind::kHumanoid, {0.0, 0.1, 0.0}, 1.0, 3.0);
    EXPECT_NEAR(side.left, 0.1, 0.01);
    EXPECT_NEAR(side.forward, 0.0, 0.005);
  }
  for (const double speed :
       {spec->robosapien.locomotion.slow_speed_mps, spec->robosapien.locomotion.fast_speed_mps}) {
    World world(spec, Start(false, true), 1);
    world.PlaceRobot(RobotKind::kRoboSapien, {-2.0, 0.5, 0.3});
    const Motion m = Measure(world, RobotKind::kRoboSapien, {speed, 0.0, 0.0}, 1.0, 5.0);
    EXPECT_NEAR(m.forward, speed, 0.1 * speed);
    EXPECT_NEAR(m.turn, 0.0, 1e-3);
  }
}

TEST(World, RobotsTurnOnTheSpotAtTheirConfiguredRates) {
  const auto spec = DefaultSpec();
  {
    World world(spec, Start(true, false), 1);
    const Motion m = Measure(world, RobotKind::kHumanoid, {0.0, 0.0, -5.0}, 1.0, 4.0);
    EXPECT_NEAR(m.turn, -0.8, 0.08);
  }
  World world(spec, Start(false, true), 1);
  const Pose2 before = world.RobotPose(RobotKind::kRoboSapien);
  // Walk and turn at once is not possible for the toy: it turns on the spot.
  const Motion m = Measure(world, RobotKind::kRoboSapien, {0.2, 0.0, 0.6}, 1.0, 4.0);
  EXPECT_NEAR(m.turn, 0.6, 0.06);
  EXPECT_LT((world.RobotPose(RobotKind::kRoboSapien).position() - before.position()).norm(), 0.01);
}

TEST(World, HeadJointsNeverExceedLimitsOrMaxSpeed) {
  const auto spec = DefaultSpec();
  const JointModel& pan = *spec->humanoid.FindJoint("head_pan");
  const JointModel& tilt = *spec->humanoid.FindJoint("head_tilt");
  World world(spec, Start(true, true), 3);
  RandomStream random(17);
  const double inf = std::numeric_limits<double>::infinity();
  HeadState last = world.head(RobotKind::kHumanoid);
  double max_pan = 0, max_tilt = 0;
  for (int command = 0; command < 400; ++command) {
    double p = random.Uniform(-10.0, 10.0), t = random.Uniform(-10.0, 10.0);
    if (command % 17 == 0) p = (command % 2 ? inf : -inf);
    if (command % 23 == 0) t = 1e9;
    world.SetHeadTarget(RobotKind::kHumanoid, p, t);
    const int steps = 1 + static_cast<int>(random.Index(60));
    for (int i = 0; i < steps; ++i) {
      world.Step();
      const HeadState h = world.head(RobotKind::kHumanoid);
      ASSERT_GE(h.pan_rad, pan.lower_rad);
      ASSERT_LE(h.pan_rad, pan.upper_rad);
      ASSERT_GE(h.tilt_rad, tilt.lower_rad);
      ASSERT_LE(h.tilt_rad, tilt.upper_rad);
      ASSERT_LE(std::abs(h.pan_rad - last.pan_rad), pan.max_speed_radps * world.dt_s() + 1e-12);
      ASSERT_LE(std::abs(h.tilt_rad - last.tilt_rad), tilt.max_speed_radps * world.dt_s() + 1e-12);
      ASSERT_LE(std::abs(h.pan_rate_radps), pan.max_speed_radps + 1e-9);
      max_pan = std::max(max_pan, std::abs(h.pan_rad));
      max_tilt = std::max(max_tilt, std::abs(h.tilt_rad));
      last = h;
    }
  }
  // Commands far outside the limits drive the joints onto them, not past.
  EXPECT_NEAR(max_pan, pan.upper_rad, 1e-9);
  EXPECT_NEAR(max_tilt, tilt.upper_rad, 1e-9);
  world.SetHeadTarget(RobotKind::kHumanoid, 0.3, -0.2);
  world.Advance(1.0);
  EXPECT_NEAR(world.head(RobotKind::kHumanoid).pan_rad, 0.3, 1e-12);
  EXPECT_NEAR(world.head(RobotKind::kHumanoid).tilt_rad, -0.2, 1e-12);
  EXPECT_EQ(world.head(RobotKind::kHumanoid).pan_rate_radps, 0.0);
  EXPECT_THROW(world.SetHeadTarget(RobotKind::kHumanoid, std::nan(""), 0.0), InternalError);
}

TEST(World, WalkingRobotPushesTheBall) {
  World world(DefaultSpec(), Start(true, false), 1);
  world.PlaceRobot(RobotKind::kHumanoid, {-1.0, 0.0, 0.0});
  world.PlaceBall({-0.7, 0.0});
  world.SetWalk(RobotKind::kHumanoid, {0.25, 0.0, 0.0});
  world.Advance(4.0);
  EXPECT_GT(world.BallPosition().x(), -0.7 + 0.5);
  EXPECT_GT(world.BallPosition().x(), world.RobotPose(RobotKind::kHumanoid).x);
}

// ---- odometry ----------------------------------------------------------------------------------

TEST(World, OdometryIsTheTrueMotionPlusNoiseProportionalToIt) {
  auto spec = MutableSpec();
  spec->humanoid.locomotion.odometry_noise_fraction = 0.0;
  {
    World world(spec, Start(true, false), 1);
    world.SetWalk(RobotKind::kHumanoid, {0.2, 0.05, 0.3});
    world.Advance(1.0);
    world.TakeOdometry(RobotKind::kHumanoid);
    const Pose2 a = world.RobotPose(RobotKind::kHumanoid);
    world.Advance(2.0);
    const Pose2 b = world.RobotPose(RobotKind::kHumanoid);
    const Odometry odo = world.TakeOdometry(RobotKind::kHumanoid);
    const Vec2 local = a.ToLocal(b.position());
    EXPECT_NEAR(odo.dx_m, local.x(), 1e-6);
    EXPECT_NEAR(odo.dy_m, local.y(), 1e-6);
    EXPECT_NEAR(odo.dphi_rad, AngleDifference(b.phi, a.phi), 1e-6);
    // A teleport (kidnapping) does not show in the odometry.
    world.PlaceRobot(RobotKind::kHumanoid, {1.0, -1.0, 2.0});
    const Odometry after = world.TakeOdometry(RobotKind::kHumanoid);
    EXPECT_NEAR(after.dx_m, 0.0, 1e-6);
    EXPECT_NEAR(after.dy_m, 0.0, 1e-6);
    EXPECT_NEAR(after.dphi_rad, 0.0, 1e-6);
  }
  // Noise: sigma = fraction x distance; over many seeds the error has that spread.
  const double fraction = DefaultSpec()->humanoid.locomotion.odometry_noise_fraction;
  double sum = 0, sum2 = 0, path = 0;
  const int n = 300;
  for (int seed = 0; seed < n; ++seed) {
    World world(DefaultSpec(), Start(true, false), static_cast<std::uint64_t>(seed));
    world.SetWalk(RobotKind::kHumanoid, {0.25, 0.0, 0.0});
    world.Advance(1.0);
    const Odometry odo = world.TakeOdometry(RobotKind::kHumanoid);
    const double truth = world.RobotPose(RobotKind::kHumanoid).x + 1.0;
    path = world.stats().robots[0].walked_m;
    sum += odo.dx_m - truth;
    sum2 += (odo.dx_m - truth) * (odo.dx_m - truth);
  }
  const double sigma = fraction * path;
  EXPECT_NEAR(sum / n, 0.0, 4.0 * sigma / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(sum2 / n), sigma, 0.15 * sigma);
}

// ---- determinism and divergence ----------------------------------------------------------------

void Script(World& world, int step) {
  // A fixed script: both robots walk and turn, the head scans, the ball gets kicked.
  const double t = step * world.dt_s();
  world.SetWalk(RobotKind::kHumanoid, {0.25 * std::cos(0.3 * t), 0.05, 0.5 * std::sin(0.7 * t)});
  world.SetWalk(RobotKind::kRoboSapien,
                {step % 900 < 600 ? 0.2 : 0.0, 0.0, step % 900 < 600 ? 0.0 : 0.6});
  world.SetHeadTarget(RobotKind::kHumanoid, 2.0 * std::sin(0.5 * t), 0.6 * std::sin(0.9 * t));
  if (step == 500) world.PlaceBall({-0.5, 0.2}, {-0.8, 0.3});
}

TEST(World, SameSeedIsBitIdenticalAndAnotherSeedDiffersInSensors) {
  const auto spec = DefaultSpec();
  WorldStart start;
  start.ball_position = {-0.5, 0.1};
  World a(spec, start, 99), b(spec, start, 99), c(spec, start, 100);
  bool sensors_differ = false;
  for (int step = 0; step < 2400; ++step) {
    for (World* w : {&a, &b, &c}) {
      Script(*w, step);
      w->Step();
    }
    for (const RobotKind robot : {RobotKind::kHumanoid, RobotKind::kRoboSapien}) {
      const Pose2 pa = a.RobotPose(robot), pb = b.RobotPose(robot);
      ASSERT_EQ(pa.x, pb.x);
      ASSERT_EQ(pa.y, pb.y);
      ASSERT_EQ(pa.phi, pb.phi);
    }
    ASSERT_EQ(a.BallPosition3(), b.BallPosition3());
    ASSERT_EQ(a.BallVelocity(), b.BallVelocity());
    if (step % 8 == 0) {
      for (const RobotKind robot : {RobotKind::kHumanoid, RobotKind::kRoboSapien}) {
        const CameraFrame fa = a.Capture(robot), fb = b.Capture(robot), fc = c.Capture(robot);
        ASSERT_EQ(fa.detections.size(), fb.detections.size());
        for (std::size_t i = 0; i < fa.detections.size(); ++i) {
          ASSERT_EQ(fa.detections[i].object, fb.detections[i].object);
          ASSERT_EQ(fa.detections[i].range_m, fb.detections[i].range_m);
          ASSERT_EQ(fa.detections[i].bearing_rad, fb.detections[i].bearing_rad);
        }
        if (fa.detections.size() != fc.detections.size() ||
            (!fa.detections.empty() && fa.detections[0].range_m != fc.detections[0].range_m)) {
          sensors_differ = true;
        }
        const Odometry oa = a.TakeOdometry(robot), ob = b.TakeOdometry(robot),
                       oc = c.TakeOdometry(robot);
        ASSERT_EQ(oa.dx_m, ob.dx_m);
        ASSERT_EQ(oa.dy_m, ob.dy_m);
        ASSERT_EQ(oa.dphi_rad, ob.dphi_rad);
        if (oa.dx_m != oc.dx_m) sensors_differ = true;
      }
    }
  }
  EXPECT_TRUE(sensors_differ);
  EXPECT_EQ(a.stats().ball_travel_m, b.stats().ball_travel_m);
  EXPECT_GT(a.stats().robots[0].walked_m, 1.0);
}

TEST(World, NonFiniteStateSetsDivergedAndStopsStepping) {
  World world(DefaultSpec(), WorldStart{}, 1);
  world.Advance(0.5);
  EXPECT_FALSE(world.stats().diverged);
  world.PlaceBall({0.0, 0.0}, {std::nan(""), 0.0});
  world.Step();
  EXPECT_TRUE(world.stats().diverged);
  const std::int64_t steps = world.steps();
  const double t = world.time_s();
  const Pose2 pose = world.RobotPose(RobotKind::kHumanoid);
  world.SetWalk(RobotKind::kHumanoid, {0.25, 0.0, 0.0});
  world.Advance(1.0);
  EXPECT_EQ(world.steps(), steps);
  EXPECT_EQ(world.time_s(), t);
  EXPECT_EQ(world.RobotPose(RobotKind::kHumanoid).x, pose.x);
  EXPECT_TRUE(world.Capture(RobotKind::kHumanoid).detections.empty());
}

// Several robots of one kind: each has its id, label, team, head, camera and odometry, and the
// noise of the first robot of each kind does not change when more robots join.
TEST(World, HoldsAnyNumberOfRobotsEachWithItsOwnSensors) {
  WorldStart start;
  start.robots = {{RobotKind::kRoboSapien, {-1.0, 1.0, 0.0}, 0},
                  {RobotKind::kHumanoid, {0.0, -1.0, kPi / 2}, 0},
                  {RobotKind::kRoboSapien, {1.5, 1.0, kPi}, 1}};
  start.ball_position = {0.3, 0.3};
  World world(DefaultSpec(), start, 5);
  ASSERT_EQ(world.robot_count(), 3);
  EXPECT_EQ(world.kind(0), RobotKind::kRoboSapien);
  EXPECT_EQ(world.kind(1), RobotKind::kHumanoid);
  EXPECT_EQ(world.label(0), "robosapien");
  EXPECT_EQ(world.label(1), "humanoid");
  EXPECT_EQ(world.label(2), "robosapien2");
  EXPECT_EQ(world.team(2), 1);
  EXPECT_EQ(world.Find(RobotKind::kRoboSapien, 1), 2);
  EXPECT_EQ(world.Find(RobotKind::kHumanoid, 1), kNoRobot);
  EXPECT_TRUE(world.has_head(1));
  EXPECT_FALSE(world.has_head(0));
  EXPECT_THROW(world.SetHeadTarget(0, 0.1, 0.1), InternalError);
  EXPECT_THROW(world.RobotPose(3), InternalError);
  EXPECT_NEAR(world.RobotPose(2).x, 1.5, 1e-6);

  // The two RoboSapiens face each other: each sees the other as a robot.
  int seen_by_0 = 0, seen_by_2 = 0;
  world.SetWalk(0, {0.1, 0.0, 0.0});
  world.SetHeadTarget(1, 0.5, 0.3);
  for (int frame = 0; frame < 30; ++frame) {
    world.Advance(1.0 / 30.0);
    for (const Detection& d : world.Capture(0).detections)
      seen_by_0 += d.object == ObjectId::kRobot;
    for (const Detection& d : world.Capture(2).detections)
      seen_by_2 += d.object == ObjectId::kRobot;
  }
  EXPECT_GT(seen_by_0, 0);
  EXPECT_GT(seen_by_2, 0);
  EXPECT_GT(world.stats().robots[0].walked_m, 0.05);  // robot 0 walked
  EXPECT_EQ(world.stats().robots[2].walked_m, 0.0);   // robot 2 stood
  EXPECT_GT(world.head(1).pan_rad, 0.4);
  EXPECT_GT(world.TakeOdometry(0).dx_m, 0.05);
  EXPECT_EQ(world.TakeOdometry(2).dx_m, 0.0);

  // Noise streams: the humanoid (the first of its kind) draws what it draws in a world without the
  // RoboSapiens.
  WorldStart alone;
  alone.robots = {start.robots[1]};
  alone.ball_position = start.ball_position;
  World a(DefaultSpec(), start, 9), b(DefaultSpec(), alone, 9);
  a.SetWalk(1, {0.2, 0.0, 0.0});
  b.SetWalk(0, {0.2, 0.0, 0.0});
  a.Advance(0.5);
  b.Advance(0.5);
  EXPECT_EQ(a.TakeOdometry(1).dx_m, b.TakeOdometry(0).dx_m);
}

TEST(World, ExtraRobotsOfTheSpecFollowTheStartsRobots) {
  auto spec = MutableSpec();
  spec->extra_robots = {{RobotKind::kRoboSapien, {2.0, -1.0, kPi}, 1},
                        {RobotKind::kHumanoid, {-2.0, 1.0, 0.0}, 1}};
  World world(spec, WorldStart{}, 1);
  ASSERT_EQ(world.robot_count(), 4);
  EXPECT_EQ(world.label(2), "robosapien2");
  EXPECT_EQ(world.label(3), "humanoid2");
  EXPECT_NEAR(world.RobotPose(3).x, -2.0, 1e-6);
  EXPECT_EQ(world.stats().robots.size(), 4u);
  spec->extra_robots[0].pose.x = std::nan("");
  EXPECT_THROW(ValidateWorldSpec(*spec), InputError);
}

}  // namespace
}  // namespace headstart::sim
