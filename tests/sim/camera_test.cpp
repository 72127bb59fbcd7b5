#include "sim/camera.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/world.hpp"
#include "sim_test_util.hpp"

namespace headstart::sim {
namespace {

using testing::DefaultSpec;
using testing::MutableSpec;

constexpr int kFrames = 200;

TEST(Camera, FieldOfViewIsAPinholeFrustumCutAtMaxRange) {
  const CameraModel c = DefaultCamera(RobotKind::kHumanoid);  // 60 x 45 deg, 6 m
  EXPECT_TRUE(InFieldOfView(c, {2, 0, 0}));
  EXPECT_FALSE(InFieldOfView(c, {-2, 0, 0}));
  EXPECT_TRUE(InFieldOfView(c, {2, 2 * std::tan(DegToRad(29)), 0}));
  EXPECT_FALSE(InFieldOfView(c, {2, 2 * std::tan(DegToRad(31)), 0}));
  EXPECT_TRUE(InFieldOfView(c, {2, 0, -2 * std::tan(DegToRad(22))}));
  EXPECT_FALSE(InFieldOfView(c, {2, 0, -2 * std::tan(DegToRad(23))}));
  EXPECT_FALSE(InFieldOfView(c, {6.1, 0, 0}));
}

TEST(Camera, ProbabilityFallsLinearlyAndSigmasGrowWithRange) {
  const CameraModel c = DefaultCamera(RobotKind::kHumanoid);
  EXPECT_DOUBLE_EQ(DetectionProbability(c, 0.0), c.detect_probability_near);
  EXPECT_DOUBLE_EQ(DetectionProbability(c, c.max_range_m), c.detect_probability_far);
  EXPECT_NEAR(DetectionProbability(c, 0.5 * c.max_range_m),
              0.5 * (c.detect_probability_near + c.detect_probability_far), 1e-12);
  EXPECT_DOUBLE_EQ(RangeSigma(c, 2.0), c.range_sigma_fraction * 2.0 + c.range_sigma_floor_m);
  EXPECT_DOUBLE_EQ(BearingSigma(c, 2.0), c.bearing_sigma_rad + 2.0 * c.bearing_sigma_per_m);
}

int CountSeen(World& world, RobotKind robot, ObjectId id, int frames = kFrames) {
  int seen = 0;
  for (int i = 0; i < frames; ++i) {
    for (const Detection& d : world.Capture(robot).detections) seen += (d.object == id);
  }
  return seen;
}

TEST(Camera, APostBehindTheOtherRobotIsNotSeenAndItsPartnerLosesItsSide) {
  // The RoboSapien looks at goal B; the humanoid stands between it and post 3.
  World world(DefaultSpec(), WorldStart{}, 5);
  world.PlaceRobot(RobotKind::kRoboSapien, {1.0, 0.8, 0.0});
  world.PlaceRobot(RobotKind::kHumanoid, {2.0, 0.8, 0.0});
  world.PlaceBall({-2.0, -1.5});
  EXPECT_EQ(CountSeen(world, RobotKind::kRoboSapien, ObjectId::kPost3), 0);
  EXPECT_GT(CountSeen(world, RobotKind::kRoboSapien, ObjectId::kRobot), kFrames / 2);
  for (int i = 0; i < 20; ++i) {
    for (const Detection& d : world.Capture(RobotKind::kRoboSapien).detections) {
      if (d.object == ObjectId::kPost4) {
        EXPECT_FALSE(d.side_known);
      }
    }
  }
  // Out of the way, the same post is seen and both posts know their side.
  world.PlaceRobot(RobotKind::kHumanoid, {-2.0, -1.0, 0.0});
  EXPECT_GT(CountSeen(world, RobotKind::kRoboSapien, ObjectId::kPost3), kFrames / 2);
  bool both = false;
  for (int i = 0; i < 20; ++i) {
    const CameraFrame frame = world.Capture(RobotKind::kRoboSapien);
    int posts = 0;
    for (const Detection& d : frame.detections)
      posts += (d.object == ObjectId::kPost3 || d.object == ObjectId::kPost4);
    if (posts < 2) continue;
    both = true;
    for (const Detection& d : frame.detections) {
      if (d.object == ObjectId::kPost3 || d.object == ObjectId::kPost4) {
        EXPECT_TRUE(d.side_known);
      }
    }
  }
  EXPECT_TRUE(both);
}

TEST(Camera, TheBallBehindTheOtherRobotIsNotSeen) {
  World world(DefaultSpec(), WorldStart{}, 5);
  world.PlaceRobot(RobotKind::kHumanoid, {0.0, 0.0, 0.0});
  world.PlaceBall({1.5, 0.0});
  world.PlaceRobot(RobotKind::kRoboSapien, {2.5, 1.5, 0.0});
  EXPECT_GT(CountSeen(world, RobotKind::kHumanoid, ObjectId::kBall), kFrames / 2);
  world.PlaceRobot(RobotKind::kRoboSapien, {0.9, 0.0, kPi});
  EXPECT_EQ(CountSeen(world, RobotKind::kHumanoid, ObjectId::kBall), 0);
  EXPECT_GT(CountSeen(world, RobotKind::kHumanoid, ObjectId::kRobot), kFrames / 2);
}

TEST(Camera, ObjectsOutsideTheFieldOfViewAreNotSeen) {
  World world(DefaultSpec(), WorldStart{}, 5);
  world.PlaceRobot(RobotKind::kHumanoid, {0.0, 0.0, 0.0});     // faces goal B
  world.PlaceRobot(RobotKind::kRoboSapien, {0.0, -2.0, 0.0});  // 90 deg to the right
  world.PlaceBall({-1.0, 0.0});                                // behind
  int seen_b = 0;
  for (int i = 0; i < kFrames; ++i) {
    for (const Detection& d : world.Capture(RobotKind::kHumanoid).detections) {
      EXPECT_NE(d.object, ObjectId::kPost1);
      EXPECT_NE(d.object, ObjectId::kPost2);
      EXPECT_NE(d.object, ObjectId::kBall);
      EXPECT_NE(d.object, ObjectId::kRobot);
      seen_b += (d.object == ObjectId::kPost3 || d.object == ObjectId::kPost4);
    }
  }
  EXPECT_GT(seen_b, kFrames / 2);  // goal B is in front, 3 m away
  // Ball 45 deg to the left: outside the 60 deg wide view, inside once the head pans to it.
  world.PlaceBall({1.0, 1.0});
  EXPECT_EQ(CountSeen(world, RobotKind::kHumanoid, ObjectId::kBall), 0);
  world.SetHeadTarget(RobotKind::kHumanoid, kPi / 4, 0.2);
  world.Advance(1.0);
  EXPECT_GT(CountSeen(world, RobotKind::kHumanoid, ObjectId::kBall), kFrames / 2);
  // Bearings stay relative to the body, not the head.
  for (const Detection& d : world.Capture(RobotKind::kHumanoid).detections) {
    if (d.object == ObjectId::kBall) {
      EXPECT_NEAR(d.bearing_rad, kPi / 4, 0.15);
    }
  }
}

TEST(Camera, RangeAndBearingErrorsHaveTheConfiguredSigmaAndDetectionRate) {
  World world(DefaultSpec(), WorldStart{}, 11);
  world.PlaceRobot(RobotKind::kHumanoid, {0.0, 0.8, 0.0});
  world.PlaceRobot(RobotKind::kRoboSapien, {-2.0, -1.5, 0.0});
  world.PlaceBall({-2.5, 1.5});
  const CameraModel& camera = DefaultSpec()->humanoid.camera;
  const Vec2 post = DefaultSpec()->field.PostPosition(2);
  const RangeBearing truth = ToRangeBearing(world.RobotPose(RobotKind::kHumanoid), post);
  const int frames = 4000;
  int seen = 0;
  double sr = 0, sr2 = 0, sb = 0, sb2 = 0;
  for (int i = 0; i < frames; ++i) {
    for (const Detection& d : world.Capture(RobotKind::kHumanoid).detections) {
      if (d.object != ObjectId::kPost3) continue;
      ++seen;
      EXPECT_DOUBLE_EQ(d.range_sigma_m, RangeSigma(camera, truth.range));
      EXPECT_DOUBLE_EQ(d.bearing_sigma_rad, BearingSigma(camera, truth.range));
      const double er = d.range_m - truth.range, eb = AngleDifference(d.bearing_rad, truth.bearing);
      sr += er;
      sr2 += er * er;
      sb += eb;
      sb2 += eb * eb;
    }
  }
  ASSERT_GT(seen, 100);
  const double p = DetectionProbability(camera, truth.range);
  EXPECT_NEAR(double(seen) / frames, p, 4.0 * std::sqrt(p * (1 - p) / frames));
  const double sigma_r = RangeSigma(camera, truth.range),
               sigma_b = BearingSigma(camera, truth.range);
  EXPECT_NEAR(sr / seen, 0.0, 4.0 * sigma_r / std::sqrt(seen));
  EXPECT_NEAR(sb / seen, 0.0, 4.0 * sigma_b / std::sqrt(seen));
  EXPECT_NEAR(std::sqrt(sr2 / seen), sigma_r, 0.1 * sigma_r);
  EXPECT_NEAR(std::sqrt(sb2 / seen), sigma_b, 0.1 * sigma_b);
}

TEST(Camera, NothingIsSeenWhileTheHeadTurnsFasterThanTheBlurThreshold) {
  World world(DefaultSpec(), WorldStart{}, 5);
  world.PlaceRobot(RobotKind::kHumanoid, {0.0, 0.8, 0.0});
  world.SetHeadTarget(RobotKind::kHumanoid, 1.0, 0.0);
  world.Advance(0.5);
  world.SetHeadTarget(RobotKind::kHumanoid, 0.0, 0.0);
  int blurred_frames = 0;
  for (int i = 0; i < 240; ++i) {
    world.Step();
    if (world.head(RobotKind::kHumanoid).pan_rate_radps == 0.0) break;
    ASSERT_GT(std::abs(world.head(RobotKind::kHumanoid).pan_rate_radps),
              DefaultSpec()->humanoid.camera.blur_threshold_radps);
    EXPECT_TRUE(world.Capture(RobotKind::kHumanoid).detections.empty());
    ++blurred_frames;
  }
  EXPECT_GT(blurred_frames, 10);  // 1 rad at 5 rad/s: about 48 steps
  EXPECT_EQ(world.head(RobotKind::kHumanoid).pan_rad, 0.0);
  EXPECT_GT(CountSeen(world, RobotKind::kHumanoid, ObjectId::kPost3), kFrames / 2);
}

TEST(Camera, FalsePositivesArriveAtTheConfiguredRateInsideTheView) {
  auto spec = MutableSpec();
  spec->humanoid.camera.false_positive_rate = 1.5;
  World world(spec, WorldStart{}, 5);
  world.PlaceRobot(RobotKind::kHumanoid, {0.0, 0.0, 0.5});
  world.SetHeadTarget(RobotKind::kHumanoid, -0.3, 0.0);
  world.Advance(0.5);
  const CameraModel& camera = spec->humanoid.camera;
  const int frames = 4000;
  int false_count = 0;
  for (int i = 0; i < frames; ++i) {
    for (const Detection& d : world.Capture(RobotKind::kHumanoid).detections) {
      if (!d.false_positive) continue;
      ++false_count;
      EXPECT_GT(d.range_m, 0.0);
      EXPECT_LE(d.range_m, camera.max_range_m);
      EXPECT_LE(std::abs(d.bearing_rad - (-0.3)), 0.5 * camera.horizontal_fov_rad + 1e-9);
      EXPECT_FALSE(d.side_known);
    }
  }
  EXPECT_NEAR(double(false_count) / frames, 1.5, 4.0 * std::sqrt(1.5 / frames));
  // None by default.
  World clean(DefaultSpec(), WorldStart{}, 5);
  for (int i = 0; i < kFrames; ++i) {
    for (const Detection& d : clean.Capture(RobotKind::kHumanoid).detections)
      EXPECT_FALSE(d.false_positive);
  }
}

TEST(Camera, RoboSapienSeesTheBallAtItsFeetAndTheGoalAtOnce) {
  World world(DefaultSpec(), WorldStart{}, 5);
  world.PlaceRobot(RobotKind::kRoboSapien, {1.0, 0.0, 0.0});
  world.PlaceRobot(RobotKind::kHumanoid, {-2.0, 1.5, 0.0});
  world.PlaceBall({1.2, 0.0});
  int both = 0;
  for (int i = 0; i < kFrames; ++i) {
    bool ball = false, post = false;
    for (const Detection& d : world.Capture(RobotKind::kRoboSapien).detections) {
      ball |= d.object == ObjectId::kBall;
      post |= d.object == ObjectId::kPost3 || d.object == ObjectId::kPost4;
    }
    both += ball && post;
  }
  EXPECT_GT(both, kFrames / 2);
  // The narrow humanoid camera cannot do that from the same place.
  World narrow(DefaultSpec(), WorldStart{}, 5);
  narrow.PlaceRobot(RobotKind::kHumanoid, {1.0, 0.0, 0.0});
  narrow.PlaceRobot(RobotKind::kRoboSapien, {-2.0, 1.5, 0.0});
  narrow.PlaceBall({1.2, 0.0});
  EXPECT_EQ(CountSeen(narrow, RobotKind::kHumanoid, ObjectId::kBall), 0);
}

}  // namespace
}  // namespace headstart::sim
