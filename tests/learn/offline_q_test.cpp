#include "learn/offline_q.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/error.hpp"

namespace headstart::learn {
namespace {

// A deterministic chain 0 -> 1 -> 2 -> 3 -> goal: action 0 steps right (reward 0, the step out of
// 3 is terminal with reward 1), action 1 stays (reward -0.1), action 2 jumps back to 0 (reward
// 0.05).
constexpr int kStates = 4, kActions = 3;
struct Step {
  int next;  // -1: terminal
  double reward;
};
Step ChainStep(int s, int a) {
  if (a == 0) return s == 3 ? Step{-1, 1.0} : Step{s + 1, 0.0};
  if (a == 1) return {s, -0.1};
  return {0, 0.05};
}

// Value iteration on the true MDP, independent of the code under test.
MatX ValueIteration(double gamma) {
  MatX q = MatX::Zero(kStates, kActions);
  for (int sweep = 0; sweep < 5000; ++sweep) {
    MatX next = q;
    for (int s = 0; s < kStates; ++s) {
      for (int a = 0; a < kActions; ++a) {
        const Step step = ChainStep(s, a);
        next(s, a) = step.reward + (step.next < 0 ? 0.0 : gamma * q.row(step.next).maxCoeff());
      }
    }
    q = next;
  }
  return q;
}

std::vector<Transition> AllChainTransitions(int repeats) {
  std::vector<Transition> transitions;
  for (int r = 0; r < repeats; ++r) {
    for (int s = kStates - 1; s >= 0; --s) {
      for (int a = 0; a < kActions; ++a) {
        const Step step = ChainStep(s, a);
        transitions.push_back({s, a, step.reward, std::max(step.next, 0), step.next < 0});
      }
    }
  }
  return transitions;
}

TEST(OfflineQTest, DeterministicTransitionsGiveValueIteration) {
  for (const double gamma : {0.0, 0.5, 0.9, 0.99}) {
    OfflineQParams params;
    params.gamma = gamma;
    params.tolerance = 1e-12;
    const std::vector<Transition> transitions = AllChainTransitions(2);
    const OfflineQResult result = OfflineQLearning(kStates, kActions, transitions, params);
    const MatX expected = ValueIteration(gamma);
    const double bound = params.tolerance * std::max(1.0, gamma / (1.0 - gamma)) + 1e-12;
    EXPECT_LT((result.values - expected).cwiseAbs().maxCoeff(), bound) << "gamma " << gamma;
    EXPECT_LT(result.largest_change, params.tolerance);
    EXPECT_GE(result.sweeps, gamma == 0.0 ? 1 : 5);
  }
  // The optimum is to walk right: Q(0, right) = gamma^3.
  OfflineQParams params;
  params.gamma = 0.9;
  params.tolerance = 1e-12;
  const OfflineQResult result = OfflineQLearning(kStates, kActions, AllChainTransitions(1), params);
  EXPECT_NEAR(result.values(0, 0), std::pow(0.9, 3), 1e-10);
  EXPECT_NEAR(result.values(3, 0), 1.0, 1e-12);
}

TEST(OfflineQTest, VisitCountsEqualTheTransitions) {
  std::vector<Transition> transitions = AllChainTransitions(3);
  transitions.push_back({2, 1, -0.1, 2, false});
  const OfflineQResult result = OfflineQLearning(kStates, kActions, transitions, {});
  ASSERT_EQ(result.state_visits.size(), static_cast<std::size_t>(kStates));
  ASSERT_EQ(result.pair_visits.size(), static_cast<std::size_t>(kStates * kActions));
  for (int s = 0; s < kStates; ++s) {
    std::int64_t from_s = 0;
    for (const Transition& t : transitions) from_s += t.state == s;
    EXPECT_EQ(result.state_visits[s], from_s) << s;
    for (int a = 0; a < kActions; ++a) {
      std::int64_t pairs = 0;
      for (const Transition& t : transitions) pairs += t.state == s && t.action == a;
      EXPECT_EQ(result.pair_visits[s * kActions + a], pairs) << s << " " << a;
    }
  }
  EXPECT_EQ(result.state_visits[2], 10);
  EXPECT_EQ(result.pair_visits[2 * kActions + 1], 4);
}

TEST(OfflineQTest, StochasticTransitionsUseTheEmpiricalModel) {
  // From state 0 action 0: twice to state 1 (reward 0) and once terminal (reward 3); state 1
  // action 0 is terminal with reward 1. Qhat(0,0) = (0 + 0 + 3) / 3 + gamma * 2/3 * 1.
  const std::vector<Transition> transitions = {
      {0, 0, 0.0, 1, false}, {0, 0, 3.0, 0, true}, {0, 0, 0.0, 1, false}, {1, 0, 1.0, 0, true}};
  OfflineQParams params;
  params.gamma = 0.8;
  const OfflineQResult result = OfflineQLearning(2, 2, transitions, params);
  EXPECT_NEAR(result.values(1, 0), 1.0, 1e-12);
  EXPECT_NEAR(result.values(0, 0), 1.0 + 0.8 * 2.0 / 3.0, 1e-12);
}

TEST(OfflineQTest, UndemonstratedActionsKeepTheirValueAndDoNotBootstrap) {
  // Only action 0 is demonstrated; the unvisited value would dominate the max if it were read.
  const std::vector<Transition> transitions = {
      {0, 0, 0.5, 1, false}, {1, 0, 0.0, 2, false}, {2, 0, 1.0, 0, true}};
  OfflineQParams params;
  params.gamma = 0.5;
  params.unvisited_value = 100.0;
  params.tolerance = 1e-12;
  const OfflineQResult result = OfflineQLearning(4, 2, transitions, params);
  EXPECT_NEAR(result.values(2, 0), 1.0, 1e-12);
  EXPECT_NEAR(result.values(1, 0), 0.5, 1e-12);
  EXPECT_NEAR(result.values(0, 0), 0.75, 1e-12);
  EXPECT_EQ(result.values(0, 1), 100.0);
  EXPECT_EQ(result.values(3, 0), 100.0);  // never visited
  // A truncation into a state without demonstrated actions bootstraps from unvisited_value.
  const std::vector<Transition> truncated = {{0, 0, 0.0, 3, false}};
  EXPECT_NEAR(OfflineQLearning(4, 2, truncated, params).values(0, 0), 50.0, 1e-12);
}

TEST(OfflineQTest, BadInputIsRefused) {
  const OfflineQParams params;
  EXPECT_THROW(OfflineQLearning(0, 2, {}, params), InputError);
  const std::vector<Transition> bad_action = {{0, 2, 0.0, 0, true}};
  EXPECT_THROW(OfflineQLearning(2, 2, bad_action, params), InputError);
  const std::vector<Transition> bad_next = {{0, 0, 0.0, 5, false}};
  EXPECT_THROW(OfflineQLearning(2, 2, bad_next, params), InputError);
  const std::vector<Transition> bad_reward = {{0, 0, NAN, 0, true}};
  EXPECT_THROW(OfflineQLearning(2, 2, bad_reward, params), InputError);
  // gamma = 1 with a rewarded self-loop grows without bound: refused, not an endless loop.
  OfflineQParams undiscounted;
  undiscounted.gamma = 1.0;
  undiscounted.max_sweeps = 1000;
  const std::vector<Transition> loop = {{0, 0, 1.0, 0, false}};
  EXPECT_THROW(OfflineQLearning(1, 1, loop, undiscounted), InputError);
  // No transitions: every value is the unvisited value after one sweep.
  const OfflineQResult empty = OfflineQLearning(2, 2, {}, params);
  EXPECT_EQ(empty.values, MatX::Zero(2, 2));
  EXPECT_EQ(empty.state_visits, (std::vector<std::int64_t>{0, 0}));
}

}  // namespace
}  // namespace headstart::learn
