// Filter consistency in the simulated world: the humanoid walks the field looking around, its
// Bullet camera and odometry feed the pose and ball UKFs, and over many Monte-Carlo runs the
// average normalised estimation error squared (NEES) must lie in the 95% chi-square band. The
// filters are tuned to the robot as the farm tunes them (tasks/filter_tuning.hpp); a filter that
// over- or under-states its uncertainty fails here. Without the tuning (filter defaults) the ball
// NEES is about 0.3, a filter four times too cautious.

#include <gtest/gtest.h>

#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>
#include <memory>
#include <utility>
#include <vector>

#include "core/random.hpp"
#include "farm/experiment.hpp"
#include "io/config.hpp"
#include "perception/ball_filter.hpp"
#include "perception/pose_filter.hpp"
#include "sim/kinematics.hpp"
#include "sim/world.hpp"
#include "tasks/filter_tuning.hpp"
#include "tasks/scripted_play.hpp"

namespace headstart {
namespace {

struct Band {
  double low, high;
};

// Two-sided 95% band of the mean NEES of `runs` independent runs with `dof` degrees of freedom.
Band NeesBand(int dof, int runs) {
  const boost::math::chi_squared chi2(dof * runs);
  return {boost::math::quantile(chi2, 0.025) / runs, boost::math::quantile(chi2, 0.975) / runs};
}

std::shared_ptr<const sim::WorldSpec> Spec() {
  auto spec = std::make_shared<sim::WorldSpec>(
      sim::DefaultWorldSpec(std::string(HEADSTART_SOURCE_DIR) + "/assets"));
  return spec;
}

perception::PoseFilterParams TestPoseParams(const sim::RobotModel& robot) {
  perception::PoseFilterParams params = tasks::PoseFilterParamsFor(robot);
  // A robot that knows roughly where it starts (a kick-off position): consistency, not recovery
  // from a wrong prior, is what this test measures. Lost detection stays on, as in the farm.
  params.prior_sigma_xy_m = 0.15;
  params.prior_sigma_phi_rad = 0.1;
  return params;
}

// The ball's NEES at the end of a run, when the filter has seen it.
struct BallNees {
  double nees = 0.0;
  bool seen = false;
};

BallNees BallNeesOf(const perception::BallFilter& filter, const Vec2& ball) {
  if (!filter.initialised()) return {};
  const Vec2 error = ball - filter.position();
  const Eigen::Matrix2d p = filter.covariance().topLeftCorner<2, 2>();
  return {error.dot(p.ldlt().solve(error)), true};
}

struct NeesSample {
  double pose = 0.0;
  BallNees ball;  // the filter as the farm runs it: every ball detection, the pose estimate
  // Two diagnostic twins fed by the same frames, which tell where an inconsistency comes from:
  // only the real detections (the camera's false positives and clutter left out, which a robot
  // cannot do), and those seen from the true pose instead of the estimate.
  BallNees ball_real_detections;
  BallNees ball_real_detections_true_pose;
};

// Mean NEES over the runs whose filter saw the ball, and the band for that many runs.
struct BallNeesSummary {
  double mean = 0.0;
  int runs = 0;
  Band band{0.0, 0.0};
};

BallNeesSummary Summarise(const std::vector<BallNees>& samples) {
  BallNeesSummary summary;
  double sum = 0.0;
  for (const BallNees& sample : samples) {
    if (!sample.seen) continue;
    sum += sample.nees;
    ++summary.runs;
  }
  if (summary.runs == 0) return summary;
  summary.mean = sum / summary.runs;
  summary.band = NeesBand(2, summary.runs);
  return summary;
}

// One run: a random start, the humanoid walks to two waypoints while its head sweeps; the ball
// rolls from a push. NEES of the final estimates against the truth.
NeesSample RunOnce(const std::shared_ptr<const sim::WorldSpec>& spec, int run) {
  sim::WorldStart start = tasks::DrawWorldStart(spec->field, 99, run, 0);
  start.robots.resize(1);  // the humanoid alone
  RandomStream rng(DeriveSeed(99, "nees", static_cast<std::uint64_t>(run)));
  start.ball_velocity = Vec2(rng.Uniform(-0.4, 0.4), rng.Uniform(-0.4, 0.4));
  sim::World world(spec, start, DeriveSeed(99, "nees-world", static_cast<std::uint64_t>(run)));
  const sim::RobotModel& robot = spec->humanoid;
  const perception::PoseFilterParams pose_params = TestPoseParams(robot);
  // The prior is exact: the start pose is drawn from it.
  const Pose2& truth_start = start.robots[0].pose;
  const Pose2 believed_start{truth_start.x + rng.Normal(0, pose_params.prior_sigma_xy_m),
                             truth_start.y + rng.Normal(0, pose_params.prior_sigma_xy_m),
                             truth_start.phi + rng.Normal(0, pose_params.prior_sigma_phi_rad)};
  perception::PoseFilter pose_filter(spec->field, pose_params, believed_start);
  const perception::BallFilterParams ball_params = tasks::BallFilterParamsFor(*spec);
  perception::BallFilter ball_filter(ball_params);
  perception::BallFilter ball_real(ball_params), ball_real_true_pose(ball_params);
  const Vec2 waypoints[2] = {Vec2(rng.Uniform(-2, 2), rng.Uniform(-1.5, 1.5)),
                             Vec2(rng.Uniform(-2, 2), rng.Uniform(-1.5, 1.5))};
  const double period = 1.0 / robot.camera.rate_hz;
  int target = 0;
  while (world.time_s() < 15.0) {
    const Pose2 truth = world.RobotPose(sim::RobotKind::kHumanoid);
    if ((truth.position() - waypoints[target]).norm() < 0.3) target = 1 - target;
    world.SetWalk(sim::RobotKind::kHumanoid, tasks::WalkToward(robot, truth, waypoints[target]));
    // Slow pan sweep (below the blur threshold), tilted to the horizon and down to the ball.
    const double t = world.time_s();
    world.SetHeadTarget(sim::RobotKind::kHumanoid, 1.8 * std::sin(0.35 * t),
                        std::fmod(t, 6.0) < 3.0 ? 0.1 : 0.5);
    world.Advance(period);
    pose_filter.Predict(world.TakeOdometry(sim::RobotKind::kHumanoid), period);
    ball_filter.Predict(period);
    ball_real.Predict(period);
    ball_real_true_pose.Predict(period);
    const CameraFrame frame = world.Capture(sim::RobotKind::kHumanoid);
    pose_filter.Update(frame);
    const perception::PoseEstimate believed = pose_filter.Estimate();
    ball_filter.Update(frame, believed);
    const perception::PoseEstimate exact{world.RobotPose(sim::RobotKind::kHumanoid),
                                         Eigen::Matrix3d::Zero()};
    for (const Detection& detection : frame.detections) {
      if (detection.false_positive) continue;
      ball_real.Update(detection, believed);
      ball_real_true_pose.Update(detection, exact);
    }
  }
  const Pose2 truth = world.RobotPose(sim::RobotKind::kHumanoid);
  const perception::PoseEstimate estimate = pose_filter.Estimate();
  const Eigen::Vector3d error(truth.x - estimate.mean.x, truth.y - estimate.mean.y,
                              AngleDifference(truth.phi, estimate.mean.phi));
  NeesSample sample;
  sample.pose = error.dot(estimate.covariance.ldlt().solve(error));
  const Vec2 ball = world.BallPosition();
  sample.ball = BallNeesOf(ball_filter, ball);
  sample.ball_real_detections = BallNeesOf(ball_real, ball);
  sample.ball_real_detections_true_pose = BallNeesOf(ball_real_true_pose, ball);
  return sample;
}

TEST(FiltersInWorld, PoseAndBallNeesInsideTheChiSquareBand) {
  const auto spec = Spec();
  constexpr int kRuns = 150;
  double pose_sum = 0.0;
  std::vector<BallNees> balls;
  for (int run = 0; run < kRuns; ++run) {
    const NeesSample sample = RunOnce(spec, run);
    pose_sum += sample.pose;
    balls.push_back(sample.ball);
  }
  const Band pose_band = NeesBand(3, kRuns);
  const double pose_nees = pose_sum / kRuns;
  std::printf("pose NEES %.3f in [%.3f, %.3f] over %d runs\n", pose_nees, pose_band.low,
              pose_band.high, kRuns);
  EXPECT_GT(pose_nees, pose_band.low);
  EXPECT_LT(pose_nees, pose_band.high);
  const BallNeesSummary ball = Summarise(balls);
  ASSERT_GT(ball.runs, kRuns / 2);
  std::printf("ball NEES %.3f in [%.3f, %.3f] over %d runs\n", ball.mean, ball.band.low,
              ball.band.high, ball.runs);
  EXPECT_GT(ball.mean, ball.band.low);
  EXPECT_LT(ball.mean, ball.band.high);
}

// The same Monte-Carlo runs under the robot2012 profile (configs/profiles/robot2012.ini): the
// filters are tuned to its odometry noise and read each detection's sigmas, but misdetections,
// clutter and latency are outside their model. README "Sensor difficulty" reports these numbers.
TEST(FiltersInWorld, NeesUnderTheRobot2012Profile) {
  const io::Config config =
      io::LoadConfig(farm::ExperimentSchema(),
                     {std::string(HEADSTART_SOURCE_DIR) + "/configs/profiles/robot2012.ini"},
                     {"run.assets=" + std::string(HEADSTART_SOURCE_DIR) + "/assets"});
  const auto spec = farm::BuildWorldSpec(config);
  constexpr int kRuns = 60;
  double pose_sum = 0.0;
  std::vector<BallNees> balls, balls_real, balls_real_true_pose;
  for (int run = 0; run < kRuns; ++run) {
    const NeesSample sample = RunOnce(spec, run);
    pose_sum += sample.pose;
    balls.push_back(sample.ball);
    balls_real.push_back(sample.ball_real_detections);
    balls_real_true_pose.push_back(sample.ball_real_detections_true_pose);
  }
  const Band pose_band = NeesBand(3, kRuns);
  const double pose_nees = pose_sum / kRuns;
  std::printf("robot2012: pose NEES %.3f, band [%.3f, %.3f] over %d runs\n", pose_nees,
              pose_band.low, pose_band.high, kRuns);
  const BallNeesSummary ball = Summarise(balls);
  const BallNeesSummary real = Summarise(balls_real);
  const BallNeesSummary exact = Summarise(balls_real_true_pose);
  ASSERT_GT(ball.runs, 0);
  ASSERT_GT(exact.runs, kRuns / 2);
  for (const auto& [name, summary] :
       {std::pair{"ball NEES", ball}, std::pair{"ball NEES, real detections only", real},
        std::pair{"ball NEES, real detections from the true pose", exact}}) {
    std::printf("robot2012: %s %.3f, band [%.3f, %.3f] over %d runs\n", name, summary.mean,
                summary.band.low, summary.band.high, summary.runs);
  }
  // The pose filter stays consistent (its gate rejects wrong-goal posts and the grid carries a
  // lost robot); the ball filter does not (NEES ~160, README "Sensor difficulty"). Its twins say
  // why: the false positives and clutter it lets in account for most of it, and the pose error
  // that every sighting shares, which the filter ignores, for the rest. Given the true pose and
  // only real detections (blur, misses, range noise and latency kept), it is consistent.
  EXPECT_GT(pose_nees, pose_band.low);
  EXPECT_LT(pose_nees, pose_band.high);
  EXPECT_TRUE(std::isfinite(ball.mean));
  EXPECT_GT(exact.mean, exact.band.low);
  EXPECT_LT(exact.mean, exact.band.high);
}

}  // namespace
}  // namespace headstart
