#pragma once
// Scripted play: both robots follow a fixed behaviour (chase the ball, or wander between random
// waypoints) with no learning. It exercises the whole world, cameras and filters, and is the
// farm's smoke job and the slot the learning tasks fill.

#include <cstdint>
#include <memory>
#include <string>

#include "perception/localisation_reward.hpp"
#include "sim/world.hpp"
#include "tasks/episode.hpp"

namespace headstart::tasks {

enum class ScriptedBehaviour { kChase, kWander };
ScriptedBehaviour ParseScriptedBehaviour(const std::string& name);  // throws InputError
std::string ScriptedBehaviourName(ScriptedBehaviour behaviour);

struct ScriptedPlaySpec {
  ScriptedBehaviour behaviour = ScriptedBehaviour::kChase;
  double episode_seconds = 20.0;  // simulated seconds per episode
  double decision_hz = 5.0;       // behaviour updates per simulated second
  perception::UncertaintyWeights weights;  // c_r, c_phi, c_b of the localisation reward
};

/// Random start: both robots and the ball inside the lines, apart from each other. Drawn from
/// (run seed, seed index, episode) so paired jobs of one seed see the same starts.
sim::WorldStart DrawWorldStart(const FieldSpec& field, std::uint64_t run_seed,
                               std::int64_t seed_index, std::int64_t episode);

/// Walk command that turns toward a field point and walks at it once roughly facing it.
sim::WalkCommand WalkToward(const sim::RobotModel& robot, const Pose2& pose, const Vec2& target);

/// Runs one scripted episode in a fresh world. Each robot's camera runs at its rate; the humanoid
/// keeps a pose filter and a ball filter, the RoboSapien a grid localiser, and the record holds
/// their figures against ground truth (mean over camera frames): the localisation reward (eq. 2,
/// also as mean_reward and final_reward), uncertainties, true errors and filter resets.
EpisodeRecord RunScriptedEpisode(const std::shared_ptr<const sim::WorldSpec>& world_spec,
                                 const ScriptedPlaySpec& spec, std::uint64_t run_seed,
                                 std::int64_t seed_index, std::int64_t episode);

}  // namespace headstart::tasks
