#include "perception/ukf.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include "core/error.hpp"

namespace headstart::perception {
namespace {

bool AllFinite(const MatX& m) { return m.allFinite(); }

// (m + m^T) / 2 in place, without a temporary; the diagonal stays exactly as it is.
void Symmetrise(MatX& m) {
  for (Eigen::Index j = 0; j < m.cols(); ++j) {
    for (Eigen::Index i = j + 1; i < m.rows(); ++i) m(i, j) = m(j, i) = 0.5 * (m(i, j) + m(j, i));
  }
}

// d = a - b with the listed components wrapped, into d's storage.
template <typename A, typename B>
void DifferenceInto(const A& a, const B& b, const std::vector<int>& angles, VecX& d) {
  d = a - b;
  for (const int i : angles) d[i] = WrapAngle(d[i]);
}

// m += w a b^T, with the products Eigen's outer product forms, b_j (w a_i), but without the
// temporaries its dynamic-size path allocates: the filters' matrices are a few rows.
template <typename A, typename B>
void AddWeightedOuter(MatX& m, double w, const A& a, const B& b) {
  for (Eigen::Index j = 0; j < m.cols(); ++j) {
    const double bj = b[j];
    double* column = m.col(j).data();
    for (Eigen::Index i = 0; i < m.rows(); ++i) column[i] += bj * (w * a[i]);
  }
}

}  // namespace

void ValidateSigmaPointParams(const SigmaPointParams& params, int state_dim) {
  std::ostringstream error;
  if (!(params.alpha > 0.0 && params.alpha <= 1.0)) {
    error << "ukf.alpha must be in (0, 1], got " << params.alpha;
  } else if (!(params.beta >= 0.0 && std::isfinite(params.beta))) {
    error << "ukf.beta must be finite and >= 0, got " << params.beta;
  } else if (!(state_dim + params.kappa > 0.0 && std::isfinite(params.kappa))) {
    error << "ukf.kappa must be finite with n + kappa > 0 (n = " << state_dim << "), got "
          << params.kappa;
  } else {
    return;
  }
  throw InputError(error.str());
}

VecX AngleAwareDifference(const VecX& a, const VecX& b, const std::vector<int>& angles) {
  VecX d;
  DifferenceInto(a, b, angles, d);
  return d;
}

bool IsSymmetricPositiveDefinite(const MatX& m) {
  if (m.rows() != m.cols() || !AllFinite(m)) return false;
  const double scale = m.cwiseAbs().maxCoeff();
  if ((m - m.transpose()).cwiseAbs().maxCoeff() > 1e-9 * (1.0 + scale)) return false;
  Eigen::LLT<MatX> llt(m);
  return llt.info() == Eigen::Success;
}

UnscentedKalmanFilter::UnscentedKalmanFilter(VecX prior_mean, MatX prior_covariance,
                                             std::vector<int> angle_components,
                                             SigmaPointParams params)
    : angles_(std::move(angle_components)) {
  const int n = static_cast<int>(prior_mean.size());
  if (n == 0) throw InputError("ukf: the state must have at least one component");
  for (const int i : angles_) {
    if (i < 0 || i >= n) {
      std::ostringstream error;
      error << "ukf: angle component " << i << " is outside the state (size " << n << ")";
      throw InputError(error.str());
    }
  }
  ValidateSigmaPointParams(params, n);
  CheckState(prior_mean, prior_covariance, "prior");
  prior_mean_ = std::move(prior_mean);
  prior_covariance_ = std::move(prior_covariance);
  mean_ = prior_mean_;
  covariance_ = prior_covariance_;

  lambda_ = params.alpha * params.alpha * (n + params.kappa) - n;
  const int count = 2 * n + 1;
  weights_mean_ = VecX::Constant(count, 0.5 / (n + lambda_));
  weights_cov_ = weights_mean_;
  weights_mean_[0] = lambda_ / (n + lambda_);
  weights_cov_[0] = weights_mean_[0] + (1.0 - params.alpha * params.alpha + params.beta);
}

void UnscentedKalmanFilter::CheckState(const VecX& mean, const MatX& covariance,
                                       const char* what) const {
  const int n = static_cast<int>(mean.size());
  if ((mean_.size() != 0 && n != state_dim()) || covariance.rows() != n || covariance.cols() != n) {
    std::ostringstream error;
    error << "ukf: " << what << " has mean size " << n << " and covariance " << covariance.rows()
          << "x" << covariance.cols() << "; they must agree with the state size";
    throw InputError(error.str());
  }
  if (!mean.allFinite()) throw InputError(std::string("ukf: ") + what + " mean is not finite");
  if (!IsSymmetricPositiveDefinite(covariance)) {
    throw InputError(std::string("ukf: ") + what +
                     " covariance must be symmetric positive definite");
  }
}

void UnscentedKalmanFilter::SetState(const VecX& mean, const MatX& covariance) {
  CheckState(mean, covariance, "state");
  mean_ = mean;
  for (const int i : angles_) mean_[i] = WrapAngle(mean_[i]);
  covariance_ = covariance;
}

void UnscentedKalmanFilter::SetPrior(const VecX& mean, const MatX& covariance) {
  CheckState(mean, covariance, "prior");
  prior_mean_ = mean;
  prior_covariance_ = covariance;
}

void UnscentedKalmanFilter::ResetToPrior() {
  mean_ = prior_mean_;
  covariance_ = prior_covariance_;
}

bool UnscentedKalmanFilter::SigmaPoints() const {
  const int n = state_dim();
  work_.llt_state.compute((n + lambda_) * covariance_);
  if (work_.llt_state.info() != Eigen::Success) return false;
  MatX& root = work_.root;
  root = work_.llt_state.matrixL();
  MatX& points = work_.points;
  points.resize(n, 2 * n + 1);
  points.col(0) = mean_;
  for (int i = 0; i < n; ++i) {
    points.col(1 + i) = mean_ + root.col(i);
    points.col(1 + n + i) = mean_ - root.col(i);
  }
  return true;
}

void UnscentedKalmanFilter::WeightedMean(const MatX& points, const std::vector<int>& angles,
                                         VecX& mean) const {
  mean.noalias() = points * weights_mean_;
  for (const int i : angles) {
    // Circular mean: the weighted sums of sines and cosines are immune to the wrap at +-pi.
    double sum_sin = 0.0, sum_cos = 0.0;
    for (int k = 0; k < points.cols(); ++k) {
      sum_sin += weights_mean_[k] * std::sin(points(i, k));
      sum_cos += weights_mean_[k] * std::cos(points(i, k));
    }
    mean[i] = std::atan2(sum_sin, sum_cos);
  }
}

bool UnscentedKalmanFilter::KeepHealthy() {
  if (mean_.allFinite() && AllFinite(covariance_)) {
    Symmetrise(covariance_);
    for (const int i : angles_) mean_[i] = WrapAngle(mean_[i]);
    work_.llt_state.compute(covariance_);
    if (work_.llt_state.info() == Eigen::Success) return true;
  }
  ResetToPrior();
  ++counters_.resets;
  return false;
}

void UnscentedKalmanFilter::Predict(const ProcessFunction& f, const InputVector& u, double dt,
                                    const Eigen::Ref<const MatX>& process_noise) {
  const int n = state_dim();
  HEADSTART_DEMAND(process_noise.rows() == n && process_noise.cols() == n,
                   "process noise must be n x n");
  ++counters_.predictions;
  if (!u.allFinite() || !std::isfinite(dt) || !process_noise.allFinite()) {
    ResetToPrior();
    ++counters_.resets;
    return;
  }
  if (!SigmaPoints()) {
    KeepHealthy();
    return;
  }
  const MatX& points = work_.points;
  MatX& propagated = work_.propagated;
  propagated.resize(n, points.cols());
  VecX& next = work_.image;
  for (int k = 0; k < points.cols(); ++k) {
    work_.x = points.col(k);
    // NaN until written: a model that leaves a component unset resets the filter below rather
    // than passing on the previous sigma point's value.
    next.setConstant(n, std::numeric_limits<double>::quiet_NaN());
    f(work_.x, u, dt, next);
    HEADSTART_DEMAND(next.size() == n, "process model returned a state of the wrong size");
    propagated.col(k) = next;
  }
  if (!AllFinite(propagated)) {
    ResetToPrior();
    ++counters_.resets;
    return;
  }
  // The sigma points are taken: the state can be overwritten with the propagated moments.
  VecX& mean = work_.mean;
  WeightedMean(propagated, angles_, mean);
  VecX& d = work_.difference;
  covariance_ = process_noise;
  for (int k = 0; k < propagated.cols(); ++k) {
    DifferenceInto(propagated.col(k), mean, angles_, d);
    AddWeightedOuter(covariance_, weights_cov_[k], d, d);
  }
  mean_ = mean;
  KeepHealthy();
}

std::optional<Innovation> UnscentedKalmanFilter::Innovate(const MeasurementModel& model,
                                                          const VecX& z, const MatX& r) const {
  const int m = model.dimension;
  HEADSTART_DEMAND(z.size() == m && r.rows() == m && r.cols() == m,
                   "measurement and its noise must match the model's dimension");
  if (!z.allFinite() || !AllFinite(r)) return std::nullopt;
  if (!SigmaPoints()) return std::nullopt;
  const MatX& points = work_.points;
  MatX& predicted = work_.predicted;
  predicted.resize(m, points.cols());
  VecX& zk = work_.image;
  for (int k = 0; k < points.cols(); ++k) {
    work_.x = points.col(k);
    zk.setConstant(m, std::numeric_limits<double>::quiet_NaN());
    model.h(work_.x, zk);
    HEADSTART_DEMAND(zk.size() == m, "measurement model returned the wrong size");
    predicted.col(k) = zk;
  }
  if (!AllFinite(predicted)) return std::nullopt;
  VecX& z_mean = work_.measurement_mean;
  WeightedMean(predicted, model.angle_components, z_mean);

  Innovation innovation;
  innovation.covariance = r;
  innovation.cross_covariance = MatX::Zero(state_dim(), m);
  VecX& dz = work_.measurement_difference;
  VecX& dx = work_.difference;
  for (int k = 0; k < points.cols(); ++k) {
    DifferenceInto(predicted.col(k), z_mean, model.angle_components, dz);
    DifferenceInto(points.col(k), mean_, angles_, dx);
    AddWeightedOuter(innovation.covariance, weights_cov_[k], dz, dz);
    AddWeightedOuter(innovation.cross_covariance, weights_cov_[k], dx, dz);
  }
  Symmetrise(innovation.covariance);
  Eigen::LLT<MatX>& llt = work_.llt_measurement;
  llt.compute(innovation.covariance);
  if (llt.info() != Eigen::Success) return std::nullopt;
  innovation.residual = AngleAwareDifference(z, z_mean, model.angle_components);
  innovation.mahalanobis_sq = innovation.residual.dot(llt.solve(innovation.residual));
  if (!std::isfinite(innovation.mahalanobis_sq)) return std::nullopt;
  return innovation;
}

UpdateStatus UnscentedKalmanFilter::Update(const MeasurementModel& model, const VecX& z,
                                           const MatX& r, double gate) {
  const std::optional<Innovation> innovation = Innovate(model, z, r);
  if (!innovation) {
    ++counters_.rejected_non_finite;
    return UpdateStatus::kRejectedNonFinite;
  }
  return Update(*innovation, gate);
}

UpdateStatus UnscentedKalmanFilter::Update(const Innovation& innovation, double gate) {
  HEADSTART_DEMAND(innovation.cross_covariance.rows() == state_dim(),
                   "innovation computed for another state size");
  if (!(innovation.mahalanobis_sq <= gate)) {
    ++counters_.rejected_gate;
    return UpdateStatus::kRejectedGate;
  }
  // K = Pxz S^-1 through the Cholesky factor of S (S is SPD by construction in Innovate).
  const Eigen::LLT<MatX> llt(innovation.covariance);
  const MatX gain = llt.solve(innovation.cross_covariance.transpose()).transpose();
  mean_ += gain * innovation.residual;
  covariance_ -= gain * innovation.covariance * gain.transpose();
  if (!KeepHealthy()) return UpdateStatus::kReset;
  ++counters_.accepted;
  return UpdateStatus::kAccepted;
}

}  // namespace headstart::perception
