#pragma once
// Raw observation values -> learner states, as plain data so that exported policies carry the
// exact encoding and the robot-side reader (include/headstart/policy.hpp) can repeat it. The
// formulas below are the specification: change them only together with that reader.

#include <span>
#include <vector>

#include "core/geometry.hpp"

namespace headstart::learn {

/// Squashes one raw value into [0, tau] for the continuous (Fourier) state:
///   kSigmoid  f(x) = tau / (1 + exp(-a (x - b)))     (IEEE overflow of exp gives exactly 0)
///   kGrowth   f(x) = tau (1 - exp(-a max(x, 0)))     (for non-negative quantities: x < 0 -> 0)
/// with tau > 0, a > 0 (b unused by kGrowth).
struct SquashEncoder {
  enum class Kind { kSigmoid, kGrowth };

  Kind kind = Kind::kSigmoid;
  double tau = 10.0;
  double a = 1.0;
  double b = 0.0;

  /// Throws InputError for a NaN input or parameters Validate() rejects.
  double Apply(double x) const;
  /// Throws InputError for tau or a not positive and finite, or b not finite.
  void Validate() const;
};

/// One encoder per state dimension, applied entry by entry.
struct ContinuousEncoding {
  std::vector<SquashEncoder> dims;

  /// Writes f_i(raw_i) into `out` (resized if needed); throws InputError on a size mismatch.
  void Apply(std::span<const double> raw, VecX& out) const;
  VecX Apply(std::span<const double> raw) const;
};

/// Bins one raw value by ascending edges e_0 < e_1 < ... < e_n (n >= 1 regular bins):
///   bin i     for e_i <= x < e_{i+1};
///   bin 0     for x < e_0, bin n - 1 for x >= e_n (values beyond the edges are clamped);
///   bin n     for NaN ("not seen") when has_not_seen_bin, otherwise NaN is an InputError.
/// Representative(i) = (e_i + e_{i+1}) / 2 for a regular bin, NaN for the not-seen bin, so that
/// Bin(Representative(i)) == i.
struct BinEncoder {
  std::vector<double> edges;
  bool has_not_seen_bin = false;

  /// Regular bins plus the not-seen bin if any.
  int Bins() const;
  int Bin(double x) const;
  /// Throws InputError for a bin out of range.
  double Representative(int bin) const;
  /// Throws InputError for fewer than 2 edges, edges not finite or not strictly ascending.
  void Validate() const;
};

/// A tabular state: one BinEncoder per dimension, combined into a mixed-radix index with the first
/// dimension most significant: index = (...((b_0 r_1 + b_1) r_2 + b_2) ...) r_{m-1} + b_{m-1},
/// r_i = dims[i].Bins().
class TabularEncoding {
 public:
  static constexpr int kMaxStates = 1 << 24;

  /// Throws InputError for no dimension, an invalid encoder or more than kMaxStates states.
  explicit TabularEncoding(std::vector<BinEncoder> dims);

  int dims() const { return static_cast<int>(dims_.size()); }
  int states() const { return states_; }
  const std::vector<BinEncoder>& encoders() const { return dims_; }

  /// Per-dimension bins of raw values; throws InputError on a size mismatch or a NaN without a
  /// not-seen bin.
  std::vector<int> Bins(std::span<const double> raw) const;
  /// Mixed-radix index of bins; throws InputError on a size mismatch or a bin out of range.
  int Index(std::span<const int> bins) const;
  /// Index(Bins(raw)).
  int Encode(std::span<const double> raw) const;
  /// The bins of an index (inverse of Index); throws InputError for an index out of range.
  std::vector<int> BinsOf(int index) const;
  /// Representative raw values of an index (NaN for not-seen bins).
  std::vector<double> Representatives(int index) const;

 private:
  std::vector<BinEncoder> dims_;
  int states_ = 1;
};

}  // namespace headstart::learn
