// The step interface and the one episode loop: every task runs through tasks::RunEpisode; an
// observer sees decisions (and frames and physics steps when it asks) without changing the
// episode; worlds hold extra robots with their own beliefs.

#include "tasks/episode_loop.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "agents/dribble_agents.hpp"
#include "agents/head_agents.hpp"
#include "agents/scripted_agents.hpp"
#include "core/error.hpp"
#include "tasks/dribble.hpp"
#include "tasks/filter_tuning.hpp"
#include "tasks/head_actuation.hpp"
#include "tasks/scripted_play.hpp"
#include "tasks/snapshot.hpp"

namespace headstart::tasks {
namespace {

std::shared_ptr<const sim::WorldSpec> Spec() {
  static const auto spec = std::make_shared<const sim::WorldSpec>(
      sim::DefaultWorldSpec(std::string(HEADSTART_SOURCE_DIR) + "/assets"));
  return spec;
}

// Two RoboSapiens and a humanoid: the scripted pair plus one extra robot.
std::shared_ptr<const sim::WorldSpec> ThreeRobotSpec() {
  auto spec = std::make_shared<sim::WorldSpec>(*Spec());
  spec->extra_robots = {{sim::RobotKind::kRoboSapien, {1.5, -1.0, kPi}, 1}};
  return spec;
}

class Counter final : public EpisodeObserver {
 public:
  explicit Counter(bool want_frames) : want_frames_(want_frames) {}
  bool WantsFrames() const override { return want_frames_; }
  void OnSnapshot(const Snapshot& s) override {
    (s.decision_point ? decisions : frames) += 1;
    last = s;
  }
  int decisions = 0, frames = 0;
  Snapshot last;

