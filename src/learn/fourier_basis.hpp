#pragma once
// Fourier basis for linear function approximation on [0, tau]^m (Konidaris et al. 2011, as used by
// the head-actuation method): F(x) = sum_c w_c cos(pi/tau <c, x>). The coefficient matrix is built
// once; the decoupled set is evaluated with the cosine recurrence, one cos call per dimension.

#include <Eigen/Core>

#include "core/geometry.hpp"

namespace headstart::learn {

/// Which coefficient vectors make up the basis.
enum class FourierSet {
  // Vectors with at most one non-zero entry (0..k), one shared constant: m k + 1 features. Row 0 is
  // the constant; row 1 + i k + (j - 1) is j e_i (dimension i, frequency j = 1..k).
  kDecoupled,
  // Every vector in {0..k}^m: (k + 1)^m features, row index = mixed radix of c with the first
  // dimension most significant. Only for small m (see FourierBasis::kMaxFullFeatures).
  kFull,
};

class FourierBasis {
 public:
  /// Largest feature count accepted for the full set (memory and time grow as (k + 1)^m).
  static constexpr long kMaxFullFeatures = 1L << 16;

  /// Builds the coefficient matrix. Throws InputError for dims < 1, order < 1, tau <= 0 (or not
  /// finite) or a full set larger than kMaxFullFeatures.
  FourierBasis(int dims, int order, double tau, FourierSet set = FourierSet::kDecoupled);

  int dims() const { return dims_; }
  int order() const { return order_; }
  double tau() const { return tau_; }
  FourierSet set() const { return set_; }
  int size() const { return static_cast<int>(coefficients_.rows()); }

  /// Coefficients c, one row per feature: [feature, dim].
  const MatX& coefficients() const { return coefficients_; }
  /// Per-feature step-size factor 1/||c|| (1 for c = 0): alpha_c = alpha * step_scale()[c].
  const VecX& step_scale() const { return step_scale_; }

  /// Features cos(pi/tau <c, clamp(x)>) into `out` (size() entries, caller-owned, not resized).
  /// Inputs outside [0, tau] are clamped. Throws InputError on a size mismatch.
  void Evaluate(const Eigen::Ref<const VecX>& x, Eigen::Ref<VecX> out) const;
  VecX Evaluate(const Eigen::Ref<const VecX>& x) const;
  /// Same features with one cos call per feature (reference and benchmark baseline).
  void EvaluateDirect(const Eigen::Ref<const VecX>& x, Eigen::Ref<VecX> out) const;

  /// Gradient with respect to x of F(x) = <weights, features(x)>, taken at the clamped point:
  /// dF/dx_i = -sum_c w_c (pi/tau) c_i sin(pi/tau <c, x>). Throws InputError on a size mismatch.
  VecX Gradient(const Eigen::Ref<const VecX>& x, const Eigen::Ref<const VecX>& weights) const;

 private:
  void CheckSizes(Eigen::Index x_size, Eigen::Index out_size) const;
  double Clamp(double value) const;

  int dims_;
  int order_;
  double tau_;
  FourierSet set_;
  MatX coefficients_;
  VecX step_scale_;
};

}  // namespace headstart::learn
