#pragma once
// The one episode loop: every task's episodes run through it (the farm's jobs, benchmarks, tests).
// See tasks/env.hpp for the step interface it drives.

#include <span>

#include "core/random.hpp"
#include "tasks/env.hpp"
#include "tasks/episode.hpp"

namespace headstart::tasks {

/// The agent of one controlled robot and the stream its exploration draws from this episode.
/// Several slots may share one agent (it then acts for each of their robots, in slot order).
struct AgentSlot {
  Agent* agent = nullptr;
  RandomStream random;
};

/// Runs episode `key`: Reset, then Observe / Act / Step (and Learn, when `learn`) until the env is
/// done, then Finish with the agents' columns. agents.size() must equal env.controlled() after
/// Reset. BeginEpisode and EndEpisode are called once per distinct agent, in slot order. When an
/// observer is attached to the env and wants decisions, it gets a snapshot after the reset and
/// after every step, with the actions, rewards and the agents' extras.
EpisodeRecord RunEpisode(Env& env, const EpisodeKey& key, std::span<AgentSlot> agents, bool learn);

}  // namespace headstart::tasks
