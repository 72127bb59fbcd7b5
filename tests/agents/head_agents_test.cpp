// Head agents: rewards per kind (Table 1), the masks they respect, calibration and saved state.

#include "agents/head_agents.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"

namespace headstart::agents {
namespace {

HeadAgentParams Params(HeadAgentKind kind) {
  HeadAgentParams p;
  p.kind = kind;
  p.order = 5;  // small and quick; the paper's 30 is the config default
  return p;
}

VecX State(double value) { return VecX::Constant(10, value); }

TEST(HeadAgents, ParseKnowsEveryAgent) {
  for (const auto& name : HeadAgentNames())
    EXPECT_EQ(HeadAgentName(ParseHeadAgentKind(name)), name);
  EXPECT_THROW(ParseHeadAgentKind("greedy"), InputError);
}

TEST(HeadAgents, EveryAgentChoosesOnlyAllowedActions) {
  const learn::ActionMask allowed = {false, true, false, true, false};
  for (const auto& name : HeadAgentNames()) {
    HeadAgent agent(Params(ParseHeadAgentKind(name)));
    if (agent.reads_filters()) continue;  // the baselines need a belief (head_baselines_test.cpp)
    RandomStream random(3);
    for (int i = 0; i < 50; ++i) {
      const VecX s = State(0.2 * i);
      const int a = agent.Choose(s, allowed, i % 2 == 0, random);
      ASSERT_TRUE(allowed[static_cast<std::size_t>(a)]) << name;
      agent.Learn(s, a, 0.5, State(0.2 * i + 0.1), allowed);
    }
  }
}

TEST(HeadAgents, RewardsFollowTableOne) {
  const VecX s = State(2.0), s2 = State(3.0);
  const learn::ActionMask all = learn::AllowAll(5);
  HeadAgent rl(Params(HeadAgentKind::kRl));
  EXPECT_DOUBLE_EQ(rl.Learn(s, 1, 0.7, s2, all).reward, 0.7);
  EXPECT_TRUE(std::isnan(rl.Learn(s, 1, 0.7, s2, all).novelty));

  HeadAgent motivated(Params(HeadAgentKind::kMotivated));
  const HeadLearnStep m = motivated.Learn(s, 1, 0.7, s2, all);
  // T' starts at zero: the first novelty is ||s'||^2.
  EXPECT_NEAR(m.novelty, s2.squaredNorm(), 1e-9);
  EXPECT_DOUBLE_EQ(m.motivation, learn::Wundt(learn::WundtParams{}, m.novelty));
  EXPECT_DOUBLE_EQ(m.reward, m.motivation);

  HeadAgent combined(Params(HeadAgentKind::kCombined));
  const HeadLearnStep c = combined.Learn(s, 1, 0.7, s2, all);
  EXPECT_DOUBLE_EQ(c.reward, 0.7 + c.motivation - 0.5);

  HeadAgent uniform(Params(HeadAgentKind::kUniform));
  EXPECT_FALSE(uniform.learns());
  EXPECT_EQ(uniform.q_weights().size(), 0);
}

TEST(HeadAgents, NoveltyHabituates) {
  HeadAgent agent(Params(HeadAgentKind::kMotivated));
  const learn::ActionMask all = learn::AllowAll(5);
  const double first = agent.Learn(State(1.0), 2, 0.5, State(4.0), all).novelty;
  double last = first;
  for (int i = 0; i < 30; ++i) last = agent.Learn(State(1.0), 2, 0.5, State(4.0), all).novelty;
  EXPECT_LT(last, 0.1 * first);
}

TEST(HeadAgents, GreedyAgentPrefersTheRewardedAction) {
  HeadAgentParams p = Params(HeadAgentKind::kRl);
  p.gamma = 0.0;
  HeadAgent agent(p);
  const learn::ActionMask all = learn::AllowAll(5);
  for (int i = 0; i < 200; ++i) {
    for (int a = 0; a < 5; ++a) agent.Learn(State(5.0), a, a == 3 ? 1.0 : 0.2, State(5.0), all);
  }
  RandomStream random(1);
  EXPECT_EQ(agent.Choose(State(5.0), all, false, random), 3);
  learn::ActionMask without = all;
  without[3] = false;
  EXPECT_NE(agent.Choose(State(5.0), without, false, random), 3);
}

TEST(HeadAgents, CalibrationSetsN1N2FromTheWarmUpAndRecordsThem) {
  HeadAgentParams p = Params(HeadAgentKind::kCombined);
  p.calibrate = true;
  p.calibration_decisions = 20;
  HeadAgent agent(p);
  const learn::ActionMask all = learn::AllowAll(5);
  RandomStream random(9);
  RandomStream states(4);
  const MatX q_before = agent.q_weights();
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(agent.warming_up());
    VecX s(10), s2(10);
    for (int d = 0; d < 10; ++d) {
      s[d] = states.Uniform(0, 10);
      s2[d] = states.Uniform(0, 10);
    }
    const int a = agent.Choose(s, all, true, random);
    const HeadLearnStep step = agent.Learn(s, a, 0.5, s2, all);
    EXPECT_TRUE(std::isnan(step.motivation));
  }
  EXPECT_FALSE(agent.warming_up());
  EXPECT_TRUE(agent.calibrated());
  EXPECT_EQ(agent.q_weights(), q_before);  // Q does not learn during the warm-up
  ASSERT_EQ(agent.calibration_sample().size(), 20u);
  const std::vector<double> kept(agent.calibration_sample().begin() + 10,
                                 agent.calibration_sample().end());
  EXPECT_DOUBLE_EQ(agent.wundt().n1, learn::Quantile(kept, 0.25));
  EXPECT_DOUBLE_EQ(agent.wundt().n2, learn::Quantile(kept, 0.9));
  EXPECT_NE(agent.wundt().n1, learn::WundtParams{}.n1);
}

TEST(HeadAgents, SaveLoadContinuesIdentically) {
  HeadAgentParams p = Params(HeadAgentKind::kCombined);
  p.calibrate = true;
  p.calibration_decisions = 6;
  HeadAgent a(p), b(p);
  const learn::ActionMask all = learn::AllowAll(5);
  RandomStream ra(2);
  for (int i = 0; i < 10; ++i) a.Learn(State(0.3 * i), i % 5, 0.1 * i, State(0.3 * i + 1), all);
  std::vector<std::pair<std::string, MatX>> saved;
  a.Save(saved);
  b.Load(saved);
  EXPECT_EQ(b.decisions(), a.decisions());
  EXPECT_EQ(b.calibrated(), a.calibrated());
  for (int i = 0; i < 5; ++i) {
    const HeadLearnStep x = a.Learn(State(0.5 * i), 2, 0.4, State(0.5 * i + 2), all);
    const HeadLearnStep y = b.Learn(State(0.5 * i), 2, 0.4, State(0.5 * i + 2), all);
    EXPECT_EQ(x.novelty, y.novelty);
    EXPECT_EQ(x.reward, y.reward);
  }
  EXPECT_EQ(a.q_weights(), b.q_weights());
  HeadAgent rl(Params(HeadAgentKind::kRl));
  EXPECT_THROW(rl.Load({}), InputError);
}

TEST(HeadAgents, BadParamsNameTheKey) {
  HeadAgentParams p = Params(HeadAgentKind::kRl);
  p.gamma = 1.0;
  try {
    HeadAgent agent(p);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("head.gamma"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace headstart::agents
