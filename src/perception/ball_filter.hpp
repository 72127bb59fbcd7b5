#pragma once
// Ball filter (x, y, vx, vy) in the field frame on the generic UKF: constant velocity slowed by
// rolling friction, corrected by robot-relative range/bearing sightings mapped through the robot's
// pose estimate.
//
// Pose uncertainty: each sighting uses the pose mean, and its noise is inflated by J P_pose J^T
// with J the Jacobian of (range, bearing) with respect to the pose at the predicted ball position.
// We chose the Jacobian over a second unscented transform because it is exact for the pose's
// translation part, costs nothing, and the heading enters the bearing linearly. The correlation
// between successive sightings through a shared pose error is ignored (the filters are separate);
// under the robot2012 profile's poorer pose estimates that alone makes the filter overconfident
// (README "Sensor difficulty", measured in tests/tasks/filters_in_world_test.cpp).

#include <Eigen/Core>
#include <optional>

#include "core/observation.hpp"
#include "perception/estimate.hpp"
#include "perception/landmarks.hpp"
#include "perception/localisation_reward.hpp"
#include "perception/ukf.hpp"

namespace headstart::perception {

/// Motion and noise model. The deceleration is typical of a size-1 ball on KidSize carpet (a ball
/// kicked at 1 m/s rolls about 1-2 m); the acceleration noise is a white-noise acceleration density
/// covering bumps and the friction model's error (Bar-Shalom, Estimation with Applications, 6.2).
struct BallFilterParams {
  double rolling_deceleration_mps2 = 0.4;  // slows the ball toward zero, never reverses it
  double acceleration_noise = 0.3;         // m/s^2 per sqrt(Hz): Q = q^2 [dt^3/3 dt^2/2; dt^2/2 dt]
  double initial_velocity_sigma_mps = 0.5;  // velocity sigma when a sighting (re)initialises
  double unseen_position_sigma_m = 3.0;     // prior before the first sighting
  double gate = kChiSquare2Dof999;          // squared Mahalanobis distance, 2 dof
  int reinitialise_after_rejections = 3;  // gated sightings in a row: the ball was moved; 0 = never
  DetectionNoiseFloor noise_floor;
  SigmaPointParams sigma_points;
};

/// Throws InputError naming the parameter when a value is negative or not finite.
void ValidateBallFilterParams(const BallFilterParams& params);

struct BallFilterCounters {
  FilterCounters ukf;
  int ignored_detections = 0;  // detections that are not the ball
  int rejected_inputs = 0;     // non-finite dt or robot pose
  int reinitialisations = 0;   // from a sighting: the first one, or after repeated gating
};

class BallFilter {
 public:
  /// Starts unseen: centre of the field, wide position prior, ball at rest. Throws on bad params.
  explicit BallFilter(BallFilterParams params = {});

  /// Advances dt_s seconds; the variance grows while the ball is not seen. A non-finite or negative
  /// dt is skipped and counted.
  void Predict(double dt_s);

  /// Corrects with a ball detection seen from robot; other objects are ignored. The first sighting
  /// (and one after repeated gating) initialises the state from the sighting itself.
  UpdateStatus Update(const Detection& detection, const PoseEstimate& robot);
  void Update(const CameraFrame& frame, const PoseEstimate& robot);

  /// Back to unseen.
  void Reset();
  /// Known ball state (e.g. placed at an episode start); throws InputError when not SPD.
  void Reset(const Eigen::Vector4d& mean, const Eigen::Matrix4d& covariance);

  Vec2 position() const;
  Vec2 velocity() const;
  Eigen::Vector4d mean() const;
  Eigen::Matrix4d covariance() const;
  BallVariances Variances() const;
  /// c_b(s_bx^2 + s_by^2).
  double Uncertainty(const UncertaintyWeights& weights) const;
  /// False until the first sighting after construction or Reset().
  bool initialised() const { return initialised_; }

  /// For planning where to look (the filter is unchanged): the covariance a ball sighting from
  /// `robot` with these sigmas would leave, placed where the estimate predicts it: the UKF update's
  /// covariance, or the initialising covariance when the ball is not known yet. Returns the
  /// current covariance when the update cannot be formed.
  Eigen::Matrix4d CovarianceAfterSighting(const PoseEstimate& robot, double range_sigma_m,
                                          double bearing_sigma_rad) const;

  /// The process noise covariance the filter adds over dt_s.
  Eigen::Matrix4d ProcessNoise(double dt_s) const;
  /// The deterministic rolling motion over dt_s (what f does to one state).
  Eigen::Vector4d Roll(const Eigen::Vector4d& state, double dt_s) const;

  BallFilterCounters counters() const;
  void ClearCounters();
  const BallFilterParams& params() const { return params_; }

 private:
  void InitialiseFrom(const Detection& detection, const Eigen::Matrix2d& noise,
                      const PoseEstimate& robot);
  // The state a sighting initialises: position from the sighting, its covariance from the
  // sighting noise and the pose covariance, velocity at rest with the initial sigma.
  void InitialState(const Detection& detection, const Eigen::Matrix2d& noise,
                    const PoseEstimate& robot, Eigen::Vector4d& mean,
                    Eigen::Matrix4d& covariance) const;
  // The sighting's noise inflated by the pose covariance at the predicted ball position.
  Eigen::Matrix2d InflatedNoise(const Eigen::Matrix2d& noise, const PoseEstimate& robot) const;
  static MeasurementModel SightingModel(const Pose2& robot);

  BallFilterParams params_;
  UnscentedKalmanFilter ukf_;
  // The copy of ukf_ that CovarianceAfterSighting updates, kept between calls so that assigning
  // ukf_ to it reuses its matrices and working space (an infogain decision asks for five). It
  // holds nothing between calls; mutable as the UKF's own working space is, so a filter must not
  // be asked from two threads at once.
  mutable std::optional<UnscentedKalmanFilter> lookahead_;
  BallFilterCounters counters_;
  bool initialised_ = false;
  int consecutive_rejections_ = 0;
};

}  // namespace headstart::perception
