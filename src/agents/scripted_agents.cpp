#include "agents/scripted_agents.hpp"

#include "core/error.hpp"

namespace headstart::agents {

ScriptedAgent::ScriptedAgent(tasks::ScriptedBehaviour behaviour, const FieldSpec& field, int robots)
    : behaviour_(behaviour), field_(field), robots_(robots) {
  HEADSTART_DEMAND(robots >= 1, "a scripted agent drives at least one robot");
}

void ScriptedAgent::BeginEpisode(const tasks::EpisodeKey& key) {
  waypoint_rng_ =
      RandomStream(DeriveSeed(key.run_seed, "waypoints", static_cast<std::uint64_t>(key.seed_index),
                              static_cast<std::uint64_t>(key.episode)));
  waypoints_.clear();
  for (int r = 0; r < robots_; ++r)
    waypoints_.push_back(tasks::DrawFieldPoint(field_, waypoint_rng_, 0.5));
}

tasks::Action ScriptedAgent::Act(const tasks::Observation& observation, RandomStream& /*random*/) {
  HEADSTART_DEMAND(observation.raw.size() == 5, "a scripted agent reads x, y, phi, ball x, ball y");
  const Vec2 position(observation.raw[0], observation.raw[1]);
  Vec2 target(observation.raw[3], observation.raw[4]);  // chase: the ball
  if (behaviour_ == tasks::ScriptedBehaviour::kWander) {
    HEADSTART_DEMAND(observation.robot >= 0 && observation.robot < robots_,
                     "robot beyond the agent's waypoints");
    Vec2& waypoint = waypoints_[static_cast<std::size_t>(observation.robot)];
    if ((position - waypoint).norm() < 0.3)
      waypoint = tasks::DrawFieldPoint(field_, waypoint_rng_, 0.5);
    target = waypoint;
  }
  tasks::Action action;
  action.values[0] = target.x();
  action.values[1] = target.y();
  return action;
}

}  // namespace headstart::agents
