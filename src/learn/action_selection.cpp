#include "learn/action_selection.hpp"

#include <cmath>
#include <string>

#include "core/error.hpp"

namespace headstart::learn {

ActionMask AllowAll(int actions) {
  if (actions < 1) throw InternalError("action mask: need at least one action");
  return ActionMask(static_cast<std::size_t>(actions), true);
}

int CountAllowed(const ActionMask& allowed) {
  int count = 0;
  for (const bool flag : allowed) count += flag ? 1 : 0;
  return count;
}

void CheckMask(const ActionMask& allowed, Eigen::Index actions) {
  if (static_cast<Eigen::Index>(allowed.size()) != actions) {
    throw InternalError("action mask has " + std::to_string(allowed.size()) + " entries for " +
                        std::to_string(actions) + " actions");
  }
  if (CountAllowed(allowed) == 0) throw InternalError("action mask allows no action");
}

int SelectGreedy(const VecX& values, const ActionMask& allowed) {
  CheckMask(allowed, values.size());
  int best = -1;
  for (Eigen::Index a = 0; a < values.size(); ++a) {
    if (allowed[static_cast<std::size_t>(a)] && (best < 0 || values[a] > values[best])) {
      best = static_cast<int>(a);
    }
  }
  return best;
}

double MaxAllowed(const VecX& values, const ActionMask& allowed) {
  return values[SelectGreedy(values, allowed)];
}

int SelectUniform(const ActionMask& allowed, RandomStream& random) {
  const int count = CountAllowed(allowed);
  if (count == 0) throw InternalError("action mask allows no action");
  auto pick = static_cast<int>(random.Index(static_cast<std::uint64_t>(count)));
  for (std::size_t a = 0; a < allowed.size(); ++a) {
    if (allowed[a] && pick-- == 0) return static_cast<int>(a);
  }
  throw InternalError("uniform pick beyond the allowed actions");
}

int SelectEpsilonGreedy(const VecX& values, const ActionMask& allowed, double epsilon,
                        RandomStream& random) {
  if (!(epsilon >= 0.0 && epsilon <= 1.0)) {
    throw InputError("epsilon must be in [0, 1], got " + std::to_string(epsilon));
  }
  CheckMask(allowed, values.size());
  if (random.Uniform() < epsilon) return SelectUniform(allowed, random);
  return SelectGreedy(values, allowed);
}

VecX SoftmaxProbabilities(const VecX& values, const ActionMask& allowed, double temperature) {
  if (!(temperature > 0.0) || !std::isfinite(temperature)) {
    throw InputError("softmax temperature must be positive and finite, got " +
                     std::to_string(temperature));
  }
  const double top = MaxAllowed(values, allowed);
  VecX probabilities = VecX::Zero(values.size());
  double sum = 0.0;
  for (Eigen::Index a = 0; a < values.size(); ++a) {
    if (!allowed[static_cast<std::size_t>(a)]) continue;
    probabilities[a] = std::exp((values[a] - top) / temperature);
    sum += probabilities[a];
  }
  return probabilities / sum;  // sum >= 1: the maximum contributes exp(0)
}

int SelectSoftmax(const VecX& values, const ActionMask& allowed, double temperature,
                  RandomStream& random) {
  const VecX probabilities = SoftmaxProbabilities(values, allowed, temperature);
  const double draw = random.Uniform();
  double cumulative = 0.0;
  int last = -1;
  for (Eigen::Index a = 0; a < probabilities.size(); ++a) {
    if (!allowed[static_cast<std::size_t>(a)]) continue;
    last = static_cast<int>(a);
    cumulative += probabilities[a];
    if (draw < cumulative) return last;
  }
  return last;  // rounding left the cumulative sum just below 1
}

int SelectionRule::Select(const VecX& values, const ActionMask& allowed, std::int64_t step,
                          RandomStream& random) const {
  switch (kind) {
    case Kind::kGreedy:
      return SelectGreedy(values, allowed);
    case Kind::kEpsilonGreedy:
      return SelectEpsilonGreedy(values, allowed, parameter.Value(step), random);
    case Kind::kSoftmax:
      return SelectSoftmax(values, allowed, parameter.Value(step), random);
    case Kind::kUniform:
      CheckMask(allowed, values.size());
      return SelectUniform(allowed, random);
  }
  throw InternalError("unknown selection kind");
}

}  // namespace headstart::learn
