#include "learn/tabular_q.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <type_traits>

#include "core/error.hpp"
#include "core/random.hpp"

namespace headstart::learn {
namespace {

// A deterministic chain 0..4 with actions left (0), right (1), stay (2). Moving right from 3 into 4
// ends the episode with +10; staying in 1 pays +0.2 (a trap for short horizons); every other step
// costs 1. "stay" is not allowed in state 2, so masks matter in the bootstrap.
struct ChainMdp {
  static constexpr int kStates = 5;
  static constexpr int kActions = 3;
  struct Outcome {
    int next;
    double reward;
    bool terminal;
  };
  static Outcome Step(int s, int a) {
    if (a == 1 && s == 3) return {4, 10.0, true};
    if (a == 2 && s == 1) return {1, 0.2, false};
    const int next = a == 0 ? std::max(0, s - 1) : a == 1 ? s + 1 : s;
    return {next, -1.0, false};
  }
  static ActionMask Allowed(int s) { return s == 2 ? ActionMask{true, true, false} : AllowAll(3); }
};

MatX ValueIteration(double gamma) {
  MatX q = MatX::Zero(ChainMdp::kStates, ChainMdp::kActions);
  for (int sweep = 0; sweep < 2000; ++sweep) {
    MatX next = q;
    for (int s = 0; s < 4; ++s) {
      for (int a = 0; a < ChainMdp::kActions; ++a) {
        const auto outcome = ChainMdp::Step(s, a);
        double target = outcome.reward;
        if (!outcome.terminal) {
          double best = -1e300;
          const ActionMask allowed = ChainMdp::Allowed(outcome.next);
          for (int b = 0; b < ChainMdp::kActions; ++b) {
            if (allowed[static_cast<std::size_t>(b)]) best = std::max(best, q(outcome.next, b));
          }
          target += gamma * best;
        }
        next(s, a) = target;
      }
    }
    q = next;
  }
  return q;
}

TEST(TabularQ, QLearningSolvesASmallMdpExactly) {
  for (const double gamma : {0.2, 0.95}) {
    const MatX optimal = ValueIteration(gamma);
    TabularQ q(ChainMdp::kStates, ChainMdp::kActions);
    RandomStream random(17);
    const QLearningParams params{0.5, gamma, StepRule::kConstant};
    for (int n = 0; n < 40000; ++n) {
      const int s = static_cast<int>(random.Index(4));
      const int a = SelectUniform(ChainMdp::Allowed(s), random);
      const auto outcome = ChainMdp::Step(s, a);
      q.Update(s, a, outcome.reward, outcome.next, ChainMdp::Allowed(outcome.next),
               outcome.terminal, params);
    }
    for (int s = 0; s < 4; ++s) {
      const ActionMask allowed = ChainMdp::Allowed(s);
      for (int a = 0; a < ChainMdp::kActions; ++a) {
        if (allowed[static_cast<std::size_t>(a)]) {
          EXPECT_NEAR(q.Value(s, a), optimal(s, a), 1e-9) << "gamma " << gamma << " s " << s;
        }
      }
    }
    // The policies differ: myopic agents stay in the trap, far-sighted ones go for the goal.
    EXPECT_EQ(q.ArgMax(1, AllowAll(3)), gamma == 0.2 ? 2 : 1);
  }
}

TEST(TabularQ, CountsVisitsAndInverseCountStepAverages) {
  TabularQ q(2, 2);
  const QLearningParams params{0.9, 0.0, StepRule::kInverseCount};
  for (const double reward : {1.0, 2.0, 6.0}) q.Update(0, 1, reward, 1, AllowAll(2), true, params);
  EXPECT_DOUBLE_EQ(q.Value(0, 1), 3.0);
  EXPECT_EQ(q.StateVisits(0), 3);
  EXPECT_EQ(q.PairVisits(0, 1), 3);
  EXPECT_EQ(q.PairVisits(0, 0), 0);
  EXPECT_EQ(q.StateVisits(1), 0);
  EXPECT_EQ(q.pair_visits()[1], 3);  // row-major [state * actions + action]
}

TEST(TabularQ, ArgMaxBreaksTiesByLowestIndexAndHonoursTheMask) {
  MatX values(1, 4);
  values << 1.0, 3.0, 3.0, 5.0;
  const TabularQ q = TabularQ::InitialisedFrom(values);
  EXPECT_EQ(q.ArgMax(0, ActionMask{true, true, true, false}), 1);
  EXPECT_EQ(q.ArgMax(0, AllowAll(4)), 3);
  EXPECT_DOUBLE_EQ(q.MaxValue(0, ActionMask{true, false, false, false}), 1.0);
}

TEST(TabularQ, InitialisationCopiesValuesNotCounts) {
  TabularQ expert(3, 2);
  expert.Update(0, 0, 4.0, 0, AllowAll(2), true, {1.0, 0.9, StepRule::kConstant});
  const TabularQ learner = TabularQ::InitialisedFrom(expert.values());
  EXPECT_EQ(learner.values(), expert.values());
  EXPECT_EQ(learner.StateVisits(0), 0);
}

TEST(TabularQ, RestoresFromPlainDataAndRejectsBadShapes) {
  TabularQ q(3, 2, 0.5);
  q.Update(2, 1, 1.0, 0, AllowAll(2), false, {});
  const TabularQ restored(q.values(), q.state_visits(), q.pair_visits());
  EXPECT_EQ(restored.values(), q.values());
  EXPECT_EQ(restored.state_visits(), q.state_visits());
  EXPECT_EQ(restored.pair_visits(), q.pair_visits());
  EXPECT_THROW(TabularQ(MatX::Zero(3, 2), {0, 0}, std::vector<std::int64_t>(6, 0)), InputError);
  EXPECT_THROW(TabularQ(MatX::Zero(3, 2), {0, 0, -1}, std::vector<std::int64_t>(6, 0)), InputError);
  EXPECT_THROW(TabularQ(MatX::Zero(3, 2), {0, 0, 0}, std::vector<std::int64_t>(5, 0)), InputError);
  EXPECT_THROW(TabularQ(0, 2), InternalError);
  EXPECT_THROW(q.Value(3, 0), InternalError);
  EXPECT_THROW(q.Value(0, -1), InternalError);
  EXPECT_THROW(q.Update(0, 0, 0.0, 7, AllowAll(2), false, {}), InternalError);
  EXPECT_THROW(q.SetValues(MatX::Zero(2, 2)), InternalError);
}

TEST(ExpertSnapshot, IsConstSharedAndFrozen) {
  TabularQ expert(2, 2);
  expert.Update(1, 0, 2.0, 0, AllowAll(2), true, {1.0, 0.9, StepRule::kConstant});
  const std::shared_ptr<const ExpertSnapshot> snapshot = ExpertSnapshot::From(expert);
  static_assert(std::is_same_v<decltype(ExpertSnapshot::From(expert)),
                               std::shared_ptr<const ExpertSnapshot>>);
  static_assert(std::is_const_v<std::remove_reference_t<decltype(*snapshot)>>);
  static_assert(!std::is_assignable_v<ExpertSnapshot&, const ExpertSnapshot&>);

  // Two learners hold the same snapshot; the expert learning on does not change it.
  const std::shared_ptr<const ExpertSnapshot> first = snapshot, second = snapshot;
  EXPECT_EQ(snapshot.use_count(), 3);
  EXPECT_EQ(first.get(), second.get());
  expert.Update(1, 0, 100.0, 0, AllowAll(2), true, {1.0, 0.9, StepRule::kConstant});
  EXPECT_DOUBLE_EQ(snapshot->Value(1, 0), 2.0);
  EXPECT_EQ(snapshot->StateVisits(1), 1);
  EXPECT_EQ(snapshot->StateVisits(0), 0);
  EXPECT_THROW(snapshot->Value(2, 0), InternalError);
  EXPECT_THROW(ExpertSnapshot(MatX::Zero(2, 2), {1}), InputError);
}

}  // namespace
}  // namespace headstart::learn
