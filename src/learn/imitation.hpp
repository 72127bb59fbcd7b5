#pragma once
// Imitative reinforcement learning (the dribbling method): a learner mixes its own tabular Q with
// an expert's Qhat, trusting the expert in states the learner has rarely visited.

#include <cstdint>
#include <memory>

#include "core/geometry.hpp"
#include "core/random.hpp"
#include "learn/action_selection.hpp"
#include "learn/tabular_q.hpp"

namespace headstart::learn {

/// lambda = c / (1 + c + beta chat): 0 in unvisited states (follow the expert), -> 1 as the
/// learner's own visits c outgrow beta chat. Throws InputError for negative counts or beta
/// outside [0, 1].
double ImitationWeight(double visits, double expert_visits, double beta);

/// The policy argmax_a lambda Q(s,a) + (1 - lambda) Qhat(s,a), epsilon-greedy, for a learner's
/// table and a shared, immutable expert snapshot.
class ImitativePolicy {
 public:
  /// Throws InputError for a null expert or beta outside [0, 1].
  ImitativePolicy(std::shared_ptr<const ExpertSnapshot> expert, double beta);

  const ExpertSnapshot& expert() const { return *expert_; }
  const std::shared_ptr<const ExpertSnapshot>& shared_expert() const { return expert_; }
  double beta() const { return beta_; }

  /// lambda(c(s), chat(s), beta) for the learner's counts.
  double Lambda(const TabularQ& learner, int state) const;
  /// lambda Q(s, .) + (1 - lambda) Qhat(s, .). Throws InputError when the learner's table and the
  /// expert's differ in shape or the state is out of range.
  VecX Values(const TabularQ& learner, int state) const;
  /// With probability epsilon a uniform allowed action, otherwise the greedy allowed action on
  /// Values (ties to the lowest index); draws as SelectEpsilonGreedy.
  int Select(const TabularQ& learner, int state, const ActionMask& allowed, double epsilon,
             RandomStream& random) const;

 private:
  std::shared_ptr<const ExpertSnapshot> expert_;
  double beta_;
};

}  // namespace headstart::learn
