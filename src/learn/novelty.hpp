#pragma once
// Novelty from a learned transition model (the head-actuation method): T'(s, a) predicts each
// entry of the next state with a linear approximator over the features of s (e.g. Fourier);
// novelty is the squared prediction error, then the model habituates by learning the transition.

#include "core/geometry.hpp"

namespace headstart::learn {

class NoveltyModel {
 public:
  /// Zero weights. `step_scale` (empty for ones) multiplies alpha per feature, e.g.
  /// FourierBasis::step_scale(). Throws InputError for a count < 1, alpha <= 0 or a wrong
  /// step_scale size.
  NoveltyModel(int actions, int state_dims, int features, double alpha, VecX step_scale = {});
  /// Restores saved weights [action * state_dims + i, feature] (throws like the other constructor,
  /// and when the row count is not a multiple of state_dims).
  NoveltyModel(MatX weights, int state_dims, double alpha, VecX step_scale = {});

  int actions() const { return actions_; }
  int state_dims() const { return state_dims_; }
  int features() const { return static_cast<int>(weights_.cols()); }
  double alpha() const { return alpha_; }

  /// T'(s, a) into `out` (resized if needed). Throws InputError on bad sizes or action.
  void Predict(const Eigen::Ref<const VecX>& phi, int action, VecX& out) const;
  /// ||T'(s, a) - s'||^2, without learning.
  double Novelty(const Eigen::Ref<const VecX>& phi, int action,
                 const Eigen::Ref<const VecX>& next_state) const;
  /// One gradient step of each output i toward s'_i: w += alpha step_scale (s'_i - T'_i) phi.
  void Habituate(const Eigen::Ref<const VecX>& phi, int action,
                 const Eigen::Ref<const VecX>& next_state);
  /// Novelty, then Habituate, in that order; returns the novelty before learning.
  double Step(const Eigen::Ref<const VecX>& phi, int action,
              const Eigen::Ref<const VecX>& next_state);

  /// A copy of the weights: rows action * state_dims + i predict entry i of the next state after
  /// `action` (stored row-major, so one action's rows are contiguous).
  MatX weights() const { return weights_; }
  /// Throws InputError on a shape mismatch.
  void SetWeights(const MatX& weights);
  const VecX& step_scale() const { return step_scale_; }

 private:
  void Check(const Eigen::Ref<const VecX>& phi, int action, Eigen::Index next_size) const;

  int actions_;
  int state_dims_;
  double alpha_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> weights_;
  VecX step_scale_;
  // Scratch for the learning calls, so they do not allocate.
  VecX error_;
  VecX scaled_phi_;
};

}  // namespace headstart::learn
