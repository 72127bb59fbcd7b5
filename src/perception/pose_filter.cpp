#include "perception/pose_filter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>

#include "core/error.hpp"

namespace headstart::perception {
namespace {

VecX PoseVector(const Pose2& pose) { return Vec3(pose.x, pose.y, WrapAngle(pose.phi)); }

MatX Diagonal3(double sx, double sy, double sphi) {
  return Vec3(sx * sx, sy * sy, sphi * sphi).asDiagonal();
}

// Odometry is the motion in the body frame at the previous reading.
void MoveByOdometry(const VecX& x, const InputVector& u, double /*dt*/, VecX& next) {
  const double c = std::cos(x[2]), s = std::sin(x[2]);
  next = Vec3(x[0] + c * u[0] - s * u[1], x[1] + s * u[0] + c * u[1], x[2] + u[2]);
}

void CheckNonNegative(const char* key, double value) {
  if (std::isfinite(value) && value >= 0.0) return;
  std::ostringstream error;
  error << "pose filter parameter " << key << " must be finite and >= 0, got " << value;
  throw InputError(error.str());
}

void CheckPositive(const char* key, double value) {
  if (std::isfinite(value) && value > 0.0) return;
  std::ostringstream error;
  error << "pose filter parameter " << key << " must be finite and > 0, got " << value;
  throw InputError(error.str());
}

// The UKF's own prior, used only for the instant between a numerical failure and BecomeLost().
MatX WidePrior(const FieldSpec& field) {
  return Diagonal3(0.5 * field.length_m, 0.5 * field.width_m, kPi);
}

}  // namespace

void ValidatePoseFilterParams(const PoseFilterParams& params) {
  CheckNonNegative("translation_noise_per_m", params.translation_noise_per_m);
  CheckNonNegative("rotation_noise_per_rad", params.rotation_noise_per_rad);
  CheckNonNegative("rotation_noise_per_m", params.rotation_noise_per_m);
  CheckPositive("position_diffusion_m", params.position_diffusion_m);
  CheckPositive("heading_diffusion_rad", params.heading_diffusion_rad);
  CheckPositive("gate", params.gate);
  CheckPositive("prior_sigma_xy_m", params.prior_sigma_xy_m);
  CheckPositive("prior_sigma_phi_rad", params.prior_sigma_phi_rad);
  CheckNonNegative("association_margin", params.association_margin);
  CheckPositive("handoff_sigma_xy_m", params.handoff_sigma_xy_m);
  CheckPositive("handoff_sigma_phi_rad", params.handoff_sigma_phi_rad);
  ValidateGridLocaliserParams(params.lost_grid);
  CheckPositive("noise_floor.range_sigma_m", params.noise_floor.range_sigma_m);
  CheckPositive("noise_floor.bearing_sigma_rad", params.noise_floor.bearing_sigma_rad);
  if (params.lost_after_rejections < 0) {
    throw InputError("pose filter parameter lost_after_rejections must be >= 0 (0 = never)");
  }
  ValidateSigmaPointParams(params.sigma_points, 3);
}

PoseFilter::PoseFilter(const FieldSpec& field, PoseFilterParams params, Pose2 start)
    : field_(field),
      params_((ValidatePoseFilterParams(params), params)),
      ukf_(Vec3::Zero(), WidePrior(field), {2}, params.sigma_points) {
  for (int post = 0; post < kPostCount; ++post) {
    const Vec2 landmark = field_.PostPosition(post);
    post_models_[post] = {2, {1}, [landmark](const VecX& x, VecX& z) {
                            const double dx = landmark.x() - x[0], dy = landmark.y() - x[1];
                            z = Vec2(std::hypot(dx, dy), std::atan2(dy, dx) - x[2]);
                          }};
  }
  ukf_.SetState(PoseVector(start), Diagonal3(params_.prior_sigma_xy_m, params_.prior_sigma_xy_m,
                                             params_.prior_sigma_phi_rad));
}

Eigen::Matrix3d PoseFilter::OdometryNoise(const Odometry& odometry, double dt_s) const {
  const double distance = std::hypot(odometry.dx_m, odometry.dy_m);
  const double dt = std::max(dt_s, 0.0);
  const double sx = params_.translation_noise_per_m * std::abs(odometry.dx_m);
  const double sy = params_.translation_noise_per_m * std::abs(odometry.dy_m);
  const double sphi = params_.rotation_noise_per_rad * std::abs(odometry.dphi_rad) +
                      params_.rotation_noise_per_m * distance;
  const double diffusion_xy = params_.position_diffusion_m * params_.position_diffusion_m * dt;
  const double diffusion_phi = params_.heading_diffusion_rad * params_.heading_diffusion_rad * dt;
  return Vec3(sx * sx + diffusion_xy, sy * sy + diffusion_xy, sphi * sphi + diffusion_phi)
      .asDiagonal();
}

void PoseFilter::Predict(const Odometry& odometry, double dt_s) {
  if (!std::isfinite(odometry.dx_m) || !std::isfinite(odometry.dy_m) ||
      !std::isfinite(odometry.dphi_rad) || !std::isfinite(dt_s)) {
    ++counters_.rejected_odometry;
    return;
  }
  if (lost_) {
    grid_->Predict(odometry);
    lost_estimate_ = grid_->Estimate();
    return;
  }
  // The body-frame noise rotated into the field frame at the current heading estimate. A dt of 0
  // with no motion would add no noise at all; the diffusion term keeps Q positive definite.
  const double phi = ukf_.mean()[2];
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  rotation.topLeftCorner<2, 2>() << std::cos(phi), -std::sin(phi), std::sin(phi), std::cos(phi);
  Eigen::Matrix3d body_noise = OdometryNoise(odometry, std::max(dt_s, 1e-3));
  const Eigen::Matrix3d process_noise = rotation * body_noise * rotation.transpose();
  const int resets_before = ukf_.counters().resets;
  ukf_.Predict(MoveByOdometry, Vec3(odometry.dx_m, odometry.dy_m, odometry.dphi_rad), dt_s,
               process_noise);
  CheckNumericalReset(resets_before);
}

void PoseFilter::CheckNumericalReset(int resets_before) {
  if (ukf_.counters().resets != resets_before) BecomeLost();
}

void PoseFilter::BecomeLost() {
  if (grid_) {
    grid_->ResetUniform();
  } else {
    grid_.emplace(field_, params_.lost_grid);  // built uniform
  }
  lost_estimate_ = grid_->Estimate();
  lost_ = true;
  rejection_score_ = 0.0;
}

void PoseFilter::HandOffIfTight() {
  const Eigen::Matrix3d& cov = lost_estimate_.covariance;
  const double sxy = params_.handoff_sigma_xy_m, sphi = params_.handoff_sigma_phi_rad;
  if (cov(0, 0) > sxy * sxy || cov(1, 1) > sxy * sxy || cov(2, 2) > sphi * sphi) return;
  ukf_.SetState(PoseVector(lost_estimate_.mean), cov);
  lost_ = false;
  ++counters_.handoffs;
}

Eigen::Matrix3d PoseFilter::CovarianceAfterSighting(int post, double range_sigma_m,
                                                    double bearing_sigma_rad) const {
  const PoseEstimate now = Estimate();
  if (post < 0 || post >= kPostCount) return now.covariance;
  if (lookahead_) {
    *lookahead_ = ukf_;
  } else {
    lookahead_.emplace(ukf_);
  }
  UnscentedKalmanFilter& ukf = *lookahead_;
  if (lost_) {
    if (!IsSymmetricPositiveDefinite(now.covariance)) return now.covariance;
    ukf.SetState(PoseVector(now.mean), now.covariance);
  }
  Detection predicted;
  predicted.object = static_cast<ObjectId>(post);
  predicted.range_sigma_m = range_sigma_m;
  predicted.bearing_sigma_rad = bearing_sigma_rad;
  const MeasurementModel& model = PostModel(post);
  VecX z(2);
  model.h(ukf.mean(), z);
  if (ukf.Update(model, z, RangeBearingNoise(predicted, params_.noise_floor)) !=
      UpdateStatus::kAccepted) {
    return now.covariance;
  }
  return ukf.covariance();
}

SightingResult PoseFilter::Update(const Detection& detection) {
  const std::vector<int> candidates = PostCandidates(detection);
  if (candidates.empty()) {
    ++counters_.ignored_detections;
    return {};
  }
  if (lost_) {
    const UpdateStatus status = grid_->Update(detection);
    lost_estimate_ = grid_->Estimate();
    HandOffIfTight();
    return {status, -1};
  }
  const Vec2 z(detection.range_m, detection.bearing_rad);
  const MatX noise = RangeBearingNoise(detection, params_.noise_floor);

  // Association: the candidate post with the smaller Mahalanobis distance; the gate decides after.
  std::optional<Innovation> best;
  int best_post = -1;
  double runner_up = std::numeric_limits<double>::infinity();
  for (const int post : candidates) {
    std::optional<Innovation> innovation = ukf_.Innovate(PostModel(post), z, noise);
    if (!innovation) continue;
    if (!best || innovation->mahalanobis_sq < best->mahalanobis_sq) {
      if (best) runner_up = best->mahalanobis_sq;
      best = std::move(innovation);
      best_post = post;
    } else {
      runner_up = std::min(runner_up, innovation->mahalanobis_sq);
    }
  }
  if (!best) {
    // Reuse the UKF's own accounting of a rejected non-finite measurement.
    ukf_.Update(PostModel(candidates.front()), z, noise, params_.gate);
    return {UpdateStatus::kRejectedNonFinite, -1};
  }
  // Both posts fit: taking either risks locking onto a wrong pose that explains itself.
  if (runner_up <= params_.gate && runner_up - best->mahalanobis_sq < params_.association_margin) {
    ++counters_.ambiguous;
    return {UpdateStatus::kRejectedGate, -1, true};
  }
  const int resets_before = ukf_.counters().resets;
  const UpdateStatus status = ukf_.Update(*best, params_.gate);
  CheckNumericalReset(resets_before);
  if (status == UpdateStatus::kRejectedGate) {
    rejection_score_ += 1.0;
    if (params_.lost_after_rejections > 0 && rejection_score_ >= params_.lost_after_rejections) {
      ResetWide();
      ++counters_.lost_resets;
    }
    return {status, -1};
  }
  if (status == UpdateStatus::kAccepted) rejection_score_ = std::max(0.0, rejection_score_ - 0.5);
  return {status, status == UpdateStatus::kAccepted ? best_post : -1};
}

void PoseFilter::Update(const CameraFrame& frame) {
  for (const Detection& detection : frame.detections) Update(detection);
}

void PoseFilter::ResetWide() { BecomeLost(); }

void PoseFilter::Reset(const Pose2& pose, const Eigen::Matrix3d& covariance) {
  ukf_.SetState(PoseVector(pose), covariance);
  rejection_score_ = 0.0;
  lost_ = false;
}

PoseEstimate PoseFilter::Estimate() const {
  if (lost_) return lost_estimate_;
  const VecX& m = ukf_.mean();
  return {Pose2{m[0], m[1], m[2]}, ukf_.covariance()};
}

Pose2 PoseFilter::pose() const { return Estimate().mean; }

Eigen::Matrix3d PoseFilter::covariance() const { return Estimate().covariance; }

PoseVariances PoseFilter::Variances() const { return VariancesOf(Estimate()); }

double PoseFilter::Uncertainty(const UncertaintyWeights& weights) const {
  return RobotUncertainty(weights, Variances());
}

PoseFilterCounters PoseFilter::counters() const {
  PoseFilterCounters counters = counters_;
  counters.ukf = ukf_.counters();
  return counters;
}

void PoseFilter::ClearCounters() {
  counters_ = {};
  ukf_.ClearCounters();
}

}  // namespace headstart::perception
