#include "perception/ball_filter.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.hpp"

namespace headstart::perception {
namespace {

using Vec4 = Eigen::Vector4d;
using Mat4 = Eigen::Matrix4d;

// The Jacobian of (range, bearing) blows up as the ball nears the robot; below this range the
// bearing is meaningless anyway.
constexpr double kMinRange = 0.05;

void CheckNonNegative(const char* key, double value) {
  if (std::isfinite(value) && value >= 0.0) return;
  std::ostringstream error;
  error << "ball filter parameter " << key << " must be finite and >= 0, got " << value;
  throw InputError(error.str());
}

void CheckPositive(const char* key, double value) {
  if (std::isfinite(value) && value > 0.0) return;
  std::ostringstream error;
  error << "ball filter parameter " << key << " must be finite and > 0, got " << value;
  throw InputError(error.str());
}

MatX UnseenPrior(const BallFilterParams& params) {
  const double sp = params.unseen_position_sigma_m, sv = params.initial_velocity_sigma_mps;
  return Vec4(sp * sp, sp * sp, sv * sv, sv * sv).asDiagonal();
}

}  // namespace

void ValidateBallFilterParams(const BallFilterParams& params) {
  CheckNonNegative("rolling_deceleration_mps2", params.rolling_deceleration_mps2);
  CheckPositive("acceleration_noise", params.acceleration_noise);
  CheckPositive("initial_velocity_sigma_mps", params.initial_velocity_sigma_mps);
  CheckPositive("unseen_position_sigma_m", params.unseen_position_sigma_m);
  CheckPositive("gate", params.gate);
  CheckPositive("noise_floor.range_sigma_m", params.noise_floor.range_sigma_m);
  CheckPositive("noise_floor.bearing_sigma_rad", params.noise_floor.bearing_sigma_rad);
  if (params.reinitialise_after_rejections < 0) {
    throw InputError(
        "ball filter parameter reinitialise_after_rejections must be >= 0 (0 = never)");
  }
  ValidateSigmaPointParams(params.sigma_points, 4);
}

BallFilter::BallFilter(BallFilterParams params)
    : params_((ValidateBallFilterParams(params), params)),
      ukf_(Vec4::Zero(), UnseenPrior(params), {}, params.sigma_points) {}

Vec4 BallFilter::Roll(const Vec4& state, double dt_s) const {
  Vec4 next = state;
  const Vec2 v = state.tail<2>();
  const double speed = v.norm();
  const double a = params_.rolling_deceleration_mps2;
  if (speed <= 0.0 || a <= 0.0) {
    next.head<2>() += v * dt_s;
    return next;
  }
  const Vec2 direction = v / speed;
  const double t_stop = speed / a;
  if (dt_s < t_stop) {
    next.head<2>() += v * dt_s - 0.5 * a * dt_s * dt_s * direction;
    next.tail<2>() = direction * (speed - a * dt_s);
  } else {
    // Friction stops the ball; it does not roll back.
    next.head<2>() += direction * (0.5 * speed * speed / a);
    next.tail<2>().setZero();
  }
  return next;
}

Mat4 BallFilter::ProcessNoise(double dt_s) const {
  const double q = params_.acceleration_noise * params_.acceleration_noise;
  const double dt = std::max(dt_s, 1e-4);  // keeps Q positive definite for dt = 0
  const double p = q * dt * dt * dt / 3.0, c = q * dt * dt / 2.0, v = q * dt;
  Mat4 noise = Mat4::Zero();
  noise(0, 0) = noise(1, 1) = p;
  noise(2, 2) = noise(3, 3) = v;
  noise(0, 2) = noise(2, 0) = noise(1, 3) = noise(3, 1) = c;
  return noise;
}

void BallFilter::Predict(double dt_s) {
  if (!std::isfinite(dt_s) || dt_s < 0.0) {
    ++counters_.rejected_inputs;
    return;
  }
  const int resets = ukf_.counters().resets;
  ukf_.Predict([this](const VecX& x, const InputVector& /*u*/, double dt,
                      VecX& next) { next = Roll(Vec4(x), dt); },
               VecX(), dt_s, ProcessNoise(dt_s));
  if (ukf_.counters().resets != resets) initialised_ = false;
}

void BallFilter::InitialState(const Detection& detection, const Eigen::Matrix2d& noise,
                              const PoseEstimate& robot, Vec4& mean, Mat4& covariance) const {
  const double theta = robot.mean.phi + detection.bearing_rad;
  const double r = detection.range_m;
  const Vec2 direction(std::cos(theta), std::sin(theta));
  const Vec2 normal(-std::sin(theta), std::cos(theta));
  mean = Vec4::Zero();
  mean.head<2>() = robot.mean.position() + r * direction;
  // Ball position = robot position + r (cos, sin)(phi + bearing): linearised in z and in the pose.
  Eigen::Matrix2d j_z;
  j_z << direction, r * normal;
  Eigen::Matrix<double, 2, 3> j_pose;
  j_pose << Eigen::Matrix2d::Identity(), r * normal;
  covariance = Mat4::Zero();
  covariance.topLeftCorner<2, 2>() =
      j_z * noise * j_z.transpose() + j_pose * robot.covariance * j_pose.transpose();
  const double sv = params_.initial_velocity_sigma_mps;
  covariance(2, 2) = covariance(3, 3) = sv * sv;
}

void BallFilter::InitialiseFrom(const Detection& detection, const Eigen::Matrix2d& noise,
                                const PoseEstimate& robot) {
  Vec4 mean;
  Mat4 covariance;
  InitialState(detection, noise, robot, mean, covariance);
  ukf_.SetState(mean, covariance);
  initialised_ = true;
  consecutive_rejections_ = 0;
  ++counters_.reinitialisations;
}

MeasurementModel BallFilter::SightingModel(const Pose2& p) {
  return {2, {1}, [p](const VecX& x, VecX& z) {
            const double dx = x[0] - p.x, dy = x[1] - p.y;
            z = Vec2(std::hypot(dx, dy), std::atan2(dy, dx) - p.phi);
          }};
}

Eigen::Matrix2d BallFilter::InflatedNoise(const Eigen::Matrix2d& noise,
                                          const PoseEstimate& robot) const {
  // Pose covariance mapped into (range, bearing) at the predicted ball position.
  const Vec2 d = ukf_.mean().head<2>() - robot.mean.position();
  const double r = std::max(d.norm(), kMinRange);
  Eigen::Matrix<double, 2, 3> j_pose;
  j_pose << -d.x() / r, -d.y() / r, 0.0, d.y() / (r * r), -d.x() / (r * r), -1.0;
  return noise + j_pose * robot.covariance * j_pose.transpose();
}

Mat4 BallFilter::CovarianceAfterSighting(const PoseEstimate& robot, double range_sigma_m,
                                         double bearing_sigma_rad) const {
  const Mat4 now = ukf_.covariance();
  const RangeBearing predicted_z = ToRangeBearing(robot.mean, position());
  Detection predicted;
  predicted.object = ObjectId::kBall;
  predicted.range_m = predicted_z.range;
  predicted.bearing_rad = predicted_z.bearing;
  predicted.range_sigma_m = range_sigma_m;
  predicted.bearing_sigma_rad = bearing_sigma_rad;
  const Eigen::Matrix2d noise = RangeBearingNoise(predicted, params_.noise_floor);
  if (!noise.allFinite() || !robot.covariance.allFinite() || !std::isfinite(predicted_z.range) ||
      !std::isfinite(predicted_z.bearing)) {
    return now;
  }
  if (!initialised_) {
    Vec4 mean;
    Mat4 covariance;
    InitialState(predicted, noise, robot, mean, covariance);
    return covariance;
  }
  if (lookahead_) {
    *lookahead_ = ukf_;
  } else {
    lookahead_.emplace(ukf_);
  }
  UnscentedKalmanFilter& ukf = *lookahead_;
  const MeasurementModel model = SightingModel(robot.mean);
  VecX z(2);
  model.h(ukf.mean(), z);
  if (ukf.Update(model, z, MatX(InflatedNoise(noise, robot))) != UpdateStatus::kAccepted)
    return now;
  return ukf.covariance();
}

UpdateStatus BallFilter::Update(const Detection& detection, const PoseEstimate& robot) {
  if (detection.object != ObjectId::kBall) {
    ++counters_.ignored_detections;
    return UpdateStatus::kIgnored;
  }
  const Eigen::Matrix2d noise = RangeBearingNoise(detection, params_.noise_floor);
  const Vec2 z(detection.range_m, detection.bearing_rad);
  const bool pose_finite = std::isfinite(robot.mean.x) && std::isfinite(robot.mean.y) &&
                           std::isfinite(robot.mean.phi) && robot.covariance.allFinite();
  if (!pose_finite) {
    ++counters_.rejected_inputs;
    return UpdateStatus::kRejectedNonFinite;
  }
  const MeasurementModel model = SightingModel(robot.mean);
  if (!z.allFinite() || !noise.allFinite()) {
    return ukf_.Update(model, z, MatX(noise));  // rejected and counted, state untouched
  }
  if (!initialised_) {
    InitialiseFrom(detection, noise, robot);
    return UpdateStatus::kAccepted;
  }
  const MatX inflated = InflatedNoise(noise, robot);

  const UpdateStatus status = ukf_.Update(model, z, inflated, params_.gate);
  if (status == UpdateStatus::kRejectedGate) {
    ++consecutive_rejections_;
    if (params_.reinitialise_after_rejections > 0 &&
        consecutive_rejections_ >= params_.reinitialise_after_rejections) {
      InitialiseFrom(detection, noise, robot);
    }
  } else if (status == UpdateStatus::kAccepted) {
    consecutive_rejections_ = 0;
  } else if (status == UpdateStatus::kReset) {
    initialised_ = false;
  }
  return status;
}

void BallFilter::Update(const CameraFrame& frame, const PoseEstimate& robot) {
  for (const Detection& detection : frame.detections) Update(detection, robot);
}

void BallFilter::Reset() {
  ukf_.ResetToPrior();
  initialised_ = false;
  consecutive_rejections_ = 0;
}

void BallFilter::Reset(const Vec4& mean, const Mat4& covariance) {
  ukf_.SetState(mean, covariance);
  initialised_ = true;
  consecutive_rejections_ = 0;
}

Vec2 BallFilter::position() const { return ukf_.mean().head<2>(); }
Vec2 BallFilter::velocity() const { return ukf_.mean().tail<2>(); }
Vec4 BallFilter::mean() const { return ukf_.mean(); }
Mat4 BallFilter::covariance() const { return ukf_.covariance(); }

BallVariances BallFilter::Variances() const {
  const MatX& p = ukf_.covariance();
  return {p(0, 0), p(1, 1)};
}

double BallFilter::Uncertainty(const UncertaintyWeights& weights) const {
  return BallUncertainty(weights, Variances());
}

BallFilterCounters BallFilter::counters() const {
  BallFilterCounters counters = counters_;
  counters.ukf = ukf_.counters();
  return counters;
}

void BallFilter::ClearCounters() {
  counters_ = {};
  ukf_.ClearCounters();
}

}  // namespace headstart::perception
