#pragma once
// Linear function approximation over a feature vector (e.g. Fourier features) and Q-learning with
// one linear approximator per action. Weights are plain Eigen data for checkpoints and results.

#include "core/geometry.hpp"
#include "learn/action_selection.hpp"

namespace headstart::learn {

/// One output: V(phi) = <w, phi>, trained by gradient descent with per-feature step factors.
class LinearApproximator {
 public:
  /// Zero weights; `step_scale` (empty for all ones) multiplies alpha per feature, e.g.
  /// FourierBasis::step_scale(). Throws InputError for features < 1 or a wrong step_scale size.
  explicit LinearApproximator(int features, VecX step_scale = {});
  /// Restores saved weights (throws like the other constructor).
  explicit LinearApproximator(VecX weights, VecX step_scale = {});

  int features() const { return static_cast<int>(weights_.size()); }
  double Value(const Eigen::Ref<const VecX>& phi) const;
  /// w_c += alpha step_scale_c (target - V(phi)) phi_c; returns target - V(phi) before the update.
  double Update(const Eigen::Ref<const VecX>& phi, double target, double alpha);

  const VecX& weights() const { return weights_; }
  /// Throws InputError on a size mismatch.
  void SetWeights(const VecX& weights);
  const VecX& step_scale() const { return step_scale_; }

 private:
  VecX weights_;
  VecX step_scale_;
};

/// Q(s, a) = <w_a, phi(s)>: weights [action, feature]; row a is action a's linear approximator.
class LinearQ {
 public:
  /// Zero weights. Throws InputError for actions or features < 1 or a wrong step_scale size.
  LinearQ(int actions, int features, VecX step_scale = {});
  /// Restores saved weights [action, feature] (throws like the other constructor).
  explicit LinearQ(MatX weights, VecX step_scale = {});

  int actions() const { return static_cast<int>(weights_.rows()); }
  int features() const { return static_cast<int>(weights_.cols()); }

  double Value(const Eigen::Ref<const VecX>& phi, int action) const;
  /// All action values into `out` (resized only if its size differs).
  void Values(const Eigen::Ref<const VecX>& phi, VecX& out) const;
  VecX Values(const Eigen::Ref<const VecX>& phi) const;
  /// max over allowed actions of Q(phi, a).
  double MaxValue(const Eigen::Ref<const VecX>& phi, const ActionMask& allowed) const;

  /// Q(s,a) += alpha [r + gamma max_{a' in allowed'} Q(s',a') - Q(s,a)] along the gradient phi(s),
  /// with per-feature step factors; a terminal transition has target r (next_phi and next_allowed
  /// are then not read). Returns the TD error. Throws InputError on bad sizes or action.
  double Update(const Eigen::Ref<const VecX>& phi, int action, double reward,
                const Eigen::Ref<const VecX>& next_phi, const ActionMask& next_allowed,
                bool terminal, double alpha, double gamma);

  /// A copy of the weights [action, feature] (stored row-major for fast per-action access).
  MatX weights() const { return weights_; }
  /// Throws InputError on a shape mismatch.
  void SetWeights(const MatX& weights);
  const VecX& step_scale() const { return step_scale_; }

 private:
  void CheckAction(int action) const;
  void CheckFeatures(Eigen::Index size) const;

  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> weights_;
  VecX step_scale_;
};

}  // namespace headstart::learn
