#include "tasks/episode_loop.hpp"

#include <string>
#include <vector>

#include "core/error.hpp"
#include "tasks/snapshot.hpp"

namespace headstart::tasks {

namespace {

// Calls f once for every distinct agent, in slot order.
template <typename F>
void ForEachAgent(std::span<AgentSlot> agents, F f) {
  for (std::size_t i = 0; i < agents.size(); ++i) {
    bool seen = false;
    for (std::size_t j = 0; j < i; ++j) seen = seen || agents[j].agent == agents[i].agent;
    if (!seen) f(*agents[i].agent);
  }
}

void Record(const Env& env, const EpisodeKey& key, std::int64_t decision,
            std::span<AgentSlot> agents, const std::vector<Observation>* before,
            const std::vector<Action>* actions, Snapshot& snapshot) {
  snapshot.key = key;
  snapshot.decision = decision;
  snapshot.decision_point = true;
  snapshot.spec = &env.spec();
  env.FillSnapshot(snapshot);
  for (int i = 0; i < env.controlled(); ++i) {
    const auto a = static_cast<std::size_t>(i);
    const sim::RobotId id = env.Observe(i).robot;
    RobotSnapshot& robot = snapshot.robots[static_cast<std::size_t>(id)];
    robot.controlled = true;
    if (actions) {
      robot.action = (*actions)[a];
      robot.allowed = (*before)[a].allowed;
      robot.reward = env.outcome().rewards[a];
      robot.agent = AgentExtras{};
      agents[a].agent->Describe(robot.agent);
    }
  }
  snapshot.terminal = env.outcome().terminal;
  snapshot.truncated = env.outcome().truncated;
  env.observer()->OnSnapshot(snapshot);
}

}  // namespace

EpisodeRecord RunEpisode(Env& env, const EpisodeKey& key, std::span<AgentSlot> agents, bool learn) {
  env.Reset(key);
  const int controlled = env.controlled();
  HEADSTART_DEMAND(static_cast<int>(agents.size()) == controlled,
                   "the episode controls " + std::to_string(controlled) + " robots, given " +
                       std::to_string(agents.size()) + " agents");
  for (const AgentSlot& slot : agents)
    HEADSTART_DEMAND(slot.agent != nullptr, "an agent slot is empty");
  ForEachAgent(agents, [&](Agent& agent) { agent.BeginEpisode(key); });

  const bool recording = env.observer() != nullptr && env.observer()->WantsDecisions();
  Snapshot snapshot;
  if (recording) Record(env, key, 0, agents, nullptr, nullptr, snapshot);

  std::vector<Observation> before(static_cast<std::size_t>(controlled));
  std::vector<Action> actions(static_cast<std::size_t>(controlled));
  std::int64_t decisions = 0;
  while (!env.done()) {
    for (std::size_t i = 0; i < actions.size(); ++i) {
      before[i] = env.Observe(static_cast<int>(i));
      actions[i] = agents[i].agent->Act(before[i], agents[i].random);
    }
    const StepOutcome& outcome = env.Step(actions);
    ++decisions;
    if (learn && !outcome.diverged) {
      for (std::size_t i = 0; i < actions.size(); ++i) {
        agents[i].agent->Learn({before[i], actions[i], outcome.rewards[i],
                                env.Observe(static_cast<int>(i)), outcome.terminal,
                                outcome.truncated});
      }
    }
    if (recording) Record(env, key, decisions, agents, &before, &actions, snapshot);
  }
  Columns columns;
  ForEachAgent(agents, [&](Agent& agent) { agent.EndEpisode(columns); });
  return env.Finish(columns);
}

}  // namespace headstart::tasks
