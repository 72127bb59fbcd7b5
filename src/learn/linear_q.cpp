#include "learn/linear_q.hpp"

#include <algorithm>
#include <string>
#include <utility>

#include "core/error.hpp"

namespace headstart::learn {
namespace {

VecX CheckedStepScale(VecX step_scale, Eigen::Index features) {
  if (features < 1) throw InternalError("linear approximator: need at least one feature");
  if (step_scale.size() == 0) return VecX::Ones(features);
  if (step_scale.size() != features) {
    throw InternalError("linear approximator: step_scale has " + std::to_string(step_scale.size()) +
                        " entries for " + std::to_string(features) + " features");
  }
  return step_scale;
}

void CheckSize(Eigen::Index size, Eigen::Index features, const char* what) {
  if (size != features) {
    throw InternalError(std::string("linear approximator: ") + what + " has " +
                        std::to_string(size) + " entries for " + std::to_string(features) +
                        " features");
  }
}

}  // namespace

LinearApproximator::LinearApproximator(int features, VecX step_scale)
    : weights_(VecX::Zero(std::max(features, 0))),
      step_scale_(CheckedStepScale(std::move(step_scale), features)) {}

LinearApproximator::LinearApproximator(VecX weights, VecX step_scale)
    : weights_(std::move(weights)),
      step_scale_(CheckedStepScale(std::move(step_scale), weights_.size())) {}

double LinearApproximator::Value(const Eigen::Ref<const VecX>& phi) const {
  CheckSize(phi.size(), weights_.size(), "feature vector");
  return weights_.dot(phi);
}

double LinearApproximator::Update(const Eigen::Ref<const VecX>& phi, double target, double alpha) {
  const double error = target - Value(phi);
  weights_.array() += (alpha * error) * step_scale_.array() * phi.array();
  return error;
}

void LinearApproximator::SetWeights(const VecX& weights) {
  CheckSize(weights.size(), weights_.size(), "weight vector");
  weights_ = weights;
}

LinearQ::LinearQ(int actions, int features, VecX step_scale)
    : LinearQ(MatX::Zero(std::max(actions, 0), std::max(features, 0)), std::move(step_scale)) {}

LinearQ::LinearQ(MatX weights, VecX step_scale)
    : weights_(std::move(weights)),
      step_scale_(CheckedStepScale(std::move(step_scale), weights_.cols())) {
  if (weights_.rows() < 1) throw InternalError("linear Q: need at least one action");
}

void LinearQ::CheckAction(int action) const {
  if (action < 0 || action >= weights_.rows()) {
    throw InternalError("linear Q: action " + std::to_string(action) + " out of range [0, " +
                        std::to_string(weights_.rows()) + ")");
  }
}

void LinearQ::CheckFeatures(Eigen::Index size) const {
  CheckSize(size, weights_.cols(), "feature vector");
}

double LinearQ::Value(const Eigen::Ref<const VecX>& phi, int action) const {
  CheckAction(action);
  CheckFeatures(phi.size());
  return weights_.row(action).dot(phi.transpose());
}

void LinearQ::Values(const Eigen::Ref<const VecX>& phi, VecX& out) const {
  CheckFeatures(phi.size());
  if (out.size() != weights_.rows()) out.resize(weights_.rows());
  out.noalias() = weights_ * phi;
}

VecX LinearQ::Values(const Eigen::Ref<const VecX>& phi) const {
  VecX out(weights_.rows());
  Values(phi, out);
  return out;
}

double LinearQ::MaxValue(const Eigen::Ref<const VecX>& phi, const ActionMask& allowed) const {
  CheckMask(allowed, weights_.rows());
  double best = 0.0;
  bool found = false;
  for (Eigen::Index a = 0; a < weights_.rows(); ++a) {
    if (!allowed[static_cast<std::size_t>(a)]) continue;
    const double value = weights_.row(a).dot(phi.transpose());
    if (!found || value > best) best = value;
    found = true;
  }
  return best;
}

double LinearQ::Update(const Eigen::Ref<const VecX>& phi, int action, double reward,
                       const Eigen::Ref<const VecX>& next_phi, const ActionMask& next_allowed,
                       bool terminal, double alpha, double gamma) {
  const double current = Value(phi, action);
  double target = reward;
  if (!terminal) {
    CheckFeatures(next_phi.size());
    target += gamma * MaxValue(next_phi, next_allowed);
  }
  const double error = target - current;
  weights_.row(action).array() += (alpha * error) * (step_scale_.array() * phi.array()).transpose();
  return error;
}

void LinearQ::SetWeights(const MatX& weights) {
  if (weights.rows() != weights_.rows() || weights.cols() != weights_.cols()) {
    throw InternalError("linear Q: weights are " + std::to_string(weights.rows()) + " x " +
                        std::to_string(weights.cols()) + ", expected " +
                        std::to_string(weights_.rows()) + " x " + std::to_string(weights_.cols()));
  }
  weights_ = weights;
}

}  // namespace headstart::learn
