#include "perception/ball_filter.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdio>

#include "core/error.hpp"
#include "core/random.hpp"

namespace headstart::perception {
namespace {

using Vec4 = Eigen::Vector4d;
using Mat4 = Eigen::Matrix4d;

std::pair<double, double> NeesBand(int runs, int dof) {
  const double k = static_cast<double>(runs) * dof;
  const auto quantile = [k](double z) {
    const double a = 2.0 / (9.0 * k);
    return k * std::pow(1.0 - a + z * std::sqrt(a), 3.0);
  };
  return {quantile(-1.959964) / runs, quantile(1.959964) / runs};
}

template <int N>
Eigen::Matrix<double, N, 1> Sample(const Eigen::Matrix<double, N, N>& cov, RandomStream& random) {
  const Eigen::Matrix<double, N, N> root = cov.llt().matrixL();
  Eigen::Matrix<double, N, 1> unit;
  for (int i = 0; i < N; ++i) unit[i] = random.Normal();
  return root * unit;
}

Detection SeeBall(const Pose2& robot, const Vec2& ball, RandomStream& random) {
  const RangeBearing rb = ToRangeBearing(robot, ball);
  Detection d;
  d.object = ObjectId::kBall;
  d.range_sigma_m = 0.03 + 0.05 * rb.range;
  d.bearing_sigma_rad = 0.03;
  d.range_m = rb.range + random.Normal(0.0, d.range_sigma_m);
  d.bearing_rad = WrapAngle(rb.bearing + random.Normal(0.0, d.bearing_sigma_rad));
  return d;
}

PoseEstimate Known(const Pose2& pose, double sigma_xy = 0.01, double sigma_phi = 0.005) {
  return {pose, Eigen::Vector3d(sigma_xy * sigma_xy, sigma_xy * sigma_xy, sigma_phi * sigma_phi)
                    .asDiagonal()};
}

TEST(BallFilter, RollingFrictionSlowsTheBallToRestWithoutReversing) {
  BallFilterParams params;
  params.rolling_deceleration_mps2 = 0.4;
  const BallFilter filter(params);
  const Vec4 start(0.0, 0.0, 0.6, 0.8);  // 1 m/s
  const Vec4 after_1s = filter.Roll(start, 1.0);
  EXPECT_NEAR(after_1s[0], 0.6 * (1.0 - 0.2), 1e-12);  // s = v t - a t^2 / 2 along the motion
  EXPECT_NEAR(after_1s[1], 0.8 * (1.0 - 0.2), 1e-12);
  EXPECT_NEAR(after_1s.tail<2>().norm(), 0.6, 1e-12);
  const Vec4 rest = filter.Roll(start, 10.0);
  EXPECT_NEAR(rest.head<2>().norm(), 1.0 / (2.0 * 0.4), 1e-12);  // v^2 / 2a, then it stays
  EXPECT_EQ(rest.tail<2>(), Vec2::Zero());
  Vec4 stepped = start;
  for (int i = 0; i < 1000; ++i) stepped = filter.Roll(stepped, 0.01);
  EXPECT_NEAR((stepped - rest).norm(), 0.0, 1e-9);
  EXPECT_EQ(filter.Roll(Vec4(1.0, 2.0, 0.0, 0.0), 3.0), Vec4(1.0, 2.0, 0.0, 0.0));
}

TEST(BallFilter, MonteCarloNeesOfARollingBallLiesInsideTheChiSquareBand) {
  const BallFilterParams params;
  const int runs = 120, steps = 60;
  const double dt = 0.05;
  const Vec4 nominal(-1.5, -0.8, 1.4, 0.5);
  const Mat4 prior = Vec4(0.1 * 0.1, 0.1 * 0.1, 0.15 * 0.15, 0.15 * 0.15).asDiagonal();
  const Pose2 robot{-2.0, -1.0, 0.5};
  const Eigen::Matrix3d pose_cov =
      Eigen::Vector3d(0.05 * 0.05, 0.05 * 0.05, 0.03 * 0.03).asDiagonal();
  std::vector<double> nees_sum(steps, 0.0);
  double blind_growth = 0.0;
  int rolling = 0;
  for (int run = 0; run < runs; ++run) {
    RandomStream random(DeriveSeed(7, "ball_nees", run));
    BallFilter filter(params);
    filter.Reset(nominal, prior);
    Vec4 truth = nominal + Sample<4>(prior, random);
    for (int step = 0; step < steps; ++step) {
      truth = filter.Roll(truth, dt) + Sample<4>(filter.ProcessNoise(dt), random);
      const double before = filter.Variances().x + filter.Variances().y;
      filter.Predict(dt);
      const bool blind = step >= 20 && step < 30;  // the robot looks away for half a second
      if (blind) blind_growth += filter.Variances().x + filter.Variances().y - before;
      if (!blind && step % 2 == 0) {
        // The robot's pose estimate is off by an error drawn from the covariance it reports.
        const Eigen::Vector3d pose_error = Sample<3>(pose_cov, random);
        const PoseEstimate estimate{
            {robot.x + pose_error[0], robot.y + pose_error[1], robot.phi + pose_error[2]},
            pose_cov};
        filter.Update(SeeBall(robot, truth.head<2>(), random), estimate);
      }
      const Vec4 error = truth - filter.mean();
      nees_sum[step] += error.dot(filter.covariance().ldlt().solve(error));
    }
    EXPECT_EQ(filter.counters().ukf.resets, 0);
    if (truth.tail<2>().norm() > 0.1) ++rolling;
  }
  EXPECT_GT(rolling, runs * 9 / 10);  // a rolling ball, not mostly the stopped regime
  EXPECT_GT(blind_growth, 0.0);
  const auto [low, high] = NeesBand(runs, 4);
  int inside = 0;
  for (int step = 0; step < steps; ++step) {
    const double mean = nees_sum[step] / runs;
    if (mean >= low && mean <= high) ++inside;
  }
  const double final_mean = nees_sum[steps - 1] / runs;
  std::printf("ball NEES final %.3f band [%.3f, %.3f], %d of %d steps inside\n", final_mean, low,
              high, inside, steps);
  EXPECT_GE(final_mean, low);
  EXPECT_LE(final_mean, high);
  EXPECT_GE(inside, static_cast<int>(0.85 * steps));
}

TEST(BallFilter, FirstSightingInitialisesThroughThePose) {
  BallFilter filter;
  EXPECT_FALSE(filter.initialised());
  const Pose2 robot{1.0, 1.0, kPi / 2};
  Detection d;
  d.object = ObjectId::kBall;
  d.range_m = 1.0;
  d.bearing_rad = 0.0;
  d.range_sigma_m = 0.05;
  d.bearing_sigma_rad = 0.02;
  EXPECT_EQ(filter.Update(d, Known(robot)), UpdateStatus::kAccepted);
  EXPECT_TRUE(filter.initialised());
  EXPECT_NEAR(filter.position().x(), 1.0, 1e-12);
  EXPECT_NEAR(filter.position().y(), 2.0, 1e-12);
  EXPECT_EQ(filter.velocity(), Vec2::Zero());
  // Range error lies along y here, bearing error along x (1 m away).
  EXPECT_NEAR(filter.Variances().y, 0.05 * 0.05 + 0.01 * 0.01, 1e-9);
  EXPECT_NEAR(filter.Variances().x, 0.02 * 0.02 + 0.01 * 0.01 + 0.005 * 0.005, 1e-9);
  EXPECT_EQ(filter.counters().reinitialisations, 1);
}

TEST(BallFilter, VarianceGrowsWhileUnseenAndShrinksWhenLookedAt) {
  BallFilter filter;
  filter.Reset(Vec4(0.5, 0.0, 0.0, 0.0), Vec4(0.01, 0.01, 0.01, 0.01).asDiagonal());
  double previous = filter.Uncertainty({});
  for (int i = 0; i < 20; ++i) {
    filter.Predict(0.1);
    EXPECT_GT(filter.Uncertainty({}), previous);
    previous = filter.Uncertainty({});
  }
  RandomStream random(2);
  filter.Update(SeeBall(Pose2{}, Vec2(0.5, 0.0), random), Known(Pose2{}));
  EXPECT_LT(filter.Uncertainty({}), previous);
  const UncertaintyWeights w;
  EXPECT_DOUBLE_EQ(filter.Uncertainty(w), w.c_b * (filter.Variances().x + filter.Variances().y));
}

TEST(BallFilter, PoseUncertaintyInflatesTheSighting) {
  const Vec4 mean(1.0, 0.0, 0.0, 0.0);
  const Mat4 cov = Vec4(0.04, 0.04, 0.01, 0.01).asDiagonal();
  BallFilter sure, unsure;
  sure.Reset(mean, cov);
  unsure.Reset(mean, cov);
  RandomStream a(4), b(4);
  const Pose2 robot{-1.0, 0.0, 0.0};
  EXPECT_EQ(sure.Update(SeeBall(robot, Vec2(1.0, 0.0), a), Known(robot, 0.01, 0.005)),
            UpdateStatus::kAccepted);
  EXPECT_EQ(unsure.Update(SeeBall(robot, Vec2(1.0, 0.0), b), Known(robot, 0.2, 0.1)),
            UpdateStatus::kAccepted);
  // 2 m away a 0.1 rad heading doubt is 0.2 m sideways: the unsure robot learns less.
  EXPECT_GT(unsure.Variances().y, 2.0 * sure.Variances().y);
  EXPECT_GT(unsure.Variances().x, sure.Variances().x);
}

TEST(BallFilter, AMovedBallIsReacquiredAfterRepeatedGating) {
  BallFilter filter;
  const Pose2 robot{0.0, 0.0, 0.0};
  filter.Reset(Vec4(1.0, 0.0, 0.0, 0.0), Vec4(0.001, 0.001, 0.001, 0.001).asDiagonal());
  RandomStream random(8);
  const Vec2 moved(2.0, 1.5);
  for (int i = 0; i < filter.params().reinitialise_after_rejections; ++i) {
    EXPECT_EQ(filter.Update(SeeBall(robot, moved, random), Known(robot)),
              UpdateStatus::kRejectedGate);
  }
  EXPECT_LT((filter.position() - moved).norm(), 0.3);
  EXPECT_EQ(filter.counters().reinitialisations, 1);
  EXPECT_EQ(filter.Update(SeeBall(robot, moved, random), Known(robot)), UpdateStatus::kAccepted);
}

TEST(BallFilter, NanInputsAreRejectedAndCountedWithoutPoisoningTheState) {
  BallFilter filter;
  const Vec4 mean(1.0, 0.5, 0.2, 0.0);
  filter.Reset(mean, Vec4(0.01, 0.01, 0.01, 0.01).asDiagonal());
  const Pose2 robot{0.0, 0.0, 0.0};
  RandomStream random(1);
  Detection d = SeeBall(robot, Vec2(1.0, 0.5), random);
  d.bearing_rad = NAN;
  EXPECT_EQ(filter.Update(d, Known(robot)), UpdateStatus::kRejectedNonFinite);
  d = SeeBall(robot, Vec2(1.0, 0.5), random);
  EXPECT_EQ(filter.Update(d, Known(Pose2{NAN, 0.0, 0.0})), UpdateStatus::kRejectedNonFinite);
  filter.Predict(NAN);
  filter.Predict(-1.0);
  Detection post = d;
  post.object = ObjectId::kPost1;
  EXPECT_EQ(filter.Update(post, Known(robot)), UpdateStatus::kIgnored);
  const BallFilterCounters counters = filter.counters();
  EXPECT_EQ(counters.ukf.rejected_non_finite, 1);
  EXPECT_EQ(counters.rejected_inputs, 3);
  EXPECT_EQ(counters.ignored_detections, 1);
  EXPECT_EQ(counters.ukf.resets, 0);
  EXPECT_EQ(filter.mean(), mean);
  EXPECT_EQ(filter.Update(d, Known(robot)), UpdateStatus::kAccepted);
  EXPECT_TRUE(filter.covariance().allFinite());
}

TEST(BallFilter, InvalidParametersThrowInputError) {
  BallFilterParams params;
  params.rolling_deceleration_mps2 = -0.1;
  EXPECT_THROW(BallFilter{params}, InputError);
  params = {};
  params.acceleration_noise = 0.0;
  EXPECT_THROW(BallFilter{params}, InputError);
  params = {};
  params.sigma_points.alpha = 2.0;
  EXPECT_THROW(BallFilter{params}, InputError);
}

TEST(BallFilter, CovarianceAfterSightingIsTheUpdateAtThePredictedMeasurement) {
  const PoseEstimate robot{{0.5, -0.2, 0.4}, Eigen::Vector3d(0.01, 0.01, 0.004).asDiagonal()};
  const auto predicted_detection = [&](const BallFilter& filter) {
    const RangeBearing z = ToRangeBearing(robot.mean, filter.position());
    Detection d;
    d.object = ObjectId::kBall;
    d.range_m = z.range;
    d.bearing_rad = z.bearing;
    d.range_sigma_m = 0.08;
    d.bearing_sigma_rad = 0.03;
    return d;
  };
  // Unknown ball: the first sighting initialises, with the covariance it would give.
  BallFilter unknown;
  const Mat4 init = unknown.CovarianceAfterSighting(robot, 0.08, 0.03);
  BallFilter first = unknown;
  ASSERT_EQ(first.Update(predicted_detection(unknown), robot), UpdateStatus::kAccepted);
  EXPECT_LT((init - first.covariance()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_FALSE(unknown.initialised());

  BallFilter known;
  known.Reset(Vec4(1.5, 0.7, 0.1, 0.0), Vec4(0.2, 0.2, 0.1, 0.1).asDiagonal().toDenseMatrix());
  const Mat4 before = known.covariance();
  const Mat4 predicted = known.CovarianceAfterSighting(robot, 0.08, 0.03);
  EXPECT_EQ(known.covariance(), before);
  BallFilter updated = known;
  ASSERT_EQ(updated.Update(predicted_detection(known), robot), UpdateStatus::kAccepted);
  EXPECT_LT((predicted - updated.covariance()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(predicted(0, 0) + predicted(1, 1), before(0, 0) + before(1, 1));
}

}  // namespace
}  // namespace headstart::perception
