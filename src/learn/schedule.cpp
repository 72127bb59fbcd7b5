#include "learn/schedule.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.hpp"

namespace headstart::learn {

Schedule Schedule::Constant(double value) {
  Schedule schedule;
  schedule.kind = Kind::kConstant;
  schedule.initial = value;
  return schedule;
}

Schedule Schedule::Linear(double initial, double final_value, std::int64_t steps) {
  Schedule schedule;
  schedule.kind = Kind::kLinear;
  schedule.initial = initial;
  schedule.final_value = final_value;
  schedule.steps = steps;
  return schedule;
}

Schedule Schedule::Exponential(double initial, double decay, double floor) {
  Schedule schedule;
  schedule.kind = Kind::kExponential;
  schedule.initial = initial;
  schedule.decay = decay;
  schedule.final_value = floor;
  return schedule;
}

Schedule Schedule::Inverse(double initial, double rate) {
  Schedule schedule;
  schedule.kind = Kind::kInverse;
  schedule.initial = initial;
  schedule.rate = rate;
  return schedule;
}

void Schedule::Validate() const {
  const auto fail = [](const std::string& what) { throw InputError("schedule: " + what); };
  if (!std::isfinite(initial)) fail("initial value must be finite");
  switch (kind) {
    case Kind::kConstant:
      break;
    case Kind::kLinear:
      if (!std::isfinite(final_value)) fail("final value must be finite");
      if (steps < 1) fail("linear decay needs steps >= 1, got " + std::to_string(steps));
      break;
    case Kind::kExponential:
      if (!std::isfinite(final_value)) fail("floor must be finite");
      if (!(decay > 0.0 && decay <= 1.0)) {
        fail("exponential decay factor must be in (0, 1], got " + std::to_string(decay));
      }
      break;
    case Kind::kInverse:
      if (!(rate >= 0.0) || !std::isfinite(rate)) {
        fail("inverse decay rate must be >= 0, got " + std::to_string(rate));
      }
      break;
  }
}

double Schedule::Value(std::int64_t n) const {
  Validate();
  if (n < 0) throw InternalError("schedule: step must be >= 0, got " + std::to_string(n));
  const double step = static_cast<double>(n);
  switch (kind) {
    case Kind::kConstant:
      return initial;
    case Kind::kLinear: {
      const double fraction = static_cast<double>(std::min(n, steps)) / static_cast<double>(steps);
      return initial + (final_value - initial) * fraction;
    }
    case Kind::kExponential:
      return std::max(final_value, initial * std::pow(decay, step));
    case Kind::kInverse:
      return initial / (1.0 + rate * step);
  }
  return initial;
}

}  // namespace headstart::learn
