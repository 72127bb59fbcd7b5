#include "learn/fourier_basis.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

#include "core/error.hpp"

namespace headstart::learn {
namespace {

// Decoupled features of dimensions first .. first + kGroup - 1 (already clamped to [0, tau]).
template <int kGroup>
void CosineGroup(const double* x, int first, int order, double scale, double* out) {
  // Chebyshev recurrence cos(j t) = 2 cos t cos((j-1) t) - cos((j-2) t), run for kGroup dimensions
  // side by side: each chain is serial, so interleaving several hides the multiply latency.
  double two_c1[kGroup], before[kGroup], last[kGroup];
  double* rows[kGroup];
  for (int g = 0; g < kGroup; ++g) {
    const double c1 = std::cos(scale * x[first + g]);
    two_c1[g] = 2.0 * c1;
    before[g] = 1.0;
    last[g] = c1;
    rows[g] = out + 1 + static_cast<std::ptrdiff_t>(first + g) * order;
    rows[g][0] = c1;
  }
  for (int j = 1; j < order; ++j) {
    for (int g = 0; g < kGroup; ++g) {
      const double next = two_c1[g] * last[g] - before[g];
      rows[g][j] = next;
      before[g] = last[g];
      last[g] = next;
    }
  }
}

}  // namespace

FourierBasis::FourierBasis(int dims, int order, double tau, FourierSet set)
    : dims_(dims), order_(order), tau_(tau), set_(set) {
  if (dims < 1)
    throw InternalError("Fourier basis: dims must be >= 1, got " + std::to_string(dims));
  if (order < 1)
    throw InputError("Fourier basis: order must be >= 1, got " + std::to_string(order));
  if (!(tau > 0.0) || !std::isfinite(tau)) {
    throw InputError("Fourier basis: tau must be a positive finite number, got " +
                     std::to_string(tau));
  }
  if (set == FourierSet::kDecoupled) {
    const long features = static_cast<long>(dims) * order + 1;
    coefficients_ = MatX::Zero(features, dims);
    for (int i = 0; i < dims; ++i) {
      for (int j = 1; j <= order; ++j) coefficients_(1 + i * order + (j - 1), i) = j;
    }
  } else {
    long features = 1;
    for (int i = 0; i < dims; ++i) {
      features *= order + 1;
      if (features > kMaxFullFeatures) {
        throw InputError("Fourier basis: a full set of order " + std::to_string(order) + " in " +
                         std::to_string(dims) + " dimensions has more than " +
                         std::to_string(kMaxFullFeatures) +
                         " features; use the decoupled set or a lower order");
      }
    }
    coefficients_ = MatX::Zero(features, dims);
    for (long row = 0; row < features; ++row) {
      long rest = row;
      for (int i = dims - 1; i >= 0; --i) {  // last dimension least significant
        coefficients_(row, i) = static_cast<double>(rest % (order + 1));
        rest /= order + 1;
      }
    }
  }
  step_scale_.resize(coefficients_.rows());
  for (Eigen::Index row = 0; row < coefficients_.rows(); ++row) {
    const double norm = coefficients_.row(row).norm();
    step_scale_[row] = norm > 0.0 ? 1.0 / norm : 1.0;
  }
}

void FourierBasis::CheckSizes(Eigen::Index x_size, Eigen::Index out_size) const {
  if (x_size != dims_ || out_size != coefficients_.rows()) {
    throw InternalError("Fourier basis: expected an input of " + std::to_string(dims_) +
                        " values and " + std::to_string(coefficients_.rows()) + " outputs, got " +
                        std::to_string(x_size) + " and " + std::to_string(out_size));
  }
}

double FourierBasis::Clamp(double value) const { return std::clamp(value, 0.0, tau_); }

void FourierBasis::Evaluate(const Eigen::Ref<const VecX>& x, Eigen::Ref<VecX> out) const {
  CheckSizes(x.size(), out.size());
  if (set_ == FourierSet::kFull) {
    EvaluateDirect(x, out);
    return;
  }
  // Clamp into a small stack buffer in chunks so nothing is allocated.
  constexpr int kChunk = 16;
  const double scale = kPi / tau_;
  out[0] = 1.0;
  for (int chunk = 0; chunk < dims_; chunk += kChunk) {
    double clamped[kChunk];
    const int count = std::min(kChunk, dims_ - chunk);
    for (int g = 0; g < count; ++g) clamped[g] = Clamp(x[chunk + g]);
    double* chunk_out = out.data() + static_cast<std::ptrdiff_t>(chunk) * order_;
    int first = 0;
    for (; first + 4 <= count; first += 4) CosineGroup<4>(clamped, first, order_, scale, chunk_out);
    for (; first + 2 <= count; first += 2) CosineGroup<2>(clamped, first, order_, scale, chunk_out);
    for (; first < count; ++first) CosineGroup<1>(clamped, first, order_, scale, chunk_out);
  }
}

VecX FourierBasis::Evaluate(const Eigen::Ref<const VecX>& x) const {
  VecX out(coefficients_.rows());
  Evaluate(x, out);
  return out;
}

void FourierBasis::EvaluateDirect(const Eigen::Ref<const VecX>& x, Eigen::Ref<VecX> out) const {
  CheckSizes(x.size(), out.size());
  const double scale = kPi / tau_;
  for (Eigen::Index row = 0; row < coefficients_.rows(); ++row) {
    double dot = 0.0;
    for (int i = 0; i < dims_; ++i) dot += coefficients_(row, i) * Clamp(x[i]);
    out[row] = std::cos(scale * dot);
  }
}

VecX FourierBasis::Gradient(const Eigen::Ref<const VecX>& x,
                            const Eigen::Ref<const VecX>& weights) const {
  CheckSizes(x.size(), weights.size());
  const double scale = kPi / tau_;
  VecX gradient = VecX::Zero(dims_);
  if (set_ == FourierSet::kDecoupled) {
    for (int i = 0; i < dims_; ++i) {
      const double t = scale * Clamp(x[i]);
      const double two_c1 = 2.0 * std::cos(t);
      const double* w = weights.data() + 1 + static_cast<Eigen::Index>(i) * order_;
      // sin(j t) = 2 cos t sin((j-1) t) - sin((j-2) t).
      double before = 0.0, last = std::sin(t);
      double sum = w[0] * last;
      for (int j = 2; j <= order_; ++j) {
        const double next = two_c1 * last - before;
        sum += w[j - 1] * j * next;
        before = last;
        last = next;
      }
      gradient[i] = -scale * sum;
    }
    return gradient;
  }
  for (Eigen::Index row = 0; row < coefficients_.rows(); ++row) {
    double dot = 0.0;
    for (int i = 0; i < dims_; ++i) dot += coefficients_(row, i) * Clamp(x[i]);
    gradient -= (scale * weights[row] * std::sin(scale * dot)) * coefficients_.row(row).transpose();
  }
  return gradient;
}

}  // namespace headstart::learn
