#include "perception/pose_filter.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <cstdio>

#include "core/error.hpp"
#include "core/random.hpp"

namespace headstart::perception {
namespace {

// Two-sided 95% band of the run-averaged NEES: chi-square(runs * dof) / runs, by the
// Wilson-Hilferty approximation (accurate to ~0.1% for the hundreds of degrees of freedom used
// here).
std::pair<double, double> NeesBand(int runs, int dof) {
  const double k = static_cast<double>(runs) * dof;
  const auto quantile = [k](double z) {
    const double a = 2.0 / (9.0 * k);
    return k * std::pow(1.0 - a + z * std::sqrt(a), 3.0);
  };
  return {quantile(-1.959964) / runs, quantile(1.959964) / runs};
}

Eigen::Vector3d PoseError(const Pose2& truth, const Pose2& estimate) {
  return {truth.x - estimate.x, truth.y - estimate.y, AngleDifference(truth.phi, estimate.phi)};
}

double Nees(const Pose2& truth, const PoseEstimate& estimate) {
  const Eigen::Vector3d e = PoseError(truth, estimate.mean);
  return e.dot(estimate.covariance.ldlt().solve(e));
}

Pose2 Move(const Pose2& pose, const Odometry& odometry) {
  const Vec2 p = pose.ToParent(Vec2(odometry.dx_m, odometry.dy_m));
  return {p.x(), p.y(), WrapAngle(pose.phi + odometry.dphi_rad)};
}

// A synthetic camera: range/bearing of a post with noise drawn from the sigmas it reports.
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

// Posts within the camera's field of view (+-50 deg about the body axis, as a fixed head).
std::vector<int> VisiblePosts(const FieldSpec& field, const Pose2& truth) {
  std::vector<int> posts;
  for (int post = 0; post < kPostCount; ++post) {
    const RangeBearing rb = ToRangeBearing(truth, field.PostPosition(post));
    if (std::abs(rb.bearing) < DegToRad(50.0) && rb.range > 0.3) posts.push_back(post);
  }
  return posts;
}

// Draws a sample of N(0, cov).
Eigen::Vector3d Sample(const Eigen::Matrix3d& cov, RandomStream& random) {
  const Eigen::Matrix3d root = cov.llt().matrixL();
  return root * Eigen::Vector3d(random.Normal(), random.Normal(), random.Normal());
}

TEST(PoseFilter, MonteCarloNeesLiesInsideTheChiSquareBand) {
  const FieldSpec field;
  const PoseFilterParams params;
  const int runs = 120, steps = 150;
  const double dt = 0.1;
  const Odometry command{0.04, 0.005, 0.02};  // a wide left-hand arc past goal B
  std::vector<double> nees_sum(steps, 0.0);
  int sightings = 0;
  for (int run = 0; run < runs; ++run) {
    RandomStream random(DeriveSeed(7, "pose_nees", run));
    const Pose2 nominal{-1.5, -1.2, 0.1};
    PoseFilter filter(field, params, nominal);
    // The truth is drawn from the filter's prior, so the filter is right to start where it does.
    const Eigen::Vector3d offset = Sample(filter.covariance(), random);
    Pose2 truth{nominal.x + offset[0], nominal.y + offset[1], WrapAngle(nominal.phi + offset[2])};
    for (int step = 0; step < steps; ++step) {
      // The robot moves by the command plus body-frame noise from the filter's own noise model.
      const Eigen::Vector3d noise = Sample(filter.OdometryNoise(command, dt), random);
      truth = Move(truth,
                   {command.dx_m + noise[0], command.dy_m + noise[1], command.dphi_rad + noise[2]});
      filter.Predict(command, dt);
      const std::vector<int> visible = VisiblePosts(field, truth);
      if (!visible.empty() && step % 2 == 0) {
        // The camera reports one post per frame, alternating between those in view.
        const int post = visible[static_cast<std::size_t>(step / 2) % visible.size()];
        filter.Update(SeePost(field, truth, post, random));
        ++sightings;
      }
      nees_sum[step] += Nees(truth, filter.Estimate());
    }
    EXPECT_EQ(filter.counters().ukf.resets, 0);
  }
  EXPECT_GT(sightings, runs * steps / 6);
  const auto [low, high] = NeesBand(runs, 3);
  int inside = 0;
  for (int step = 0; step < steps; ++step) {
    const double mean = nees_sum[step] / runs;
    if (mean >= low && mean <= high) ++inside;
  }
  const double final_mean = nees_sum[steps - 1] / runs;
  EXPECT_GE(final_mean, low);
  EXPECT_LE(final_mean, high);
  // A consistent filter leaves ~5% of the steps outside; allow for the correlation between steps.
  EXPECT_GE(inside, static_cast<int>(0.85 * steps)) << "band [" << low << ", " << high << "]";
  std::printf("pose NEES final %.3f band [%.3f, %.3f], %d of %d steps inside, %d sightings\n",
              final_mean, low, high, inside, steps, sightings);
}

TEST(PoseFilter, ConvergesFromAWrongPriorWhenItSeesPosts) {
  const FieldSpec field;
  const Pose2 truth{1.0, -0.6, 0.4};
  PoseFilter filter(field, {}, Pose2{0.3, 0.0, 0.0});  // 0.9 m and 0.4 rad off, sigma 0.5 / 0.3
  RandomStream random(21);
  for (int i = 0; i < 40; ++i) {
    filter.Predict({}, 0.1);
    filter.Update(SeePost(field, truth, i % kPostCount, random));  // the head scans all posts
  }
  const Eigen::Vector3d error = PoseError(truth, filter.pose());
  EXPECT_LT(error.head<2>().norm(), 0.2);
  EXPECT_LT(std::abs(error[2]), 0.1);
  EXPECT_LT(filter.Variances().x, 0.01);
  EXPECT_GT(filter.counters().ukf.accepted, 30);
}

TEST(PoseFilter, KidnappedRobotRelocalisesAfterAWideReset) {
  const FieldSpec field;
  for (int trial = 0; trial < 20; ++trial) {
    RandomStream random(DeriveSeed(5, "kidnap", trial));
    Pose2 truth{-1.0, 1.0, 0.0};
    PoseFilter filter(field, {}, truth);
    for (int i = 0; i < 20; ++i) filter.Update(SeePost(field, truth, i % kPostCount, random));
    const double settled = filter.Uncertainty({});
    // Teleported anywhere on the field, facing anywhere.
    truth = {random.Uniform(-2.8, 2.8), random.Uniform(-1.8, 1.8), random.Uniform(-kPi, kPi)};
    filter.ResetWide();
    ASSERT_TRUE(filter.lost());
    EXPECT_GT(filter.Uncertainty({}), 100.0 * settled);
    EXPECT_NEAR(filter.pose().x, 0.0, 1e-9);
    EXPECT_NEAR(filter.pose().y, 0.0, 1e-9);
    for (int i = 0; i < 60; ++i) {
      filter.Predict({}, 0.1);
      // The head scans the posts; a third of them the camera cannot tell left from right.
      filter.Update(SeePost(field, truth, i % kPostCount, random, i % 3 != 0));
    }
    EXPECT_FALSE(filter.lost()) << "trial " << trial;
    EXPECT_EQ(filter.counters().handoffs, 1) << "trial " << trial;
    const Eigen::Vector3d error = PoseError(truth, filter.pose());
    EXPECT_LT(error.head<2>().norm(), 0.2) << "trial " << trial;
    EXPECT_LT(std::abs(error[2]), 0.1) << "trial " << trial;
  }
}

TEST(PoseFilter, UnannouncedKidnappingIsDetectedByRepeatedGatingAndRecovers) {
  const FieldSpec field;
  Pose2 truth{-1.0, 1.0, 0.0};
  PoseFilter filter(field, {}, truth);
  RandomStream random(6);
  for (int i = 0; i < 20; ++i) filter.Update(SeePost(field, truth, i % kPostCount, random));
  truth = {1.5, -1.0, -2.0};
  for (int i = 0; i < 100; ++i) filter.Update(SeePost(field, truth, i % kPostCount, random));
  const PoseFilterCounters counters = filter.counters();
  EXPECT_GE(counters.lost_resets, 1);
  EXPECT_GE(counters.ukf.rejected_gate, filter.params().lost_after_rejections);
  EXPECT_LT(PoseError(truth, filter.pose()).head<2>().norm(), 0.2);
}

TEST(PoseFilter, DataAssociationPicksThePostOfTheGoalThatFits) {
  const FieldSpec field;
  const Pose2 truth{0.5, 0.3, kPi};  // facing goal A
  const Eigen::Matrix3d tight = Eigen::Vector3d(0.05, 0.05, 0.02).asDiagonal();
  RandomStream random(9);
  for (int post = 0; post < kPostCount; ++post) {
    PoseFilter filter(field);
    filter.Reset(truth, tight);
    const SightingResult result = filter.Update(SeePost(field, truth, post, random, false));
    EXPECT_EQ(result.status, UpdateStatus::kAccepted);
    EXPECT_EQ(result.post, post);
  }
  // With a heading doubt wider than the posts' angular separation both fit: ambiguous, rejected.
  {
    PoseFilter unsure(field);
    unsure.Reset(truth, Eigen::Vector3d(0.05, 0.05, 0.5).asDiagonal());
    const SightingResult result = unsure.Update(SeePost(field, truth, 0, random, false));
    EXPECT_TRUE(result.ambiguous);
    EXPECT_EQ(result.post, -1);
    EXPECT_EQ(unsure.counters().ambiguous, 1);
    EXPECT_EQ(unsure.Update(SeePost(field, truth, 0, random, true)).post, 0);
  }
  // A post of goal A seen where neither of its posts can be: rejected by the gate.
  PoseFilter filter(field);
  filter.Reset(truth, tight);
  Detection wrong = SeePost(field, truth, 0, random, false);
  wrong.range_m += 2.0;
  const SightingResult result = filter.Update(wrong);
  EXPECT_EQ(result.status, UpdateStatus::kRejectedGate);
  EXPECT_EQ(result.post, -1);
  EXPECT_EQ(filter.counters().ukf.rejected_gate, 1);
}

TEST(PoseFilter, NanOdometryAndNanSightingsDoNotPoisonTheFilter) {
  const FieldSpec field;
  const Pose2 truth{0.0, 0.5, 0.2};
  PoseFilter filter(field, {}, truth);
  RandomStream random(13);
  filter.Predict({NAN, 0.0, 0.0}, 0.1);
  filter.Predict({0.01, 0.0, INFINITY}, 0.1);
  filter.Predict({0.01, 0.0, 0.0}, NAN);
  Detection bad = SeePost(field, truth, 2, random);
  bad.range_m = NAN;
  EXPECT_EQ(filter.Update(bad).status, UpdateStatus::kRejectedNonFinite);
  bad = SeePost(field, truth, 2, random, false);
  bad.bearing_sigma_rad = NAN;
  EXPECT_EQ(filter.Update(bad).status, UpdateStatus::kRejectedNonFinite);
  const PoseFilterCounters counters = filter.counters();
  EXPECT_EQ(counters.rejected_odometry, 3);
  EXPECT_EQ(counters.ukf.rejected_non_finite, 2);
  EXPECT_EQ(counters.ukf.resets, 0);
  EXPECT_NEAR(filter.pose().x, truth.x, 1e-12);
  EXPECT_TRUE(filter.covariance().allFinite());
  // Still works afterwards.
  EXPECT_EQ(filter.Update(SeePost(field, truth, 2, random)).status, UpdateStatus::kAccepted);
}

TEST(PoseFilter, BallAndRobotDetectionsAreIgnored) {
  const FieldSpec field;
  PoseFilter filter(field);
  const Eigen::Matrix3d before = filter.covariance();
  CameraFrame frame;
  frame.detections.push_back({ObjectId::kBall, 1.0, 0.1, 0.05, 0.02, true, false});
  frame.detections.push_back({ObjectId::kRobot, 2.0, -0.3, 0.1, 0.05, true, false});
  filter.Update(frame);
  EXPECT_EQ(filter.counters().ignored_detections, 2);
  EXPECT_EQ(filter.covariance(), before);
}

TEST(PoseFilter, CovarianceStaysSpdAndUncertaintyTracksSightingsOverALongRun) {
  const FieldSpec field;
  Pose2 truth{0.0, 0.0, 0.0};
  PoseFilter filter(field, {}, truth);
  RandomStream random(17);
  const Odometry command{0.03, 0.0, 0.015};
  double blind_growth = 0.0;
  for (int step = 0; step < 4000; ++step) {
    truth = Move(truth, command);
    const double before = filter.Uncertainty({});
    filter.Predict(command, 0.05);
    if (step % 10 == 0) blind_growth += filter.Uncertainty({}) - before;
    if (step % 3 == 0) {
      Detection d = SeePost(field, truth, static_cast<int>(random.Index(kPostCount)), random,
                            random.Bernoulli(0.5));
      if (random.Bernoulli(0.05)) d.range_m += random.Uniform(-3.0, 3.0);  // false positives
      filter.Update(d);
    }
    ASSERT_TRUE(filter.covariance().allFinite());
    ASSERT_TRUE(IsSymmetricPositiveDefinite(filter.covariance())) << "step " << step;
  }
  EXPECT_GT(blind_growth, 0.0);  // odometry alone never shrinks the uncertainty
  EXPECT_EQ(filter.counters().ukf.resets, 0);
  EXPECT_LT(PoseError(truth, filter.pose()).head<2>().norm(), 0.3);
  const PoseVariances v = filter.Variances();
  const UncertaintyWeights w;
  EXPECT_DOUBLE_EQ(filter.Uncertainty(w), w.c_r * (v.x + v.y) + w.c_phi * v.phi);
}

TEST(PoseFilter, InvalidParametersThrowInputError) {
  const FieldSpec field;
  PoseFilterParams params;
  params.translation_noise_per_m = -0.1;
  EXPECT_THROW(PoseFilter(field, params), InputError);
  params = {};
  params.gate = 0.0;
  EXPECT_THROW(PoseFilter(field, params), InputError);
  params = {};
  params.lost_after_rejections = -1;
  EXPECT_THROW(PoseFilter(field, params), InputError);
  PoseFilter filter(field);
  EXPECT_THROW(filter.Reset({}, -Eigen::Matrix3d::Identity()), InputError);
}

TEST(PoseFilter, CovarianceAfterSightingIsTheUpdateAtThePredictedMeasurement) {
  const FieldSpec field;
  PoseFilter filter(field, {}, {1.0, 0.5, 0.3});
  filter.Reset({1.0, 0.5, 0.3}, Eigen::Vector3d(0.2, 0.3, 0.05).asDiagonal().toDenseMatrix());
  const Eigen::Matrix3d before = filter.covariance();
  const RangeBearing z = ToRangeBearing(filter.pose(), field.PostPosition(2));
  const Eigen::Matrix3d predicted = filter.CovarianceAfterSighting(2, 0.1, 0.03);
  EXPECT_EQ(filter.covariance(), before);  // the filter is unchanged
  // The real update with a sighting exactly where predicted leaves the same covariance.
  Detection d;
  d.object = ObjectId::kPost3;
  d.range_m = z.range;
  d.bearing_rad = z.bearing;
  d.range_sigma_m = 0.1;
  d.bearing_sigma_rad = 0.03;
  PoseFilter updated = filter;
  ASSERT_EQ(updated.Update(d).status, UpdateStatus::kAccepted);
  EXPECT_LT((predicted - updated.covariance()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(predicted.trace(), before.trace());
  // Out-of-range post index: nothing predicted.
  EXPECT_EQ(filter.CovarianceAfterSighting(7, 0.1, 0.03), before);
  // While lost, the grid's Gaussian stands in: one sighting narrows it.
  filter.ResetWide();
  const Eigen::Matrix3d wide = filter.covariance();
  EXPECT_LT(filter.CovarianceAfterSighting(2, 0.1, 0.03).trace(), wide.trace());
}

}  // namespace
}  // namespace headstart::perception
