// The hand-coded dribbling expert scores from a large share of easy starts (measured: 45-65% for
// the RoboSapien; the humanoid's alternating head view is not yet good enough to test), with either
// action set, and its off-policy Qhat ranks the behaviour's own actions first in the states it
// visits.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "agents/dribble_agents.hpp"
#include "core/random.hpp"
#include "sim/world.hpp"
#include "tasks/episode_loop.hpp"

namespace headstart::agents {
namespace {

std::shared_ptr<const sim::WorldSpec> Spec() {
  static const auto spec = std::make_shared<const sim::WorldSpec>(
      sim::DefaultWorldSpec(std::string(HEADSTART_SOURCE_DIR) + "/assets"));
  return spec;
}

struct Outcome {
  int goals = 0;
  int episodes = 0;
  double seconds = 0.0;
};

Outcome RunFsm(tasks::DribbleSpec spec, int episodes, std::uint64_t seed,
               FsmExpert* keep = nullptr) {
  const tasks::DribbleEncoding encoding(spec);
  FsmExpert fsm(spec, encoding.states(), DribbleLearningParams{}, 0.0, FsmValues::kOnPolicy);
  FsmExpert& agent = keep ? *keep : fsm;
  agent.SetGreedy(keep == nullptr);
  Outcome out;
  // Learning runs train on the learners' starts, greedy runs test on them.
  tasks::DribbleEnv env(Spec(), spec, {keep != nullptr ? episodes : 0, false});
  for (int e = 0; e < episodes; ++e) {
    tasks::AgentSlot slot{
        &agent, RandomStream(DeriveSeed(seed, "fsm-test", 0, static_cast<std::uint64_t>(e)))};
    const tasks::EpisodeRecord r =
        tasks::RunEpisode(env, {seed, 0, e}, {&slot, 1}, keep != nullptr);
    out.goals += static_cast<int>(r.goals);
    out.seconds += r.sim_seconds;
    ++out.episodes;
  }
  return out;
}

struct Case {
  sim::RobotKind robot;
  tasks::DribbleActionSet actions;
  tasks::DribbleStarts starts;
  int episodes;
  int min_goals;
};

class FsmScores : public ::testing::TestWithParam<Case> {};

TEST_P(FsmScores, FromMostStarts) {
  const Case c = GetParam();
  tasks::DribbleSpec spec;
  spec.robot = c.robot;
  spec.action_set = c.actions;
  spec.starts = c.starts;
  const auto t0 = std::chrono::steady_clock::now();
  const Outcome out = RunFsm(spec, c.episodes, 11);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("robot %s actions %d starts %d: %d/%d goals, mean %.1f sim s, %.1f episodes/s\n",
              sim::RobotName(c.robot).c_str(), static_cast<int>(c.actions),
              static_cast<int>(c.starts), out.goals, out.episodes, out.seconds / out.episodes,
              out.episodes / wall);
  EXPECT_GE(out.goals, c.min_goals);
}

INSTANTIATE_TEST_SUITE_P(
    Dribble, FsmScores,
    ::testing::Values(Case{sim::RobotKind::kRoboSapien, tasks::DribbleActionSet::kPrimitive,
                           tasks::DribbleStarts::kEasy, 20, 8},
                      Case{sim::RobotKind::kRoboSapien, tasks::DribbleActionSet::kMacro,
                           tasks::DribbleStarts::kEasy, 20, 8},
                      Case{sim::RobotKind::kRoboSapien, tasks::DribbleActionSet::kPrimitive,
                           tasks::DribbleStarts::kAttackingHalf, 30, 1}));

TEST(FsmExpert, OffPolicyQhatPrefersItsOwnActions) {
  tasks::DribbleSpec spec;
  spec.starts = tasks::DribbleStarts::kEasy;
  const tasks::DribbleEncoding encoding(spec);
  DribbleLearningParams params;
  params.epsilon = learn::Schedule::Constant(0.0);
  FsmExpert fsm(spec, encoding.states(), params, 0.0, FsmValues::kOffPolicy);
  RunFsm(spec, 15, 5, &fsm);
  // Without exploration only the FSM's actions get values: in the states it visited often and
  // scored from, the greedy action of its Qhat is one the FSM took.
  int checked = 0;
  for (int s = 0; s < encoding.states(); ++s) {
    if (fsm.table().StateVisits(s) < 20) continue;
    const int best = fsm.table().ArgMax(s, learn::AllowAll(fsm.table().actions()));
    if (fsm.table().Value(s, best) <= 0.0) continue;  // no goal reached from here yet: all ties
    EXPECT_GT(fsm.table().PairVisits(s, best), 0) << "state " << s;
    ++checked;
  }
  EXPECT_GT(checked, 0);
}

// Q^FSM: the target of a step bootstraps on the action the FSM takes in the next state, not on the
// best-valued one; off-policy values bootstrap on the maximum. A one-step check with alpha = 1.
TEST(FsmExpert, OnPolicyTargetBootstrapsOnTheFsmsOwnNextChoice) {
  tasks::DribbleSpec spec;
  const tasks::DribbleEncoding encoding(spec);
  DribbleLearningParams params;
  params.gamma = 0.5;
  params.alpha = learn::Schedule::Constant(1.0);
  // Ball far ahead, goal visible: the FSM is not yet dribbling and walks to get behind the ball.
  tasks::DribbleObservation far;
  far.ball_range_m = 3.0;
  far.ball_bearing_rad = 0.0;
  far.goal_range_m = 4.0;
  far.goal_bearing_rad = 0.0;
  tasks::Observation before, after;
  before.state_index = 0;
  after.state_index = 1;
  before.raw = after.raw = tasks::DribbleRaw(far);
  for (const FsmValues values : {FsmValues::kOnPolicy, FsmValues::kOffPolicy}) {
    FsmExpert fsm(spec, encoding.states(), params, 0.0, values);
    const int choice = fsm.ChoiceAt(far);
    EXPECT_EQ(fsm.ChoiceAt(far), choice) << "ChoiceAt must not advance the mode";
    const int actions = fsm.table().actions();
    const int other = (choice + 1) % actions;
    Eigen::MatrixXd q = Eigen::MatrixXd::Zero(encoding.states(), actions);
    q(1, choice) = 0.2;  // what the FSM's own next step is worth
    q(1, other) = 0.8;   // a better action it would not take
    fsm.SetTable(learn::TabularQ(q, std::vector<std::int64_t>(encoding.states(), 0),
                                 std::vector<std::int64_t>(q.size(), 0)));
    tasks::Action action;
    action.index = other;
    fsm.Learn(tasks::Transition{before, action, 0.1, after, false, false});
    const double expected = values == FsmValues::kOnPolicy ? 0.1 + 0.5 * 0.2 : 0.1 + 0.5 * 0.8;
    EXPECT_DOUBLE_EQ(fsm.table().Value(0, other), expected);
    // A terminal step reads no next action.
    fsm.Learn(tasks::Transition{before, action, 1.0, after, true, false});
    EXPECT_DOUBLE_EQ(fsm.table().Value(0, other), 1.0);
  }
}

// The evaluation plays of a tabular agent: its table's greedy action, or uniform actions.
TEST(FsmExpert, TableGreedyAndUniformPlayIgnoreTheBehaviour) {
  tasks::DribbleSpec spec;
  const tasks::DribbleEncoding encoding(spec);
  FsmExpert fsm(spec, encoding.states(), DribbleLearningParams{}, 0.0, FsmValues::kOnPolicy);
  tasks::DribbleObservation far;
  far.ball_range_m = 3.0;
  far.ball_bearing_rad = 0.0;
  far.goal_range_m = 4.0;
  far.goal_bearing_rad = 0.0;
  tasks::Observation o;
  o.state_index = 2;
  o.raw = tasks::DribbleRaw(far);
  const int choice = fsm.ChoiceAt(far);
  const int actions = fsm.table().actions();
  const int best = (choice + 2) % actions;
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(encoding.states(), actions);
  q(2, best) = 1.0;
  fsm.SetTable(learn::TabularQ(q, std::vector<std::int64_t>(encoding.states(), 0),
                               std::vector<std::int64_t>(q.size(), 0)));
  fsm.SetGreedy(true);
  RandomStream random(7);
  EXPECT_EQ(fsm.Act(o, random).index, choice);
  fsm.SetPlay(DribblePlay::kTableGreedy);
  EXPECT_EQ(fsm.Act(o, random).index, best);
  fsm.SetPlay(DribblePlay::kUniform);
  std::vector<int> seen(static_cast<std::size_t>(actions), 0);
  for (int i = 0; i < 200; ++i) ++seen[static_cast<std::size_t>(fsm.Act(o, random).index)];
  for (int a = 0; a < actions; ++a) EXPECT_GT(seen[static_cast<std::size_t>(a)], 10) << a;
}

}  // namespace
}  // namespace headstart::agents
