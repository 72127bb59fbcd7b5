// Statistics of the sensor difficulty model: each effect at its configured strength, and today's
// cameras untouched by it.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "sim/camera.hpp"
#include "sim/world.hpp"
#include "sim_test_util.hpp"

namespace headstart::sim {
namespace {

using testing::DefaultSpec;
using testing::MutableSpec;

// Binomial 99.9 % band (|z| < 3.3) around the configured probability.
void ExpectRate(int hits, int trials, double p, const char* what) {
  const double sigma = std::sqrt(p * (1.0 - p) / trials);
  EXPECT_NEAR(double(hits) / trials, p, 3.3 * sigma + 1e-12) << what;
}

int CountPost(const CameraFrame& frame, ObjectId id) {
  int n = 0;
  for (const Detection& d : frame.detections) n += (d.object == id && !d.false_positive);
  return n;
}

// The humanoid at x facing goal B (post 3 straight ahead at the given range), the other robot
// out of the way.
std::unique_ptr<World> HumanoidFacingPost3(std::shared_ptr<const WorldSpec> spec, double range_m,
                                           std::uint64_t seed) {
  auto world = std::make_unique<World>(std::move(spec), WorldStart{}, seed);
  const Vec2 post = world->spec().field.PostPosition(2);
  world->PlaceRobot(RobotKind::kHumanoid, {post.x() - range_m, post.y(), 0.0});
  world->PlaceRobot(RobotKind::kRoboSapien, {-2.5, -1.8, 0.0});
  world->PlaceBall({-2.0, 1.8});
  return world;
}

TEST(SensorDifficulty, TodaysCamerasHaveNoneOfTheEffects) {
  for (const RobotKind kind : {RobotKind::kHumanoid, RobotKind::kRoboSapien}) {
    const CameraModel c = DefaultCamera(kind);
    EXPECT_EQ(c.edge_detect_loss, 0.0);
    EXPECT_EQ(c.head_blur_loss_per_radps, 0.0);
    EXPECT_EQ(c.walk_blur_loss, 0.0);
    EXPECT_EQ(c.wrong_goal_probability, 0.0);
    EXPECT_EQ(c.side_lost_probability, 0.0);
    EXPECT_EQ(c.clutter_ball_rate, 0.0);
    EXPECT_EQ(c.latency_s, 0.0);
    ViewConditions view{0.9, 1.5, 1.0};
    for (const double range : {0.0, 1.0, 3.3, 6.0}) {
      EXPECT_EQ(DetectionProbability(c, range, view), DetectionProbability(c, range));
    }
  }
}

TEST(SensorDifficulty, DetectionRateFollowsTheConfiguredRangeCurve) {
  auto spec = MutableSpec();
  spec->humanoid.camera.detect_probability_near = 0.9;
  spec->humanoid.camera.detect_probability_far = 0.1;
  for (const double range : {1.0, 2.5, 4.5}) {
    auto owned = HumanoidFacingPost3(spec, range, 3);
    World& world = *owned;
    const int frames = 1500;
    int seen = 0;
    for (int i = 0; i < frames; ++i)
      seen += CountPost(world.Capture(RobotKind::kHumanoid), ObjectId::kPost3);
    const RangeBearing truth =
        ToRangeBearing(world.RobotPose(RobotKind::kHumanoid), world.spec().field.PostPosition(2));
    ExpectRate(seen, frames, DetectionProbability(spec->humanoid.camera, truth.range),
               "range curve");
  }
}

TEST(SensorDifficulty, DetectionRateFallsTowardsTheImageEdge) {
  auto spec = MutableSpec();
  spec->humanoid.camera.edge_detect_loss = 0.6;
  const CameraModel& camera = spec->humanoid.camera;
  auto owned = HumanoidFacingPost3(spec, 2.0, 4);
  World& world = *owned;
  const double half_fov = 0.5 * camera.horizontal_fov_rad;
  for (const double fraction : {0.0, 0.5, 0.85}) {
    // Turn the head so that the post is `fraction` of the half field of view off the axis.
    world.SetHeadTarget(RobotKind::kHumanoid, -fraction * half_fov, 0.0);
    world.Advance(1.0);
    const int frames = 1500;
    int seen = 0;
    for (int i = 0; i < frames; ++i)
      seen += CountPost(world.Capture(RobotKind::kHumanoid), ObjectId::kPost3);
    const RangeBearing truth =
        ToRangeBearing(world.RobotPose(RobotKind::kHumanoid), world.spec().field.PostPosition(2));
    const double p = DetectionProbability(camera, truth.range) * (1.0 - 0.6 * fraction * fraction);
    ExpectRate(seen, frames, p, "edge");
  }
}

TEST(SensorDifficulty, HeadBlurSuppressesAboveTheThresholdAndThinsBelowIt) {
  CameraModel c = DefaultCamera(RobotKind::kHumanoid);
  c.blur_threshold_radps = 1.0;
  c.head_blur_loss_per_radps = 0.5;
  EXPECT_TRUE(BlurredOut(c, 1.01));
  EXPECT_FALSE(BlurredOut(c, 0.99));
  const double still = DetectionProbability(c, 2.0, {0.0, 0.0, 0.0});
  EXPECT_DOUBLE_EQ(DetectionProbability(c, 2.0, {0.0, 0.8, 0.0}), still * 0.6);

  // In the world: while the head turns faster than the threshold nothing is seen.
  auto spec = MutableSpec();
  spec->humanoid.camera.blur_threshold_radps = 1.0;
  auto owned = HumanoidFacingPost3(spec, 2.0, 5);
  World& world = *owned;
  world.SetHeadTarget(RobotKind::kHumanoid, 1.0, 0.0);
  world.Advance(0.6);
  world.SetHeadTarget(RobotKind::kHumanoid, -1.0, 0.0);
  int fast = 0;
  for (int i = 0; i < 200; ++i) {
    world.Step();
    const HeadState head = world.head(RobotKind::kHumanoid);
    if (std::hypot(head.pan_rate_radps, head.tilt_rate_radps) <= 1.0) continue;
    ++fast;
    EXPECT_TRUE(world.Capture(RobotKind::kHumanoid).detections.empty());
  }
  EXPECT_GT(fast, 20);
}

TEST(SensorDifficulty, WalkingThinsDetectionsInProportionToSpeed) {
  auto spec = MutableSpec();
  spec->robosapien.camera.walk_blur_loss = 0.5;
  World world(spec, WorldStart{}, 6);
  world.PlaceRobot(RobotKind::kHumanoid, {-2.5, -1.8, 0.0});
  world.PlaceRobot(RobotKind::kRoboSapien, {0.0, 0.3, 0.0});
  world.PlaceBall({-2.0, 1.8});
  const CameraModel& camera = spec->robosapien.camera;
  // Turning on the spot at full rate: the robot stays put, the goal sweeps through the view; count
  // post 3 against the probability it had at each frame.
  world.SetWalk(RobotKind::kRoboSapien, {0.0, 0.0, 10.0});
  world.Advance(1.0);
  double expected = 0.0, variance = 0.0;
  int seen = 0, frames = 0;
  for (int i = 0; i < 1500 && frames < 600; ++i) {
    world.Advance(1.0 / 30.0);
    const Pose2 pose = world.RobotPose(RobotKind::kRoboSapien);
    const RangeBearing truth = ToRangeBearing(pose, world.spec().field.PostPosition(2));
    if (std::abs(truth.bearing) > 0.25 * camera.horizontal_fov_rad)
      continue;  // well inside the view
    const CameraFrame frame = world.Capture(RobotKind::kRoboSapien);
    const double p = DetectionProbability(camera, truth.range) * 0.5;  // top turn rate: fraction 1
    expected += p;
    variance += p * (1.0 - p);
    seen += CountPost(frame, ObjectId::kPost3);
    ++frames;
  }
  ASSERT_GT(frames, 200);
  EXPECT_NEAR(seen, expected, 3.3 * std::sqrt(variance));
}

TEST(SensorDifficulty, WrongGoalAndLostSidesAtTheirConfiguredRates) {
  auto spec = MutableSpec();
  spec->humanoid.camera.wrong_goal_probability = 0.2;
  spec->humanoid.camera.side_lost_probability = 0.3;
  spec->humanoid.camera.detect_probability_near = 1.0;
  spec->humanoid.camera.detect_probability_far = 1.0;
  World world(spec, WorldStart{}, 7);
  world.PlaceRobot(RobotKind::kHumanoid, {0.0, 0.0, 0.0});  // both posts of goal B in view, 3 m
  world.PlaceRobot(RobotKind::kRoboSapien, {-2.5, -1.8, 0.0});
  world.PlaceBall({-2.0, 1.8});
  const int frames = 3000;
  int wrong_frames = 0, posts = 0, side_lost = 0;
  for (int i = 0; i < frames; ++i) {
    const CameraFrame frame = world.Capture(RobotKind::kHumanoid);
    int wrong = 0, right = 0;
    for (const Detection& d : frame.detections) {
      const int id = static_cast<int>(d.object);
      if (id >= kPostCount) continue;
      ++posts;
      side_lost += !d.side_known;
      (id < 2 ? wrong : right) += 1;
      if (id < 2) {
        EXPECT_TRUE(d.false_positive);
      }
    }
    EXPECT_TRUE(wrong == 0 || right == 0) << "a goal flips as a whole";
    wrong_frames += wrong > 0;
  }
  ExpectRate(wrong_frames, frames, 0.2, "wrong goal");
  ExpectRate(side_lost, posts, 0.3, "side lost");
}

TEST(SensorDifficulty, ClutterBallsLieBeyondTheLinesAtTheConfiguredRate) {
  auto spec = MutableSpec();
  spec->robosapien.camera.clutter_ball_rate = 0.8;
  World world(spec, WorldStart{}, 8);
  world.PlaceRobot(RobotKind::kHumanoid, {-2.5, -1.8, 0.0});
  world.PlaceRobot(RobotKind::kRoboSapien, {1.5, 0.0, 0.0});  // 1.5 m from goal line B
  world.PlaceBall({-2.0, 1.8});
  const FieldSpec& f = world.spec().field;
  const Pose2 pose = world.RobotPose(RobotKind::kRoboSapien);
  const int frames = 3000;
  int clutter = 0;
  for (int i = 0; i < frames; ++i) {
    for (const Detection& d : world.Capture(RobotKind::kRoboSapien).detections) {
      if (!d.false_positive) continue;
      ASSERT_EQ(d.object, ObjectId::kBall);
      ++clutter;
      const Vec2 at = pose.ToParent(
          Vec2(d.range_m * std::cos(d.bearing_rad), d.range_m * std::sin(d.bearing_rad)));
      EXPECT_GT(std::max(std::abs(at.x()) - 0.5 * f.length_m, std::abs(at.y()) - 0.5 * f.width_m),
                -0.5);
    }
  }
  // Some clutter leaves the (pitched-down) view, so the rate is an upper bound; most stays.
  EXPECT_LE(clutter, frames * 0.8 + 3.3 * std::sqrt(frames * 0.8));
  EXPECT_GT(clutter, frames * 0.2);
}

TEST(SensorDifficulty, LatencyDeliversEachFrameLate) {
  auto spec = MutableSpec();
  spec->humanoid.camera.latency_s = 0.1;
  World late(spec, WorldStart{}, 9);
  World now(DefaultSpec(), WorldStart{}, 9);
  const double period = 1.0 / 30.0;
  int delivered = 0;
  for (int i = 0; i < 60; ++i) {
    late.Advance(period);
    now.Advance(period);
    const CameraFrame frame = late.Capture(RobotKind::kHumanoid);
    now.Capture(RobotKind::kHumanoid);
    // The first frame is taken at one period; nothing arrives before it is 0.1 s old, then every
    // frame arrives exactly 0.1 s (24 physics steps) after it was taken.
    if (late.time_s() < period + 0.1 - 1e-9) {
      EXPECT_TRUE(frame.detections.empty());
      EXPECT_DOUBLE_EQ(frame.time_s, late.time_s());
      continue;
    }
    EXPECT_NEAR(late.time_s() - frame.time_s, 0.1, 1e-9);
    ++delivered;
  }
  EXPECT_GT(delivered, 50);
  EXPECT_EQ(late.steps(), now.steps());
}

TEST(SensorDifficulty, ScaleZeroIsTodayScaleOneTheTargetAndBeyondIsHarder) {
  const CameraModel today = DefaultCamera(RobotKind::kHumanoid);
  CameraModel target = today;
  target.detect_probability_far = 0.2;
  target.edge_detect_loss = 0.4;
  target.blur_threshold_radps = 1.0;
  target.latency_s = 0.1;
  const CameraModel zero = ScaleDifficulty(today, target, 0.0);
  EXPECT_EQ(zero.detect_probability_far, today.detect_probability_far);
  EXPECT_EQ(zero.edge_detect_loss, 0.0);
  EXPECT_EQ(zero.blur_threshold_radps, today.blur_threshold_radps);
  const CameraModel one = ScaleDifficulty(today, target, 1.0);
  EXPECT_EQ(one.detect_probability_far, 0.2);
  EXPECT_EQ(one.latency_s, 0.1);
  const CameraModel twice = ScaleDifficulty(today, target, 2.0);
  EXPECT_NEAR(twice.detect_probability_far, 0.0, 1e-12);  // 0.5 - 2 x 0.3, clamped
  EXPECT_NEAR(twice.edge_detect_loss, 0.8, 1e-12);
  EXPECT_NEAR(twice.blur_threshold_radps, 0.05, 1e-12);  // clamped above 0
  EXPECT_NEAR(twice.latency_s, 0.2, 1e-12);
}

TEST(SensorDifficulty, EachRobotInstanceHasItsOwnBlurAndLatencyQueue) {
  // Two humanoids facing goal B side by side: one head swings, the other stays still; the still
  // one keeps seeing, and each robot's delayed frames are its own.
  auto spec = MutableSpec();
  spec->humanoid.camera.blur_threshold_radps = 1.0;
  spec->humanoid.camera.latency_s = 0.1;
  WorldStart start;
  start.robots = {{RobotKind::kHumanoid, {1.0, 0.3, 0.0}, 0},
                  {RobotKind::kHumanoid, {1.0, -0.3, 0.0}, 0}};
  start.ball_position = {-2.0, 1.8};
  World world(spec, start, 10);
  ASSERT_EQ(world.robot_count(), 2);
  world.SetHeadTarget(0, 1.0, 0.0);
  world.Advance(0.6);
  world.SetHeadTarget(0, -1.0, 0.0);
  std::vector<double> taken_by_1;
  int swinging = 0, seen_by_still = 0;
  for (int i = 0; i < 200; ++i) {
    world.Step();
    const bool fast = std::hypot(world.head(0).pan_rate_radps, world.head(0).tilt_rate_radps) > 1.0;
    const CameraFrame frame0 = world.Capture(0);
    if (i % 2 == 0) continue;  // robot 1 captures every other step only
    taken_by_1.push_back(world.time_s());
    const CameraFrame frame1 = world.Capture(1);
    if (world.time_s() < 0.6 + 0.1 + 1e-9) continue;
    EXPECT_NEAR(world.time_s() - frame1.time_s, 0.1, world.dt_s() + 1e-9);
    bool own = false;
    for (const double t : taken_by_1) own = own || std::abs(t - frame1.time_s) < 1e-9;
    EXPECT_TRUE(own) << "robot 1 got a frame it did not take at " << frame1.time_s;
    if (fast) {
      ++swinging;
      seen_by_still += !frame1.detections.empty();
    }
    (void)frame0;
  }
  EXPECT_GT(swinging, 10);
  EXPECT_GT(seen_by_still, swinging / 2);
}

}  // namespace
}  // namespace headstart::sim
