// Decisions per second of a scripted job (world, cameras, filters, behaviour), one episode per
// iteration, as the farm runs it.

#include <benchmark/benchmark.h>

#include <memory>

#include "agents/scripted_agents.hpp"
#include "sim/world.hpp"
#include "tasks/episode_loop.hpp"
#include "tasks/scripted_play.hpp"

namespace headstart {
namespace {

void BM_ScriptedEpisode(benchmark::State& state) {
  const auto world = std::make_shared<const sim::WorldSpec>(
      sim::DefaultWorldSpec(std::string(HEADSTART_SOURCE_DIR) + "/assets"));
  tasks::ScriptedPlaySpec spec;
  spec.behaviour =
      state.range(0) == 0 ? tasks::ScriptedBehaviour::kChase : tasks::ScriptedBehaviour::kWander;
  spec.episode_seconds = 10.0;
  std::int64_t episode = 0, decisions = 0;
  double sim_seconds = 0.0;
  tasks::ScriptedPlayEnv env(world, spec);
  agents::ScriptedAgent agent(spec.behaviour, world->field,
                              tasks::ScriptedPlayEnv::RobotCount(*world));
  std::vector<tasks::AgentSlot> slots(2);
  for (tasks::AgentSlot& slot : slots) slot.agent = &agent;
  for (auto _ : state) {
    const tasks::EpisodeRecord record = tasks::RunEpisode(env, {1, 0, episode++}, slots, false);
    decisions += record.decisions;
    sim_seconds += record.sim_seconds;
    benchmark::DoNotOptimize(record.mean_reward);
  }
  state.counters["decisions/s"] =
      benchmark::Counter(static_cast<double>(decisions), benchmark::Counter::kIsRate);
  state.counters["sim_s/s"] = benchmark::Counter(sim_seconds, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ScriptedEpisode)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace headstart

BENCHMARK_MAIN();
