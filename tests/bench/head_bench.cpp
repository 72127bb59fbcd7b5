// Head actuation: decisions per second of each agent in the full task (physics, camera, filters,
// Fourier, or the baselines' filter predictions), and the parts alone, to see where the time of a
// decision goes.

#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>
#include <utility>
#include <vector>

#include "agents/head_agents.hpp"
#include "tasks/head_actuation.hpp"

namespace headstart {
namespace {

std::shared_ptr<const sim::WorldSpec> Spec() {
  static const auto spec = std::make_shared<const sim::WorldSpec>(
      sim::DefaultWorldSpec(std::string(HEADSTART_SOURCE_DIR) + "/assets"));
  return spec;
}

constexpr int kDecisionsPerEpisode = 20;

// One decision per iteration: choose, look (physics, camera, filters), learn. A fresh episode at a
// kidnapped position every 20 decisions, as in the test; building it is not timed. After each
// decision (not timed either) a standing humanoid's world, as in BM_HeadWorldStep, takes as many
// physics steps as the decision did, on a clock of its own: decision_per_physics, the decision's
// time over those steps' time, compares the two in the same seconds of a shared machine.
void BM_HeadDecision(benchmark::State& state) {
  agents::HeadAgentParams params;
  params.kind = static_cast<agents::HeadAgentKind>(state.range(0));
  agents::HeadAgent agent(params);
  const tasks::HeadTaskParams task;
  const auto positions = tasks::KidnappedPositions(Spec()->field, 1, 0, 15);
  std::unique_ptr<tasks::HeadEpisode> episode;
  RandomStream random(1);
  sim::WorldStart standing;
  standing.robots.resize(1);  // the humanoid alone
  sim::World twin(Spec(), standing, 1);
  std::int64_t decisions = 0, steps = 0, n = 0;
  double decision_seconds = 0.0, physics_seconds = 0.0;
  using Clock = std::chrono::steady_clock;
  for (auto _ : state) {
    if (n % kDecisionsPerEpisode == 0) {
      state.PauseTiming();
      if (episode) steps += episode->stats().physics_steps;
      episode = std::make_unique<tasks::HeadEpisode>(
          Spec(), task, positions[static_cast<std::size_t>((n / kDecisionsPerEpisode) % 15)],
          static_cast<std::uint64_t>(n));
      state.ResumeTiming();
    }
    const std::int64_t steps_before = episode->stats().physics_steps;
    const Clock::time_point start = Clock::now();
    const VecX s = episode->state();
    const int a = agent.Choose(s, episode->belief(), episode->allowed(), false, random);
    const double r = episode->Act(a);
    agent.Learn(s, a, r, episode->state(), episode->allowed());
    const Clock::time_point decided = Clock::now();
    state.PauseTiming();
    const Clock::time_point twin_start = Clock::now();
    for (std::int64_t k = steps_before; k < episode->stats().physics_steps; ++k) twin.Step();
    physics_seconds += std::chrono::duration<double>(Clock::now() - twin_start).count();
    decision_seconds += std::chrono::duration<double>(decided - start).count();
    state.ResumeTiming();
    ++decisions;
    ++n;
  }
  steps += episode ? episode->stats().physics_steps : 0;
  state.SetItemsProcessed(decisions);
  state.counters["steps_per_decision"] =
      static_cast<double>(steps) / static_cast<double>(decisions);
  state.counters["decision_per_physics"] =
      physics_seconds > 0.0 ? decision_seconds / physics_seconds : 0.0;
  state.SetLabel(agents::HeadAgentName(params.kind));
}
BENCHMARK(BM_HeadDecision)
    ->DenseRange(0, 5)
    ->ArgName("agent")
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

// The learning part alone (Fourier features, Q values, T' novelty and updates), no physics.
void BM_HeadAgentOnly(benchmark::State& state) {
  agents::HeadAgentParams params;
  params.kind = static_cast<agents::HeadAgentKind>(state.range(0));
  agents::HeadAgent agent(params);
  RandomStream noise(2), random(3);
  std::vector<VecX> states(64, VecX(10));
  for (auto& s : states)
    for (int i = 0; i < 10; ++i) s[i] = noise.Uniform(0, 10);
  const learn::ActionMask all = learn::AllowAll(5);
  std::size_t k = 0;
  for (auto _ : state) {
    const VecX& s = states[k % 64];
    const int a = agent.Choose(s, all, false, random);
    benchmark::DoNotOptimize(agent.Learn(s, a, 0.5, states[(k + 1) % 64], all));
    ++k;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(k));
  state.SetLabel(agents::HeadAgentName(params.kind));
}
BENCHMARK(BM_HeadAgentOnly)->DenseRange(0, 3)->ArgName("agent");

// The decision of a farm-side baseline alone (rules: thresholds; infogain: five predicted UKF
// updates), no physics: on the beliefs met along kidnapped-robot episodes (lost at first, then
// localised), recorded once and not timed.
void BM_HeadBaselineOnly(benchmark::State& state) {
  agents::HeadAgentParams params;
  params.kind = static_cast<agents::HeadAgentKind>(state.range(0));
  agents::HeadAgent agent(params);
  const tasks::HeadTaskParams task;
  const auto positions = tasks::KidnappedPositions(Spec()->field, 1, 0, 4);
  std::vector<std::unique_ptr<tasks::HeadEpisode>> episodes;
  std::vector<std::pair<tasks::HeadBelief, learn::ActionMask>> beliefs;
  RandomStream random(3);
  for (std::size_t p = 0; p < positions.size(); ++p) {
    // Several live episodes hold beliefs after 0, 1, 2, 4 and 8 decisions of the infogain agent.
    for (const int decisions : {0, 1, 2, 4, 8}) {
      episodes.push_back(std::make_unique<tasks::HeadEpisode>(Spec(), task, positions[p], p + 1));
      tasks::HeadEpisode& e = *episodes.back();
      agents::HeadAgentParams infogain;
      infogain.kind = agents::HeadAgentKind::kInfogain;
      agents::HeadAgent driver(infogain);
      for (int d = 0; d < decisions; ++d)
        e.Act(driver.Choose(e.state(), e.belief(), e.allowed(), false, random));
      beliefs.emplace_back(e.belief(), e.allowed());
    }
  }
  const VecX unused = VecX::Zero(tasks::kHeadStateDims);
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& [belief, allowed] = beliefs[k % beliefs.size()];
    benchmark::DoNotOptimize(agent.Choose(unused, belief, allowed, false, random));
    ++k;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(k));
  state.SetLabel(agents::HeadAgentName(params.kind));
}
BENCHMARK(BM_HeadBaselineOnly)->DenseRange(4, 5)->ArgName("agent")->Unit(benchmark::kMicrosecond);

// One physics step of the humanoid-only world with a standing robot and a resting ball.
void BM_HeadWorldStep(benchmark::State& state) {
  sim::WorldStart start;
  if (state.range(0) == 0) start.robots.resize(1);  // the humanoid alone
  sim::World world(Spec(), start, 1);
  for (auto _ : state) world.Step();
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_HeadWorldStep)->Arg(0)->Arg(1)->ArgName("opponent");

// One camera frame (ray tests, noise) of the humanoid looking at goal B.
void BM_HeadCapture(benchmark::State& state) {
  sim::WorldStart start;
  start.robots.resize(1);  // the humanoid alone
  start.robots[0].pose = {0.0, 0.0, 0.0};
  sim::World world(Spec(), start, 1);
  world.SetHeadTarget(sim::RobotKind::kHumanoid, 0.3, 0.1);
  world.Advance(1.0);
  for (auto _ : state) benchmark::DoNotOptimize(world.Capture(sim::RobotKind::kHumanoid));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_HeadCapture);

// Building the fresh world and filters of one episode.
void BM_HeadEpisodeBuild(benchmark::State& state) {
  const tasks::HeadTaskParams task;
  const auto positions = tasks::KidnappedPositions(Spec()->field, 1, 0, 1);
  for (auto _ : state) {
    tasks::HeadEpisode episode(Spec(), task, positions[0], 1);
    benchmark::DoNotOptimize(episode.state());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_HeadEpisodeBuild)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace headstart

BENCHMARK_MAIN();
