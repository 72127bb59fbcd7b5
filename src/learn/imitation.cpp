#include "learn/imitation.hpp"

#include <cmath>
#include <string>
#include <utility>

#include "core/error.hpp"

namespace headstart::learn {
namespace {

void CheckBeta(double beta) {
  if (!(beta >= 0.0 && beta <= 1.0)) {
    throw InputError("imitation: beta must be in [0, 1], got " + std::to_string(beta));
  }
}

}  // namespace

double ImitationWeight(double visits, double expert_visits, double beta) {
  CheckBeta(beta);
  if (!(visits >= 0.0) || !(expert_visits >= 0.0)) {
    throw InputError("imitation: visit counts must be >= 0");
  }
  return visits / (1.0 + visits + beta * expert_visits);
}

ImitativePolicy::ImitativePolicy(std::shared_ptr<const ExpertSnapshot> expert, double beta)
    : expert_(std::move(expert)), beta_(beta) {
  if (!expert_) throw InternalError("imitation: no expert snapshot given");
  CheckBeta(beta);
}

double ImitativePolicy::Lambda(const TabularQ& learner, int state) const {
  return ImitationWeight(static_cast<double>(learner.StateVisits(state)),
                         static_cast<double>(expert_->StateVisits(state)), beta_);
}

VecX ImitativePolicy::Values(const TabularQ& learner, int state) const {
  if (learner.states() != expert_->states() || learner.actions() != expert_->actions()) {
    throw InternalError("imitation: the learner's table is " + std::to_string(learner.states()) +
                        " x " + std::to_string(learner.actions()) + " but the expert's is " +
                        std::to_string(expert_->states()) + " x " +
                        std::to_string(expert_->actions()));
  }
  const double lambda = Lambda(learner, state);
  return lambda * learner.Values(state) + (1.0 - lambda) * expert_->values().row(state).transpose();
}

int ImitativePolicy::Select(const TabularQ& learner, int state, const ActionMask& allowed,
                            double epsilon, RandomStream& random) const {
  return SelectEpsilonGreedy(Values(learner, state), allowed, epsilon, random);
}

}  // namespace headstart::learn
