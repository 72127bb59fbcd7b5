// What the episode engine costs on top of the physics it steps. Each task's decision is stood in
// for by an Env with that task's observation shape (head: 10-D state and a 5-action mask; dribble:
// a state index and 4 raw values; scripted play: 3 robots with 5 raw values each) whose Step calls
// World::Step as many times as the task's decision does (head about 110, dribble 120, scripted 48
// at 240 Hz). BM_Engine runs it through tasks::RunEpisode, BM_Direct makes the same World::Step
// calls in a plain loop: their ratio is the engine's per-step overhead. The observer argument
// runs the engine with no observer (0), one attached but idle (1: it asks for nothing), one that
// takes every decision's snapshot (2). BM_LoopOnly is the loop with no physics at all: ns per
// decision of pure engine work.

#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "sim/world.hpp"
#include "tasks/episode_loop.hpp"
#include "tasks/snapshot.hpp"

namespace headstart {
namespace {

std::shared_ptr<const sim::WorldSpec> Spec() {
  static const auto spec = std::make_shared<const sim::WorldSpec>(
      sim::DefaultWorldSpec(std::string(HEADSTART_SOURCE_DIR) + "/assets"));
  return spec;
}

struct Shape {
  int robots;      // controlled robots
  int state_dims;  // continuous state entries
  int raw;         // raw values
  int actions;     // discrete actions (0: continuous)
  int steps;       // World::Step calls per decision
};
constexpr Shape kShapes[] = {{1, 10, 10, 5, 110}, {1, 0, 4, 5, 120}, {3, 0, 5, 0, 48}};
const char* kNames[] = {"head", "dribble", "scripted"};
constexpr int kDecisions = 20;

class StandInEnv final : public tasks::Env {
 public:
  StandInEnv(Shape shape, bool physics) : shape_(shape), physics_(physics) {
    observations_.resize(static_cast<std::size_t>(shape.robots));
    for (int i = 0; i < shape.robots; ++i) {
      tasks::Observation& o = observations_[static_cast<std::size_t>(i)];
      o.robot = i;
      o.state = VecX::Constant(shape.state_dims, 0.5);
      o.raw = VecX::Constant(shape.raw, 1.0);
      o.allowed = learn::ActionMask(static_cast<std::size_t>(shape.actions), true);
    }
    outcome_.rewards.assign(static_cast<std::size_t>(shape.robots), 0.0);
    sim::WorldStart start;
    for (int i = 2; i < shape.robots; ++i)
      start.robots.push_back({sim::RobotKind::kRoboSapien, {0.0, 1.5, 0.0}, 1});
    world_ = std::make_unique<sim::World>(Spec(), start, 1);
  }
  const tasks::EnvSpec& spec() const override { return spec_; }
  void Reset(const tasks::EpisodeKey&) override {
    decisions_ = 0;
    outcome_.truncated = false;
  }
  int controlled() const override { return shape_.robots; }
  const tasks::Observation& Observe(int agent) const override {
    return observations_[static_cast<std::size_t>(agent)];
  }
  const tasks::StepOutcome& Step(std::span<const tasks::Action> actions) override {
    if (physics_) {
      for (int k = 0; k < shape_.steps; ++k) world_->Step();
    }
    for (std::size_t i = 0; i < actions.size(); ++i) {
      observations_[i].state_index = actions[i].index;
      outcome_.rewards[i] = 0.5;
    }
    outcome_.truncated = ++decisions_ >= kDecisions;
    return outcome_;
  }
  const tasks::StepOutcome& outcome() const override { return outcome_; }
  tasks::EpisodeRecord Finish(const tasks::Columns& columns) override {
    tasks::EpisodeRecord record;
    record.decisions = decisions_;
    record.measurements = columns;
    return record;
  }
  const sim::World& world() const override { return *world_; }
  void FillSnapshot(tasks::Snapshot& snapshot) const override {
    tasks::FillWorldSnapshot(*world_, snapshot);
  }
  sim::World& mutable_world() { return *world_; }

 private:
  Shape shape_;
  bool physics_;
  tasks::EnvSpec spec_;
  std::vector<tasks::Observation> observations_;
  tasks::StepOutcome outcome_;
  std::unique_ptr<sim::World> world_;
  int decisions_ = 0;
};

class FirstAction final : public tasks::Agent {
 public:
  tasks::Action Act(const tasks::Observation& o, RandomStream&) override {
    tasks::Action a;
    a.index = o.allowed.empty() ? -1 : 0;
    a.values[0] = o.raw[0];
    return a;
  }
  void Learn(const tasks::Transition& t) override { sum_ += t.reward; }
  double sum_ = 0.0;
};

class Watcher final : public tasks::EpisodeObserver {
 public:
  explicit Watcher(bool active) : active_(active) {}
  bool WantsDecisions() const override { return active_; }
  void OnSnapshot(const tasks::Snapshot& s) override { time_ += s.time_s; }
  double time_ = 0.0;

 private:
  bool active_;
};

void RunEngine(benchmark::State& state, bool physics) {
  const Shape shape = kShapes[state.range(0)];
  StandInEnv env(shape, physics);
  Watcher idle(false), active(true);
  if (state.range(1) == 1) env.SetObserver(&idle);
  if (state.range(1) == 2) env.SetObserver(&active);
  FirstAction agent;
  std::vector<tasks::AgentSlot> slots(static_cast<std::size_t>(shape.robots));
  for (tasks::AgentSlot& slot : slots) slot.agent = &agent;
  std::int64_t episode = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(tasks::RunEpisode(env, {1, 0, episode++}, slots, true).decisions);
  state.SetItemsProcessed(state.iterations() * kDecisions);  // items = decisions
  state.SetLabel(kNames[state.range(0)]);
}

// One episode of kDecisions decisions through the engine, physics included.
void BM_Engine(benchmark::State& state) { RunEngine(state, true); }
BENCHMARK(BM_Engine)
    ->ArgsProduct({{0, 1, 2}, {0, 1, 2}})
    ->ArgNames({"task", "observer"})
    ->Unit(benchmark::kMillisecond);

// The same World::Step calls, directly.
void BM_Direct(benchmark::State& state) {
  const Shape shape = kShapes[state.range(0)];
  StandInEnv env(shape, true);
  sim::World& world = env.mutable_world();
  for (auto _ : state) {
    for (int d = 0; d < kDecisions; ++d) {
      for (int k = 0; k < shape.steps; ++k) world.Step();
    }
  }
  benchmark::DoNotOptimize(world.steps());
  state.SetItemsProcessed(state.iterations() * kDecisions);
  state.SetLabel(kNames[state.range(0)]);
}
BENCHMARK(BM_Direct)->DenseRange(0, 2)->ArgName("task")->Unit(benchmark::kMillisecond);

// The loop alone: ns of engine work per decision.
void BM_LoopOnly(benchmark::State& state) { RunEngine(state, false); }
BENCHMARK(BM_LoopOnly)->ArgsProduct({{0, 1, 2}, {0, 1, 2}})->ArgNames({"task", "observer"});

}  // namespace
}  // namespace headstart

BENCHMARK_MAIN();
