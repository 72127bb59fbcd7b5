#pragma once
// The one episode loop: every task's episodes run through it (the farm's jobs, benchmarks, tests).
// See tasks/env.hpp for the step interface it drives.

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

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

/// RunEpisode one decision at a time, for drivers whose decisions arrive from outside the loop (a
/// person at a keyboard): the constructor resets (and records the start), each Step takes one
/// decision (Observe, Act, Step, Learn, record), Finish ends the episode. RunEpisode is this loop
/// run to the end, so both give the same episode. The env, agents and slots must outlive it.
class EpisodeStepper {
 public:
  EpisodeStepper(Env& env, const EpisodeKey& key, std::span<AgentSlot> agents, bool learn);
  EpisodeStepper(const EpisodeStepper&) = delete;
  EpisodeStepper& operator=(const EpisodeStepper&) = delete;
  ~EpisodeStepper();

  bool done() const { return env_.done(); }
  std::int64_t decisions() const { return decisions_; }
  /// One decision; InternalError when the episode is done.
  void Step();
  /// EndEpisode of every agent, then the env's record; once, after done().
  EpisodeRecord Finish();

 private:
  Env& env_;
  EpisodeKey key_;
  std::span<AgentSlot> agents_;
  bool learn_ = false;
  bool recording_ = false;
  bool finished_ = false;
  std::int64_t decisions_ = 0;
  std::vector<Observation> before_;
  std::vector<Action> actions_;
  std::unique_ptr<Snapshot> snapshot_;
};

}  // namespace headstart::tasks
