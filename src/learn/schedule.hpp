#pragma once
// Step-dependent parameters (exploration rate, step size, temperature) as plain data.

#include <cstdint>

namespace headstart::learn {

/// A value that changes with a step count n >= 0:
///   kConstant     initial
///   kLinear       initial + (final_value - initial) min(n, steps) / steps, then held
///   kExponential  max(final_value, initial decay^n)
///   kInverse      initial / (1 + rate n)
struct Schedule {
  enum class Kind { kConstant, kLinear, kExponential, kInverse };

  Kind kind = Kind::kConstant;
  double initial = 0.1;
  double final_value = 0.0;  // kLinear: reached at n = steps; kExponential: the floor
  double decay = 1.0;        // kExponential: multiplier per step, in (0, 1]
  double rate = 0.0;         // kInverse: k in 1/(1 + k n), >= 0
  std::int64_t steps = 1;    // kLinear: steps to reach final_value, >= 1

  static Schedule Constant(double value);
  static Schedule Linear(double initial, double final_value, std::int64_t steps);
  static Schedule Exponential(double initial, double decay, double floor = 0.0);
  static Schedule Inverse(double initial, double rate);

  /// The value at step n; throws InputError for n < 0 or parameters Validate() rejects.
  double Value(std::int64_t n) const;
  /// Throws InputError naming the parameter when a value is not finite or out of range.
  void Validate() const;
};

}  // namespace headstart::learn
