#pragma once
// Generic unscented Kalman filter on dynamic-size Eigen vectors: Van der Merwe scaled sigma points,
// additive process and measurement noise, angle-aware means and residuals. The process model
// f(x, u, dt) and measurement model h(x) are plain callables kept apart from the filter (as
// mherb/kalman keeps SystemModel apart), so one filter class serves the pose, the ball and tests.

#include <Eigen/Cholesky>
#include <functional>
#include <limits>
#include <optional>
#include <vector>

#include "core/geometry.hpp"

namespace headstart::perception {

/// Van der Merwe scaled sigma points. The defaults (alpha 1, beta 2, kappa 0) give a zero centre
/// mean weight and non-negative covariance weights, which keeps small (3-4 dof) filters robust;
/// beta 2 is optimal for Gaussian priors (Wan & van der Merwe 2000).
struct SigmaPointParams {
  double alpha = 1.0;  // spread of the points around the mean, (0, 1]
  double beta = 2.0;   // prior knowledge of the distribution's kurtosis, >= 0
  double kappa = 0.0;  // secondary scaling, n + kappa > 0
};

/// Throws InputError naming the parameter when alpha is not in (0, 1], beta < 0 or n + kappa <= 0.
void ValidateSigmaPointParams(const SigmaPointParams& params, int state_dim);

/// Input of a process model: any contiguous vector (a Vec3, a VecX), without a copy.
using InputVector = Eigen::Ref<const VecX>;

/// next = f(x, u, dt), written into next (of the state's size already, so that assigning a
/// fixed-size result allocates nothing: a filter predicts every camera frame). Angle components of
/// the result need not be wrapped.
using ProcessFunction =
    std::function<void(const VecX& x, const InputVector& u, double dt, VecX& next)>;

/// z = h(x), written into z (of the measurement's size already), with the list of z components
/// that are angles (residuals and means wrap them).
struct MeasurementModel {
  int dimension = 0;
  std::vector<int> angle_components;
  std::function<void(const VecX& x, VecX& z)> h;
};

/// What a measurement would do to the current state: residual z - h(x) (angles wrapped), its
/// covariance S, the state-measurement cross covariance and the squared Mahalanobis distance.
struct Innovation {
  VecX residual;
  MatX covariance;
  MatX cross_covariance;
  double mahalanobis_sq = 0.0;
};

enum class UpdateStatus {
  kAccepted,
  kRejectedNonFinite,  // measurement or its noise held NaN/inf, or S was not positive definite
  kRejectedGate,       // Mahalanobis distance beyond the gate
  kReset,              // the result was not finite or not SPD: the filter went back to its prior
  kIgnored,            // not a measurement this filter uses (e.g. the ball for the pose filter)
};

/// Counts of what the filter did, for the farm's per-episode statistics.
struct FilterCounters {
  int predictions = 0;
  int accepted = 0;
  int rejected_non_finite = 0;
  int rejected_gate = 0;
  int resets = 0;  // automatic returns to the prior after a NaN/inf or an indefinite covariance
};

inline constexpr double kNoGate = std::numeric_limits<double>::infinity();

/// Squared Mahalanobis distance thresholds (chi-square quantiles) for gating.
inline constexpr double kChiSquare2Dof99 = 9.2103;
inline constexpr double kChiSquare2Dof999 = 13.8155;

class UnscentedKalmanFilter {
 public:
  /// Starts at the prior. Throws InputError when sizes disagree, an angle index is out of range,
  /// the prior is not finite or not SPD, or the sigma-point parameters are invalid.
  UnscentedKalmanFilter(VecX prior_mean, MatX prior_covariance, std::vector<int> angle_components,
                        SigmaPointParams params = {});

  /// Propagates the sigma points through f and adds process_noise. A NaN/inf in u, dt or the noise,
  /// or a result that is not finite or SPD, resets the filter to its prior (counted).
  void Predict(const ProcessFunction& f, const InputVector& u, double dt,
               const Eigen::Ref<const MatX>& process_noise);

  /// The innovation of measurement z with noise covariance r against the current state, or nullopt
  /// when z or r is not finite, h gives NaN, or S is not positive definite.
  std::optional<Innovation> Innovate(const MeasurementModel& model, const VecX& z,
                                     const MatX& r) const;

  /// Innovate, gate (reject when the squared Mahalanobis distance exceeds gate) and correct.
  UpdateStatus Update(const MeasurementModel& model, const VecX& z, const MatX& r,
                      double gate = kNoGate);
  /// Corrects with an innovation computed by Innovate from the current state (for data
  /// association).
  UpdateStatus Update(const Innovation& innovation, double gate = kNoGate);

  /// Sets the state; throws InputError when it is not finite, not SPD or of the wrong size.
  void SetState(const VecX& mean, const MatX& covariance);
  /// Sets the prior the filter returns to after a failure (same checks as SetState).
  void SetPrior(const VecX& mean, const MatX& covariance);
  /// Goes back to the prior (not counted as a failure).
  void ResetToPrior();

  const VecX& mean() const { return mean_; }
  const MatX& covariance() const { return covariance_; }
  const VecX& prior_mean() const { return prior_mean_; }
  const MatX& prior_covariance() const { return prior_covariance_; }
  int state_dim() const { return static_cast<int>(mean_.size()); }
  const FilterCounters& counters() const { return counters_; }
  void ClearCounters() { counters_ = {}; }

 private:
  // Columns of work_.points are the 2n+1 sigma points of (mean_, covariance_); false when the
  // Cholesky fails.
  bool SigmaPoints() const;
  // Weighted mean of columns into mean, circular for the listed angle components.
  void WeightedMean(const MatX& points, const std::vector<int>& angles, VecX& mean) const;
  // Checks finiteness and SPD after a step; resets to the prior (counted) when either fails.
  bool KeepHealthy();
  void CheckState(const VecX& mean, const MatX& covariance, const char* what) const;

  VecX mean_;
  MatX covariance_;
  VecX prior_mean_;
  MatX prior_covariance_;
  std::vector<int> angles_;
  double lambda_ = 0.0;
  VecX weights_mean_;
  VecX weights_cov_;
  FilterCounters counters_;

  // Working space of Predict and Innovate, kept between calls so that the sigma points, their
  // images, means, differences and Cholesky factors need no allocation once sized (a filter
  // predicts every camera frame). It holds no state: a copy of the filter starts with an empty
  // one. Mutable because Innovate is const, so one filter must not be innovated from two threads
  // at once (each episode owns its filters).
  struct Workspace {
    Workspace() = default;
    Workspace(const Workspace& /*other*/) {}
    Workspace& operator=(const Workspace& /*other*/) { return *this; }
    Eigen::LLT<MatX> llt_state, llt_measurement;
    MatX root, points, propagated, predicted;  // predicted: measurements of the sigma points
    VecX x, image, mean, measurement_mean, difference, measurement_difference;  // image: f or h
  };
  mutable Workspace work_;
};

/// a - b with the listed components wrapped into [-pi, pi).
VecX AngleAwareDifference(const VecX& a, const VecX& b, const std::vector<int>& angles);

/// True when m is symmetric (to rounding) and its Cholesky factorisation succeeds.
bool IsSymmetricPositiveDefinite(const MatX& m);

}  // namespace headstart::perception