 private:
  bool want_frames_;
};

// An observer that is attached but asks for nothing.
class Idle final : public EpisodeObserver {
 public:
  bool WantsDecisions() const override { return false; }
  void OnSnapshot(const Snapshot&) override { ++calls; }
  int calls = 0;
};

void ExpectSameRecord(const EpisodeRecord& a, const EpisodeRecord& b) {
  EXPECT_EQ(a.decisions, b.decisions);
  EXPECT_EQ(a.return_value, b.return_value);
  ASSERT_EQ(a.measurements.size(), b.measurements.size());
  for (std::size_t i = 0; i < a.measurements.size(); ++i) {
    EXPECT_EQ(a.measurements[i].first, b.measurements[i].first);
    if (!std::isnan(a.measurements[i].second)) {
      EXPECT_EQ(a.measurements[i].second, b.measurements[i].second) << a.measurements[i].first;
    }
  }
}

TEST(EpisodeLoop, ScriptedPlayWithThreeRobotsHasPerRobotColumnsAndSnapshots) {
  const auto world = ThreeRobotSpec();
  ScriptedPlaySpec spec;
  spec.episode_seconds = 3.0;
  ScriptedPlayEnv env(world, spec);
  agents::ScriptedAgent agent(ScriptedBehaviour::kWander, world->field,
                              ScriptedPlayEnv::RobotCount(*world));
  std::vector<AgentSlot> slots(3);
  for (AgentSlot& slot : slots) slot.agent = &agent;
  const EpisodeRecord plain = RunEpisode(env, {5, 0, 2}, slots, false);
  EXPECT_EQ(env.controlled(), 3);
  EXPECT_GE(plain.decisions, 14);  // 3 s at 5 Hz, checked once per camera frame
  EXPECT_LE(plain.decisions, 15);
  const auto column = [&](const std::string& name) {
    for (const auto& [n, v] : plain.measurements)
      if (n == name) return v;
    ADD_FAILURE() << "no column " << name;
    return std::nan("");
  };
  EXPECT_GT(column("robosapien2_walked_m"), 0.05);
  EXPECT_GE(column("robosapien2_grid_error_m"), 0.0);
  EXPECT_GT(column("robosapien2_grid_entropy_nats"), 0.0);
  EXPECT_GE(column("humanoid_walked_m"),
            0.0);  // it may spend 3 s turning toward its first waypoint

  Counter counter(true);
  env.SetObserver(&counter);
  const EpisodeRecord watched = RunEpisode(env, {5, 0, 2}, slots, false);
  ExpectSameRecord(plain, watched);                   // watching changes nothing
  EXPECT_EQ(counter.decisions, plain.decisions + 1);  // the reset and every step
  EXPECT_NEAR(counter.frames, 90, 1);                 // 30 Hz camera frames over 3 s
  const Snapshot& s = counter.last;
  ASSERT_EQ(s.robots.size(), 3u);
  EXPECT_TRUE(s.truncated);
  EXPECT_EQ(s.robots[2].label, "robosapien2");
  EXPECT_TRUE(s.robots[0].has_pose_belief && s.robots[0].has_ball_belief);
  EXPECT_EQ(static_cast<int>(s.robots[2].grid_probabilities.size()),
            s.robots[2].grid_cells_x * s.robots[2].grid_cells_y * s.robots[2].grid_heading_bins);
  EXPECT_TRUE(s.robots[1].controlled);
  EXPECT_TRUE(std::isfinite(s.robots[1].action.values[0]));
  EXPECT_NEAR(s.time_s, 3.0, 0.05);
  env.SetObserver(nullptr);
}

// Counts physics-step snapshots and checks that they come one per step, in order.
class StepCounter final : public EpisodeObserver {
 public:
  bool WantsPhysicsSteps() const override { return true; }
  void OnSnapshot(const Snapshot& s) override {
    if (!s.physics_step) {
      decisions += s.decision_point ? 1 : 0;
      return;
    }
    EXPECT_EQ(s.physics_steps, last_step + 1);
    EXPECT_EQ(s.decision, -1);
    EXPECT_FALSE(s.robots.empty());
    last_step = s.physics_steps;
    ++steps;
  }
  std::int64_t steps = 0, last_step = 0;
  int decisions = 0;
};

TEST(EpisodeLoop, AnObserverAsksForEveryPhysicsStepWithoutChangingTheEpisode) {
  const auto world = ThreeRobotSpec();
  ScriptedPlaySpec spec;
  spec.episode_seconds = 2.0;
  ScriptedPlayEnv env(world, spec);
  agents::ScriptedAgent agent(ScriptedBehaviour::kChase, world->field,
                              ScriptedPlayEnv::RobotCount(*world));
  std::vector<AgentSlot> slots(3);
  for (AgentSlot& slot : slots) slot.agent = &agent;
  const EpisodeRecord plain = RunEpisode(env, {9, 0, 1}, slots, false);
  StepCounter counter;
  env.SetObserver(&counter);
  const EpisodeRecord watched = RunEpisode(env, {9, 0, 1}, slots, false);
  env.SetObserver(nullptr);
  ExpectSameRecord(plain, watched);
  EXPECT_EQ(counter.steps, env.world().steps());  // every step, from the first
  EXPECT_EQ(counter.steps, 480);                  // 2 s at 240 Hz
  EXPECT_EQ(counter.decisions, plain.decisions + 1);
  // Detached, the next episode's world is not hooked.
  RunEpisode(env, {9, 0, 1}, slots, false);
  EXPECT_EQ(counter.steps, 480);
}

TEST(EpisodeLoop, HeadEpisodeThroughTheLoopRecordsQValuesAndNovelty) {
  HeadTaskParams params;
  params.pose_filter = PoseFilterParamsFor(Spec()->humanoid);
  params.ball_filter = BallFilterParamsFor(*Spec());
  HeadSchedule schedule;
  schedule.soccer_episodes = 1;
  schedule.soccer_decisions = 4;
  schedule.fixed_episodes = 0;
  schedule.test_positions = 1;
  schedule.test_decisions = 3;
  HeadEnv env(Spec(), params, schedule);
  agents::HeadAgentParams agent_params;
  agent_params.kind = agents::HeadAgentKind::kCombined;
  agent_params.order = 3;
  agents::HeadAgent a(agent_params), b(agent_params);
  Counter counter(false);
  Idle idle;
  for (std::int64_t episode = 0; episode < schedule.total(); ++episode) {
    AgentSlot slot_a{&a, RandomStream(episode)}, slot_b{&b, RandomStream(episode)};
    a.SetTraining(schedule.training(episode));
    b.SetTraining(schedule.training(episode));
    env.SetObserver(&idle);
    const EpisodeRecord ra = RunEpisode(env, {3, 1, episode}, {&slot_a, 1}, true);
    env.SetObserver(&counter);
    const EpisodeRecord rb = RunEpisode(env, {3, 1, episode}, {&slot_b, 1}, true);
    ExpectSameRecord(ra, rb);
    EXPECT_EQ(ra.phase, episode == 0 ? "train" : "test");
    EXPECT_EQ(env.decision_rewards().size(), static_cast<std::size_t>(episode == 0 ? 4 : 3));
  }
  EXPECT_EQ(idle.calls, 0);
  EXPECT_EQ(counter.decisions, 4 + 1 + 3 + 1);
  EXPECT_EQ(counter.last.robots.size(), 1u);
  EXPECT_EQ(counter.last.robots[0].agent.q_values.size(), 5u);
  EXPECT_FALSE(std::isnan(counter.last.robots[0].agent.novelty));
  EXPECT_TRUE(counter.last.robots[0].has_pose_belief);
  EXPECT_GE(counter.last.robots[0].action.index, 0);
}

TEST(EpisodeLoop, DribbleEnvTerminatesOrTruncatesAndNamesItsSpaces) {
  DribbleSpec spec;
  spec.episode_seconds = 4.0;
  DribbleEnv env(Spec(), spec, {1, true});
  EXPECT_EQ(env.spec().action_names.size(), 5u);
  EXPECT_EQ(env.spec().states, DribbleEncoding(spec).states());
  agents::FsmExpert fsm(spec, env.spec().states, agents::DribbleLearningParams{}, 0.0,
                        agents::FsmValues::kOnPolicy);
  AgentSlot slot{&fsm, RandomStream(1)};
  const EpisodeRecord train = RunEpisode(env, {1, 0, 0}, {&slot, 1}, true);
  EXPECT_EQ(train.phase, "train");
  EXPECT_TRUE(env.done());
  EXPECT_NE(env.outcome().terminal, env.outcome().truncated);
  // The agent's column after the task's, then where the ball ended.
  const std::size_t m = train.measurements.size();
  ASSERT_GE(m, 3u);
  EXPECT_EQ(train.measurements[m - 3].first, "expert_weight_mean");
  EXPECT_EQ(train.measurements[m - 2].first, "ball_final_x_m");
  EXPECT_EQ(train.measurements[m - 1].first, "ball_final_y_m");
  const EpisodeRecord test = RunEpisode(env, {1, 0, 1}, {&slot, 1}, false);
  EXPECT_EQ(test.phase, "test");
  // One agent for a one-robot task.
  std::vector<AgentSlot> two(2);
  two[0].agent = two[1].agent = &fsm;
  EXPECT_THROW(RunEpisode(env, {1, 0, 0}, two, false), InternalError);
}

}  // namespace
}  // namespace headstart::tasks

