#pragma once
// Robot pose filter (x, y, phi) on the generic UKF: walk odometry predicts, range/bearing sightings
// of goal posts correct, with data association for posts whose side is unknown. Detections of the
// ball and of robots are ignored.
//
// A kidnapped robot's belief is multimodal, which no Gaussian can hold (from a heading prior of
// sigma = pi the UKF diverges). So after a wide reset the filter is "lost": a coarse grid localiser
// carries the belief until its estimate is unimodal and tight, then seeds the UKF with its mean and
// covariance. A UKF that gates sighting after sighting, or fails numerically, becomes lost too.

#include <Eigen/Core>
#include <array>
#include <optional>

#include "core/field.hpp"
#include "core/observation.hpp"
#include "perception/estimate.hpp"
#include "perception/grid_localiser.hpp"
#include "perception/landmarks.hpp"
#include "perception/localisation_reward.hpp"
#include "perception/ukf.hpp"

namespace headstart::perception {

/// Noise model and priors. Odometry noise per prediction, body frame: sigma_x = k_t |dx|,
/// sigma_y = k_t |dy|, sigma_phi = k_r |dphi| + k_rt |d|, plus a constant diffusion per
/// sqrt(second) (sway, slips). The defaults are typical of humanoid walk odometry (10 % of the
/// motion, as in the motion models of Thrun, Burgard & Fox, Probabilistic Robotics, ch. 5), not
/// fitted to our sim.
struct PoseFilterParams {
  double translation_noise_per_m = 0.10;  // k_t, m of error per m walked, per axis
  double rotation_noise_per_rad = 0.10;   // k_r, rad of error per rad turned
  double rotation_noise_per_m = 0.05;     // k_rt, rad of heading drift per m walked
  double position_diffusion_m = 0.005;    // m per sqrt(s), also when standing
  double heading_diffusion_rad = 0.005;   // rad per sqrt(s)
  double gate = kChiSquare2Dof999;        // squared Mahalanobis distance, 2 dof
  // Lost when a leaky count (+1 per gated sighting, -0.5 per accepted one) reaches this: a run of
  // rejections, or a rejection rate above 1/3 (a filter locked onto a wrong pose). 0 = never.
  int lost_after_rejections = 10;
  // A side-unknown post is associated only if the other post's squared Mahalanobis distance exceeds
  // the best one's by this margin (4: likelihood ratio e^2 ~ 7); otherwise it is ambiguous and
  // rejected. 0 takes the nearer post whenever it passes the gate.
  double association_margin = 4.0;
  double prior_sigma_xy_m = 0.5;  // initial prior around the start pose
  double prior_sigma_phi_rad = 0.3;
  GridLocaliserParams lost_grid;     // the grid that carries a lost robot's belief
  double handoff_sigma_xy_m = 0.25;  // grid estimate tight enough to hand to the UKF
  double handoff_sigma_phi_rad = 0.25;
  DetectionNoiseFloor noise_floor;
  SigmaPointParams sigma_points;
};

/// Throws InputError naming the parameter when a noise, sigma or gate is negative or not finite.
void ValidatePoseFilterParams(const PoseFilterParams& params);

struct PoseFilterCounters {
  FilterCounters ukf;          // accepted, gated, non-finite sightings and automatic resets
  int ignored_detections = 0;  // ball and robot detections
  int rejected_odometry = 0;   // non-finite odometry readings skipped
  int lost_resets = 0;         // automatic wide resets after lost_after_rejections gated sightings
  int handoffs = 0;            // grid estimates handed to the UKF after a wide reset
  int ambiguous = 0;           // side-unknown posts that fitted both posts of their goal
};

/// Outcome of one sighting; post is the index (0..3) it was associated with, -1 if none (an
/// ambiguous association is reported as kRejectedGate with ambiguous set).
struct SightingResult {
  UpdateStatus status = UpdateStatus::kIgnored;
  int post = -1;
  bool ambiguous = false;
};

class PoseFilter {
 public:
  /// Starts at start with the params' prior sigmas; throws InputError on invalid params.
  explicit PoseFilter(const FieldSpec& field, PoseFilterParams params = {}, Pose2 start = {});

  /// Applies odometry (body-frame motion since the last reading) over dt_s seconds. Non-finite
  /// odometry is skipped and counted; the state is untouched.
  void Predict(const Odometry& odometry, double dt_s);

  /// Corrects with one detection; posts with an unknown side go to the post of their goal with the
  /// smaller Mahalanobis distance. Non-post detections are ignored.
  SightingResult Update(const Detection& detection);
  void Update(const CameraFrame& frame);

  /// Kidnapped robot: unknown pose, a uniform belief (mean at the field centre, wide covariance).
  void ResetWide();
  /// True between a wide reset and the hand-off of the grid's estimate to the UKF.
  bool lost() const { return lost_; }
  /// Known pose: throws InputError when the covariance is not SPD.
  void Reset(const Pose2& pose, const Eigen::Matrix3d& covariance);

  PoseEstimate Estimate() const;
  Pose2 pose() const;
  Eigen::Matrix3d covariance() const;
  PoseVariances Variances() const;
  /// c_r(s_x^2 + s_y^2) + c_phi s_phi^2.
  double Uncertainty(const UncertaintyWeights& weights) const;
  /// The body-frame odometry noise covariance (dx, dy, dphi) the filter assumes for one reading.
  Eigen::Matrix3d OdometryNoise(const Odometry& odometry, double dt_s) const;

  /// For planning where to look (the filter is unchanged): the covariance the UKF update would
  /// leave after a sighting of `post` (0..3) with these sigmas, placed where the estimate predicts
  /// it (the residual does not enter a Kalman covariance). While lost, the grid's Gaussian stands
  /// in for the belief. Returns the current covariance when the update cannot be formed.
  Eigen::Matrix3d CovarianceAfterSighting(int post, double range_sigma_m,
                                          double bearing_sigma_rad) const;

  PoseFilterCounters counters() const;
  void ClearCounters();
  const PoseFilterParams& params() const { return params_; }

 private:
  const MeasurementModel& PostModel(int post) const { return post_models_[post]; }
  void BecomeLost();
  void CheckNumericalReset(int resets_before);
  void HandOffIfTight();

  FieldSpec field_;
  PoseFilterParams params_;
  // Range and bearing of each post from a pose: built once, as the posts never move.
  std::array<MeasurementModel, kPostCount> post_models_;
  UnscentedKalmanFilter ukf_;
  // The copy of ukf_ that CovarianceAfterSighting updates, kept between calls so that assigning
  // ukf_ to it reuses its matrices and working space (an infogain decision asks for five). It
  // holds nothing between calls; mutable as the UKF's own working space is, so a filter must not
  // be asked from two threads at once.
  mutable std::optional<UnscentedKalmanFilter> lookahead_;
  PoseFilterCounters counters_;
  double rejection_score_ = 0.0;
  bool lost_ = false;
  std::optional<GridLocaliser> grid_;  // built on the first wide reset
  PoseEstimate lost_estimate_;         // the grid's estimate while lost
};

}  // namespace headstart::perception
