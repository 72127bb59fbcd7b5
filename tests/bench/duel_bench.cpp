// The cost of one duel decision against one dribble decision: whole episodes (a fresh world each,
// physics at 240 Hz, cameras at 30 Hz, decisions at 2 Hz, 20 s limit) with greedy FSMs, timed per
// decision. A duel decision steps two robots, two cameras, two ego memories and the robot-robot
// contact test; the target is at most 2.2 x a dribble decision (us_per_decision of the two).

#include <benchmark/benchmark.h>

#include <limits>

#include "agents/dribble_agents.hpp"
#include "tasks/duel.hpp"
#include "tasks/episode_loop.hpp"

namespace headstart {
namespace {

std::shared_ptr<const sim::WorldSpec> Spec() {
  static const auto spec = std::make_shared<const sim::WorldSpec>(
      sim::DefaultWorldSpec(std::string(HEADSTART_SOURCE_DIR) + "/assets"));
  return spec;
}

constexpr double kEpisodeSeconds = 20.0;
constexpr std::int64_t kNoTraining = std::numeric_limits<std::int64_t>::max();

void Report(benchmark::State& state, std::int64_t decisions) {
  state.SetItemsProcessed(decisions);  // items = decisions
  state.counters["us_per_decision"] =
      benchmark::Counter(static_cast<double>(decisions) * 1e-6,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_DribbleDecision(benchmark::State& state) {
  tasks::DribbleSpec spec;
  spec.episode_seconds = kEpisodeSeconds;
  spec.starts = tasks::DribbleStarts::kField;
  const tasks::DribbleEncoding encoding(spec);
  agents::FsmExpert fsm(spec, encoding.states(), {}, 0.0, agents::FsmValues::kOffPolicy);
  fsm.SetGreedy(true);
  tasks::DribbleEnv env(Spec(), spec, {kNoTraining, false});
  std::int64_t episode = 0, decisions = 0;
  for (auto _ : state) {
    tasks::AgentSlot slot{&fsm, RandomStream(1)};
    const tasks::EpisodeRecord r = tasks::RunEpisode(env, {1, 0, episode++}, {&slot, 1}, false);
    decisions += r.decisions;
  }
  Report(state, decisions);
}
BENCHMARK(BM_DribbleDecision)->Unit(benchmark::kMillisecond)->MinTime(3.0);

// Arg: the opponent (0 RoboSapien, 1 humanoid).
void BM_DuelDecision(benchmark::State& state) {
  tasks::DuelSpec spec;
  spec.episode_seconds = kEpisodeSeconds;
  spec.robots = {sim::RobotKind::kRoboSapien,
                 state.range(0) == 0 ? sim::RobotKind::kRoboSapien : sim::RobotKind::kHumanoid};
  tasks::DuelEnv env(Spec(), spec, {kNoTraining, false});
  tasks::DribbleSpec opponent = spec.dribble;
  opponent.robot = spec.robots[1];
  agents::FsmExpert fsm0(spec.dribble, env.encoding().states(), {}, 0.0,
                         agents::FsmValues::kOffPolicy);
  agents::FsmExpert fsm1(opponent, env.encoding().states(), {}, 0.0, agents::FsmValues::kOffPolicy);
  fsm0.SetGreedy(true);
  fsm1.SetGreedy(true);
  std::int64_t episode = 0, decisions = 0;
  for (auto _ : state) {
    tasks::AgentSlot slots[2] = {{&fsm0, RandomStream(1)}, {&fsm1, RandomStream(2)}};
    const tasks::EpisodeRecord r = tasks::RunEpisode(env, {1, 0, episode++}, slots, false);
    decisions += r.decisions;
  }
  Report(state, decisions);
}
BENCHMARK(BM_DuelDecision)
    ->Arg(0)
    ->Arg(1)
    ->ArgName("humanoid")
    ->Unit(benchmark::kMillisecond)
    ->MinTime(3.0);

}  // namespace
}  // namespace headstart

BENCHMARK_MAIN();