namespace headstart::tasks {
namespace {

// A one-robot env over a real world whose physics is made to diverge (a NaN ball velocity) during
// decision `diverge_at`; it reports the step as the tasks' envs do (terminal and diverged).
class DivergingEnv final : public Env {
 public:
  explicit DivergingEnv(int diverge_at) : diverge_at_(diverge_at) {
    spec_.action_names = {"stay"};
    spec_.states = 4;
    outcome_.rewards = {0.0};
  }
  const EnvSpec& spec() const override { return spec_; }
  void Reset(const EpisodeKey&) override {
    world_ = std::make_unique<sim::World>(Spec(), sim::WorldStart{}, 1);
    decision_ = 0;
    outcome_ = {{0.0}, false, false, false};
    observation_.state_index = 0;
  }
  int controlled() const override { return 1; }
  const Observation& Observe(int) const override { return observation_; }
  const StepOutcome& Step(std::span<const Action>) override {
    ++decision_;
    if (decision_ == diverge_at_) world_->PlaceBall({0.0, 0.0}, {std::nan(""), 0.0});
    world_->Advance(0.1);
    observation_.state_index = decision_ % 4;
    outcome_.rewards[0] = 1.0;
    outcome_.diverged = world_->stats().diverged;
    outcome_.terminal = outcome_.diverged;
    outcome_.truncated = !outcome_.terminal && decision_ >= 10;
    return outcome_;
  }
  const StepOutcome& outcome() const override { return outcome_; }
  EpisodeRecord Finish(const Columns&) override {
    EpisodeRecord r;
    r.decisions = decision_;
    return r;
  }
  const sim::World& world() const override { return *world_; }
  void FillSnapshot(Snapshot&) const override {}

 private:
  int diverge_at_;
  EnvSpec spec_;
  std::unique_ptr<sim::World> world_;
  int decision_ = 0;
  Observation observation_;
  StepOutcome outcome_;
};

class CountingAgent final : public Agent {
 public:
  Action Act(const Observation&, RandomStream&) override { return Action{0, {}}; }
  void Learn(const Transition& t) override { learned.push_back(t.after.state_index); }
  std::vector<int> learned;  // next states of the transitions learned from
};

TEST(EpisodeLoop, NoAgentLearnsFromTheStepInWhichThePhysicsDiverged) {
  DivergingEnv env(3);
  CountingAgent agent;
  AgentSlot slot{&agent, RandomStream(1)};
  const EpisodeRecord record = RunEpisode(env, {1, 0, 0}, {&slot, 1}, /*learn=*/true);
  EXPECT_EQ(record.decisions, 3);  // the divergence ends the episode
  EXPECT_TRUE(env.world().stats().diverged);
  EXPECT_EQ(agent.learned, (std::vector<int>{1, 2}));  // decisions 1 and 2, not 3

  DivergingEnv healthy(100);  // never diverges: every step is learned from, up to the budget
  CountingAgent learner;
  AgentSlot healthy_slot{&learner, RandomStream(1)};
  RunEpisode(healthy, {1, 0, 0}, {&healthy_slot, 1}, true);
  EXPECT_EQ(learner.learned.size(), 10u);
}

}  // namespace
}  // namespace headstart::tasks
