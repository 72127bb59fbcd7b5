// The expert snapshot is one immutable object shared by every learner; learners never change it.
// The imitative learner follows the expert in unvisited states and its expert weight fades with
// its own visits; q-init starts from Qhat.

#include <gtest/gtest.h>

#include <type_traits>

#include "agents/dribble_agents.hpp"
#include "core/error.hpp"

namespace headstart::agents {
namespace {

std::shared_ptr<const learn::ExpertSnapshot> MakeExpert() {
  MatX q = MatX::Zero(4, 3);
  q(0, 2) = 1.0;  // the expert prefers action 2 in state 0
  q(1, 1) = 0.5;
  return std::make_shared<const learn::ExpertSnapshot>(q, std::vector<std::int64_t>{50, 10, 0, 0});
}

DribbleLearningParams Greedy() {
  DribbleLearningParams p;
  p.epsilon = learn::Schedule::Constant(0.0);
  p.alpha = learn::Schedule::Constant(0.5);
  return p;
}

TEST(ExpertSnapshot, HasNoMutatingAccess) {
  // The values are reachable only through const references.
  static_assert(
      std::is_same_v<decltype(std::declval<const learn::ExpertSnapshot&>().values()), const MatX&>);
  static_assert(!std::is_assignable_v<learn::ExpertSnapshot&, const learn::ExpertSnapshot&>);
}

TEST(ExpertSnapshot, SharedAndUnchangedByLearning) {
  const auto expert = MakeExpert();
  const MatX before = expert->values();
  const std::vector<std::int64_t> visits_before = expert->state_visits();
  ImitativeLearner a(expert, 0.5, Greedy());
  ImitativeLearner b(expert, 1.0, Greedy());
  QLearner qinit(*expert, Greedy());
  EXPECT_EQ(&a.policy().expert(), expert.get());
  EXPECT_EQ(&b.policy().expert(), expert.get());
  RandomStream random(1);
  tasks::DribbleObservation o;
  for (int i = 0; i < 200; ++i) {
    for (TabularDribbleAgent* agent : std::initializer_list<TabularDribbleAgent*>{&a, &b, &qinit}) {
      const int s = i % 4;
      const int action = agent->Decide(s, o, random);
      agent->Learn({s, action, -1.0, (s + 1) % 4, s == 3});
    }
  }
  EXPECT_EQ(expert->values(), before);
  EXPECT_EQ(expert->state_visits(), visits_before);
  EXPECT_NE(qinit.table().values(), before);  // the learner's own copy moved
}

TEST(ImitativeLearner, FollowsTheExpertInNewStatesThenItsOwnValues) {
  const auto expert = MakeExpert();
  ImitativeLearner learner(expert, 1.0, Greedy());
  RandomStream random(2);
  tasks::DribbleObservation o;
  EXPECT_EQ(learner.Decide(0, o, random), 2);
  EXPECT_DOUBLE_EQ(learner.LastExpertWeight(), 1.0);
  // Action 2 in state 0 keeps failing; the learner's own visits outgrow beta chat = 50.
  double last_weight = 1.0;
  for (int i = 0; i < 400; ++i) {
    learner.Learn({0, 2, -1.0, 0, true});
    learner.Decide(0, o, random);
    EXPECT_LE(learner.LastExpertWeight(), last_weight);
    last_weight = learner.LastExpertWeight();
  }
  EXPECT_LT(last_weight, 0.15);
  EXPECT_NE(learner.Decide(0, o, random), 2);  // its own experience now outweighs the expert
}

TEST(QLearner, QInitStartsFromQhatWithZeroCounters) {
  const auto expert = MakeExpert();
  QLearner learner(*expert, Greedy());
  EXPECT_EQ(learner.table().values(), expert->values());
  for (int s = 0; s < 4; ++s) EXPECT_EQ(learner.table().StateVisits(s), 0);
  RandomStream random(3);
  EXPECT_EQ(learner.Decide(0, tasks::DribbleObservation{}, random), 2);
}

TEST(TabularDribbleAgent, SetTableRejectsAnotherShape) {
  QLearner learner(4, 3, Greedy());
  EXPECT_THROW(learner.SetTable(learn::TabularQ(5, 3)), InputError);
}

TEST(TabularDribbleAgent, SchedulesFollowTheEpisode) {
  DribbleLearningParams p;
  p.epsilon = learn::Schedule::Linear(0.5, 0.1, 100);
  QLearner learner(4, 3, p);
  learner.SetEpisode(0);
  EXPECT_DOUBLE_EQ(learner.Epsilon(), 0.5);
  learner.SetEpisode(100);
  EXPECT_DOUBLE_EQ(learner.Epsilon(), 0.1);
  learner.SetGreedy(true);
  EXPECT_DOUBLE_EQ(learner.Epsilon(), 0.0);
}

}  // namespace
}  // namespace headstart::agents
