#include "perception/grid_localiser.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"
#include "core/random.hpp"

namespace headstart::perception {
namespace {

Detection SeePost(const FieldSpec& field, const Pose2& truth, int post, RandomStream& random,
                  bool side_known = true) {
  const RangeBearing rb = ToRangeBearing(truth, field.PostPosition(post));
  Detection d;
  d.object = static_cast<ObjectId>(post);
  d.range_sigma_m = 0.05 + 0.05 * rb.range;
  d.bearing_sigma_rad = 0.03;
  d.range_m = rb.range + random.Normal(0.0, d.range_sigma_m);
  d.bearing_rad = WrapAngle(rb.bearing + random.Normal(0.0, d.bearing_sigma_rad));
  d.side_known = side_known;
  return d;
}

double PositionError(const Pose2& a, const Pose2& b) { return std::hypot(a.x - b.x, a.y - b.y); }

TEST(GridLocaliser, StartsUniformOverTheCarpetWithCoarseDefaults) {
  const FieldSpec field;
  const GridLocaliser grid(field);
  EXPECT_EQ(grid.cells_x(), 37);  // (6 + 2 x 0.7) / 0.2
  EXPECT_EQ(grid.cells_y(), 27);
  EXPECT_EQ(grid.heading_bins(), 16);
  EXPECT_NEAR(grid.Entropy(), std::log(static_cast<double>(grid.CellCount())), 1e-9);
  const PoseEstimate estimate = grid.Estimate();
  EXPECT_NEAR(estimate.mean.x, 0.0, 1e-9);
  EXPECT_NEAR(estimate.mean.y, 0.0, 1e-9);
  EXPECT_NEAR(estimate.covariance(0, 0), 7.4 * 7.4 / 12.0, 0.01);  // uniform over 7.4 m
}

TEST(GridLocaliser, ConvergesOnPostSightingsAndItsEntropyDrops) {
  const FieldSpec field;
  const Pose2 truth{1.1, -0.7, 2.0};
  for (const bool side_known : {true, false}) {
    GridLocaliser grid(field);
    RandomStream random(31);
    // One sighting may move mass between modes; each of the first full scans of the four posts
    // sharpens the belief, after which it stays on a few cells (noise moves mass between them).
    double entropy = grid.Entropy();
    const double start_entropy = entropy;
    for (int scan = 0; scan < 6; ++scan) {
      for (int post = 0; post < kPostCount; ++post) {
        grid.Update(SeePost(field, truth, post, random, side_known));
      }
      if (scan < 3) {
        EXPECT_LT(grid.Entropy(), entropy) << "scan " << scan << ", side known " << side_known;
      } else {
        EXPECT_LT(grid.Entropy(), 2.0) << "scan " << scan << ", side known " << side_known;
      }
      entropy = grid.Entropy();
    }
    EXPECT_LT(entropy, start_entropy - 5.0);
    EXPECT_LT(PositionError(grid.MapPose(), truth), 0.25) << "side known " << side_known;
    const PoseEstimate estimate = grid.Estimate();
    EXPECT_LT(PositionError(estimate.mean, truth), 0.2);
    EXPECT_LT(std::abs(AngleDifference(estimate.mean.phi, truth.phi)), 0.2);
    EXPECT_LT(estimate.covariance(0, 0), 0.05);
    EXPECT_GT(grid.CellProbability(truth), 0.01);
    EXPECT_EQ(grid.counters().accepted, 24);
  }
}

TEST(GridLocaliser, OdometryShiftsTheBeliefAlongTheHeadingAndTurnsIt) {
  const FieldSpec field;
  GridLocaliser grid(field);
  grid.Reset(Pose2{-1.0, 0.0, kPi / 2}, 0.1, 0.1);
  const double start_entropy = grid.Entropy();
  for (int i = 0; i < 25; ++i) grid.Predict({0.04, 0.0, 0.0});  // 1 m forward, which is +y
  PoseEstimate estimate = grid.Estimate();
  EXPECT_NEAR(estimate.mean.x, -1.0, 0.1);
  EXPECT_NEAR(estimate.mean.y, 1.0, 0.15);
  EXPECT_NEAR(AngleDifference(estimate.mean.phi, kPi / 2), 0.0, 0.1);
  EXPECT_GT(grid.Entropy(), start_entropy);  // motion blurs
  EXPECT_GT(grid.counters().motion_updates, 5);
  for (int i = 0; i < 20; ++i) grid.Predict({0.0, 0.0, -kPi / 40});  // turn right by pi/2
  estimate = grid.Estimate();
  EXPECT_NEAR(AngleDifference(estimate.mean.phi, 0.0), 0.0, 0.15);
  EXPECT_NEAR(estimate.mean.y, 1.0, 0.15);
  EXPECT_LT(PositionError(grid.MapPose(), Pose2{-1.0, 1.0, 0.0}), 0.3);
}

TEST(GridLocaliser, TracksAWalkingRobot) {
  const FieldSpec field;
  GridLocaliser grid(field);
  RandomStream random(12);
  Pose2 truth{-2.0, -1.0, 0.3};
  const Odometry step{0.05, 0.0, 0.02};
  for (int i = 0; i < 80; ++i) {
    const Vec2 p = truth.ToParent(Vec2(step.dx_m, step.dy_m));
    truth = {p.x(), p.y(), WrapAngle(truth.phi + step.dphi_rad)};
    grid.Predict(step);
    if (i % 2 == 0) grid.Update(SeePost(field, truth, (i / 2) % kPostCount, random, i % 3 != 0));
  }
  const PoseEstimate estimate = grid.Estimate();
  EXPECT_LT(PositionError(estimate.mean, truth), 0.3);
  EXPECT_LT(std::abs(AngleDifference(estimate.mean.phi, truth.phi)), 0.25);
}

TEST(GridLocaliser, NanAndNonPostInputsAreCountedAndLeaveTheBeliefAlone) {
  const FieldSpec field;
  GridLocaliser grid(field);
  grid.Reset(Pose2{0.5, 0.5, 0.0}, 0.3, 0.3);
  const double entropy = grid.Entropy();
  Detection d;
  d.object = ObjectId::kPost3;
  d.range_m = NAN;
  EXPECT_EQ(grid.Update(d), UpdateStatus::kRejectedNonFinite);
  d.object = ObjectId::kBall;
  d.range_m = 1.0;
  EXPECT_EQ(grid.Update(d), UpdateStatus::kIgnored);
  grid.Predict({NAN, 0.0, 0.0});
  EXPECT_EQ(grid.counters().rejected_non_finite, 2);
  EXPECT_EQ(grid.counters().ignored_detections, 1);
  EXPECT_DOUBLE_EQ(grid.Entropy(), entropy);
}

TEST(GridLocaliser, AnImpossibleSightingWithoutOutlierFloorResetsToUniform) {
  const FieldSpec field;
  GridLocaliserParams params;
  params.outlier_weight = 0.0;
  GridLocaliser grid(field, params);
  grid.Reset(Pose2{0.0, 0.0, 0.0}, 0.1, 0.1);
  Detection d;
  d.object = ObjectId::kPost1;
  d.range_m = 40.0;  // no cell is 40 m from a post
  d.range_sigma_m = 0.05;
  EXPECT_EQ(grid.Update(d), UpdateStatus::kReset);
  EXPECT_EQ(grid.counters().resets, 1);
  EXPECT_NEAR(grid.Entropy(), std::log(static_cast<double>(grid.CellCount())), 1e-9);
}

TEST(GridLocaliser, UncertaintyFollowsTheEstimate) {
  const FieldSpec field;
  GridLocaliser grid(field);
  grid.Reset(Pose2{1.0, 1.0, 1.0}, 0.3, 0.2);
  const PoseVariances v = grid.Variances();
  const UncertaintyWeights w;
  EXPECT_DOUBLE_EQ(grid.Uncertainty(w), w.c_r * (v.x + v.y) + w.c_phi * v.phi);
  EXPECT_NEAR(std::sqrt(v.x), 0.3, 0.05);
}

TEST(GridLocaliser, InvalidParametersThrowInputError) {
  const FieldSpec field;
  GridLocaliserParams params;
  params.cell_size_m = 0.0;
  EXPECT_THROW(GridLocaliser(field, params), InputError);
  params = {};
  params.heading_bins = 2;
  EXPECT_THROW(GridLocaliser(field, params), InputError);
  params = {};
  params.outlier_weight = 1.0;
  EXPECT_THROW(GridLocaliser(field, params), InputError);
  params = {};
  params.cell_size_m = 0.001;
  EXPECT_THROW(GridLocaliser(field, params), InputError);  // too many cells
}

}  // namespace
}  // namespace headstart::perception
