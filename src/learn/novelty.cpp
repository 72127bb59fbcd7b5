#include "learn/novelty.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "core/error.hpp"

namespace headstart::learn {

NoveltyModel::NoveltyModel(int actions, int state_dims, int features, double alpha, VecX step_scale)
    : NoveltyModel(
          MatX::Zero(static_cast<Eigen::Index>(std::max(actions, 0)) * std::max(state_dims, 0),
                     std::max(features, 0)),
          state_dims, alpha, std::move(step_scale)) {}

NoveltyModel::NoveltyModel(MatX weights, int state_dims, double alpha, VecX step_scale)
    : actions_(0), state_dims_(state_dims), alpha_(alpha), weights_(std::move(weights)) {
  if (state_dims < 1) throw InternalError("novelty model: need at least one state dimension");
  if (weights_.cols() < 1) throw InternalError("novelty model: need at least one feature");
  if (weights_.rows() < 1 || weights_.rows() % state_dims != 0) {
    throw InternalError("novelty model: " + std::to_string(weights_.rows()) +
                        " weight rows is not a positive multiple of " + std::to_string(state_dims) +
                        " state dimensions");
  }
  if (!(alpha > 0.0) || !std::isfinite(alpha)) {
    throw InputError("novelty model: alpha must be positive, got " + std::to_string(alpha));
  }
  actions_ = static_cast<int>(weights_.rows() / state_dims);
  error_.resize(state_dims);
  scaled_phi_.resize(weights_.cols());
  if (step_scale.size() == 0) {
    step_scale_ = VecX::Ones(weights_.cols());
  } else if (step_scale.size() == weights_.cols()) {
    step_scale_ = std::move(step_scale);
  } else {
    throw InternalError("novelty model: step_scale has " + std::to_string(step_scale.size()) +
                        " entries for " + std::to_string(weights_.cols()) + " features");
  }
}

void NoveltyModel::Check(const Eigen::Ref<const VecX>& phi, int action,
                         Eigen::Index next_size) const {
  if (action < 0 || action >= actions_) {
    throw InternalError("novelty model: action " + std::to_string(action) + " out of range [0, " +
                        std::to_string(actions_) + ")");
  }
  if (phi.size() != weights_.cols() || next_size != state_dims_) {
    throw InternalError("novelty model: expected " + std::to_string(weights_.cols()) +
                        " features and a " + std::to_string(state_dims_) + "-entry state, got " +
                        std::to_string(phi.size()) + " and " + std::to_string(next_size));
  }
}

void NoveltyModel::Predict(const Eigen::Ref<const VecX>& phi, int action, VecX& out) const {
  Check(phi, action, state_dims_);
  if (out.size() != state_dims_) out.resize(state_dims_);
  out.noalias() =
      weights_.middleRows(static_cast<Eigen::Index>(action) * state_dims_, state_dims_) * phi;
}

double NoveltyModel::Novelty(const Eigen::Ref<const VecX>& phi, int action,
                             const Eigen::Ref<const VecX>& next_state) const {
  Check(phi, action, next_state.size());
  const Eigen::Index first = static_cast<Eigen::Index>(action) * state_dims_;
  double sum = 0.0;
  for (int i = 0; i < state_dims_; ++i) {
    const double error = weights_.row(first + i).dot(phi.transpose()) - next_state[i];
    sum += error * error;
  }
  return sum;
}

void NoveltyModel::Habituate(const Eigen::Ref<const VecX>& phi, int action,
                             const Eigen::Ref<const VecX>& next_state) {
  Step(phi, action, next_state);
}

double NoveltyModel::Step(const Eigen::Ref<const VecX>& phi, int action,
                          const Eigen::Ref<const VecX>& next_state) {
  Check(phi, action, next_state.size());
  auto block = weights_.middleRows(static_cast<Eigen::Index>(action) * state_dims_, state_dims_);
  error_ = next_state;
  error_.noalias() -= block * phi;
  const double novelty = error_.squaredNorm();
  // One rank-1 step for all outputs of this action, from plain vectors so nothing allocates.
  error_ *= alpha_;
  scaled_phi_.array() = step_scale_.array() * phi.array();
  block.noalias() += error_ * scaled_phi_.transpose();
  return novelty;
}

void NoveltyModel::SetWeights(const MatX& weights) {
  if (weights.rows() != weights_.rows() || weights.cols() != weights_.cols()) {
    throw InternalError("novelty model: weights are " + std::to_string(weights.rows()) + " x " +
                        std::to_string(weights.cols()) + ", expected " +
                        std::to_string(weights_.rows()) + " x " + std::to_string(weights_.cols()));
  }
  weights_ = weights;
}

}  // namespace headstart::learn
