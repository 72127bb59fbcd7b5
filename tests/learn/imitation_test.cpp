#include "learn/imitation.hpp"

#include <gtest/gtest.h>

#include <memory>

#include "core/error.hpp"
#include "core/random.hpp"

namespace headstart::learn {
namespace {

TEST(ImitationWeight, FollowsTheExpertUntilTheLearnerHasItsOwnVisits) {
  EXPECT_EQ(ImitationWeight(0.0, 0.0, 0.5), 0.0);
  EXPECT_EQ(ImitationWeight(0.0, 1000.0, 1.0), 0.0);
  EXPECT_DOUBLE_EQ(ImitationWeight(3.0, 4.0, 0.5), 3.0 / 6.0);
  EXPECT_GT(ImitationWeight(1e6, 10.0, 1.0), 0.9999);
  // beta = 0: the expert's counts do not matter; lambda = c / (1 + c).
  EXPECT_DOUBLE_EQ(ImitationWeight(9.0, 1e9, 0.0), 0.9);
  // More expert experience keeps the learner on the expert longer.
  EXPECT_LT(ImitationWeight(10.0, 100.0, 1.0), ImitationWeight(10.0, 10.0, 1.0));
  EXPECT_THROW(ImitationWeight(1.0, 1.0, 1.5), InputError);
  EXPECT_THROW(ImitationWeight(-1.0, 1.0, 0.5), InputError);
}

// Two states, two actions. The expert prefers action 0 everywhere; the learner's own values
// prefer action 1.
struct Fixture {
  std::shared_ptr<const ExpertSnapshot> expert;
  TabularQ learner{2, 2};

  Fixture() {
    MatX qhat(2, 2);
    qhat << 1.0, 0.0, 1.0, 0.0;
    expert = std::make_shared<const ExpertSnapshot>(qhat, std::vector<std::int64_t>{20, 20});
    MatX own(2, 2);
    own << 0.0, 2.0, 0.0, 2.0;
    learner.SetValues(own);
  }
};

TEST(ImitativePolicy, FollowsTheExpertInUnseenStatesAndItsOwnQAfterManyVisits) {
  Fixture f;
  const ImitativePolicy policy(f.expert, 0.5);
  RandomStream random(3);
  EXPECT_EQ(policy.Lambda(f.learner, 0), 0.0);
  EXPECT_EQ(policy.Values(f.learner, 0), f.expert->values().row(0).transpose());
  for (int n = 0; n < 100; ++n) EXPECT_EQ(policy.Select(f.learner, 0, AllowAll(2), 0.0, random), 0);

  // Visit state 1 often with updates that keep the learner's preference for action 1 (alpha 0
  // counts without changing values).
  const QLearningParams count_only{0.0, 0.9, StepRule::kConstant};
  for (int n = 0; n < 200; ++n) f.learner.Update(1, 1, 0.0, 0, AllowAll(2), true, count_only);
  EXPECT_NEAR(policy.Lambda(f.learner, 1), 200.0 / 211.0, 1e-12);
  for (int n = 0; n < 100; ++n) EXPECT_EQ(policy.Select(f.learner, 1, AllowAll(2), 0.0, random), 1);
  // State 0 is still unseen: still the expert's choice.
  EXPECT_EQ(policy.Select(f.learner, 0, AllowAll(2), 0.0, random), 0);
}

TEST(ImitativePolicy, ExploresOnlyAmongAllowedActions) {
  Fixture f;
  const ImitativePolicy policy(f.expert, 1.0);
  RandomStream random(9);
  for (int n = 0; n < 500; ++n) {
    EXPECT_EQ(policy.Select(f.learner, 0, ActionMask{false, true}, 1.0, random), 1);
  }
}

TEST(ImitativePolicy, SharesTheExpertAndChecksShapes) {
  Fixture f;
  const ImitativePolicy a(f.expert, 0.5), b(f.expert, 0.2);
  EXPECT_EQ(&a.expert(), &b.expert());
  EXPECT_EQ(f.expert.use_count(), 3);
  EXPECT_THROW(ImitativePolicy(nullptr, 0.5), InternalError);
  EXPECT_THROW(ImitativePolicy(f.expert, -0.1), InputError);
  const TabularQ wrong(3, 2);
  EXPECT_THROW(a.Values(wrong, 0), InternalError);
  EXPECT_THROW(a.Values(f.learner, 2), InternalError);
}

}  // namespace
}  // namespace headstart::learn
