#pragma once
// Choosing an action among the allowed ones from a vector of action values. Every random draw comes
// from the RandomStream passed in, so a choice repeats exactly for the same stream state.

#include <cstdint>
#include <vector>

#include "core/geometry.hpp"
#include "core/random.hpp"
#include "learn/schedule.hpp"

namespace headstart::learn {

/// Which actions are allowed in a state (Lambda(s)): one flag per action.
using ActionMask = std::vector<bool>;

/// A mask allowing all `actions` actions.
ActionMask AllowAll(int actions);
int CountAllowed(const ActionMask& allowed);

/// Throws InputError when the mask size differs from `actions` or no action is allowed.
void CheckMask(const ActionMask& allowed, Eigen::Index actions);

/// Highest value among the allowed actions, ties broken by the lowest index. Throws InputError as
/// CheckMask does.
int SelectGreedy(const VecX& values, const ActionMask& allowed);
/// Largest value among the allowed actions (throws as CheckMask does).
double MaxAllowed(const VecX& values, const ActionMask& allowed);

/// Uniform among the allowed actions; one Index draw.
int SelectUniform(const ActionMask& allowed, RandomStream& random);

/// With probability epsilon a uniform allowed action, otherwise greedy. Always one Uniform draw,
/// plus one Index draw when exploring. Throws InputError for epsilon outside [0, 1].
int SelectEpsilonGreedy(const VecX& values, const ActionMask& allowed, double epsilon,
                        RandomStream& random);

/// Boltzmann probabilities exp(v_a / T) / sum, zero for disallowed actions, computed after
/// subtracting the allowed maximum (no overflow). Throws InputError for temperature <= 0.
VecX SoftmaxProbabilities(const VecX& values, const ActionMask& allowed, double temperature);
/// Draws from SoftmaxProbabilities with one Uniform draw.
int SelectSoftmax(const VecX& values, const ActionMask& allowed, double temperature,
                  RandomStream& random);

/// A configured selection rule; `parameter` is epsilon for kEpsilonGreedy and the temperature for
/// kSoftmax, evaluated at the caller's step count (unused by kGreedy and kUniform).
struct SelectionRule {
  enum class Kind { kGreedy, kEpsilonGreedy, kSoftmax, kUniform };

  Kind kind = Kind::kGreedy;
  Schedule parameter = Schedule::Constant(0.1);

  int Select(const VecX& values, const ActionMask& allowed, std::int64_t step,
             RandomStream& random) const;
};

}  // namespace headstart::learn
