#pragma once
// The hand-coded behaviours of scripted play (tasks/scripted_play.hpp) as agents: chase walks at
// the ball, wander walks between random waypoints. One agent drives every robot of a job: Act
// reads the robot's true pose and the ball from the observation's raw values and returns the
// field point to walk to.

#include <cstdint>
#include <vector>

#include "core/field.hpp"
#include "core/random.hpp"
#include "tasks/env.hpp"
#include "tasks/scripted_play.hpp"

namespace headstart::agents {

class ScriptedAgent final : public tasks::Agent {
 public:
  /// `robots`: how many robots it drives (their waypoints are drawn at the start of an episode).
  ScriptedAgent(tasks::ScriptedBehaviour behaviour, const FieldSpec& field, int robots);

  void BeginEpisode(const tasks::EpisodeKey& key) override;
  tasks::Action Act(const tasks::Observation& observation, RandomStream& random) override;

 private:
  tasks::ScriptedBehaviour behaviour_;
  FieldSpec field_;
  int robots_;
  RandomStream waypoint_rng_;    // from (run seed, seed index, episode): paired jobs see the same
  std::vector<Vec2> waypoints_;  // by robot id
};

}  // namespace headstart::agents
