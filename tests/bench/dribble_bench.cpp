// Episodes per second of the dribble task per agent (fresh world per episode, physics at 240 Hz,
// camera at 30 Hz, decisions at 2 Hz), on easy and attacking-half starts.

#include <benchmark/benchmark.h>

#include <limits>

#include "agents/dribble_agents.hpp"
#include "tasks/episode_loop.hpp"

namespace headstart {
namespace {

std::shared_ptr<const sim::WorldSpec> Spec() {
  static const auto spec = std::make_shared<const sim::WorldSpec>(
      sim::DefaultWorldSpec(std::string(HEADSTART_SOURCE_DIR) + "/assets"));
  return spec;
}

std::shared_ptr<const learn::ExpertSnapshot> Expert(int states, int actions) {
  MatX q = MatX::Zero(states, actions);
  for (int s = 0; s < states; ++s) q(s, s % actions) = 0.5;  // any fixed preference
  return std::make_shared<const learn::ExpertSnapshot>(
      q, std::vector<std::int64_t>(static_cast<std::size_t>(states), 20));
}

void BM_DribbleEpisode(benchmark::State& state) {
  tasks::DribbleSpec spec;
  spec.episode_seconds = 20.0;
  spec.starts =
      state.range(1) == 0 ? tasks::DribbleStarts::kEasy : tasks::DribbleStarts::kAttackingHalf;
  // The state from localisation: the RoboSapien's grid localiser runs on every camera frame.
  spec.state_source = state.range(2) == 0 ? tasks::DribbleStateSource::kVision
                                          : tasks::DribbleStateSource::kLocalisation;
  const tasks::DribbleEncoding encoding(spec);
  const int actions = static_cast<int>(tasks::DribbleActionNames(spec).size());
  std::unique_ptr<agents::TabularDribbleAgent> agent;
  switch (state.range(0)) {
    case 0:
      agent = std::make_unique<agents::FsmExpert>(spec, encoding.states(),
                                                  agents::DribbleLearningParams{}, 0.2,
                                                  agents::FsmValues::kOnPolicy);
      break;
    case 1:
      agent = std::make_unique<agents::QLearner>(encoding.states(), actions,
                                                 agents::DribbleLearningParams{});
      break;
    default:
      agent = std::make_unique<agents::ImitativeLearner>(Expert(encoding.states(), actions), 0.5,
                                                         agents::DribbleLearningParams{});
      break;
  }
  std::int64_t episode = 0;
  double sim_seconds = 0.0;
  tasks::DribbleEnv env(Spec(), spec, {std::numeric_limits<std::int64_t>::max(), false});
  for (auto _ : state) {
    tasks::AgentSlot slot{
        agent.get(), RandomStream(DeriveSeed(1, "bench", 0, static_cast<std::uint64_t>(episode)))};
    agent->SetEpisode(episode);
    const tasks::EpisodeRecord r = tasks::RunEpisode(env, {1, 0, episode++}, {&slot, 1}, true);
    sim_seconds += r.sim_seconds;
    benchmark::DoNotOptimize(r.return_value);
  }
  state.SetItemsProcessed(state.iterations());  // items = episodes
  state.counters["sim_s_per_episode"] = sim_seconds / static_cast<double>(state.iterations());
}
// Args: agent (0 fsm, 1 q-learner, 2 imitative), starts (0 easy, 1 attacking half), state source
// (0 vision, 1 localisation).
BENCHMARK(BM_DribbleEpisode)
    ->ArgsProduct({{0, 1, 2}, {0, 1}, {0, 1}})
    ->ArgNames({"agent", "starts", "localisation"})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

}  // namespace
}  // namespace headstart

BENCHMARK_MAIN();
