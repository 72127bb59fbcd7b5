#pragma once
// Scripted play: every robot on the field follows a fixed behaviour (chase the ball, or wander
// between random waypoints: agents/scripted_agents.hpp) with no learning. It exercises the whole
// world, cameras and filters, and is the farm's smoke job and the slot the learning tasks fill.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/random.hpp"
#include "perception/localisation_reward.hpp"
#include "sim/world.hpp"
#include "tasks/env.hpp"
#include "tasks/episode.hpp"

namespace headstart::tasks {

enum class ScriptedBehaviour { kChase, kWander };
ScriptedBehaviour ParseScriptedBehaviour(const std::string& name);  // throws InputError
std::string ScriptedBehaviourName(ScriptedBehaviour behaviour);
const std::vector<std::string>& ScriptedBehaviourNames();  // chase, wander

struct ScriptedPlaySpec {
  ScriptedBehaviour behaviour = ScriptedBehaviour::kChase;
  double episode_seconds = 20.0;           // simulated seconds per episode
  double decision_hz = 5.0;                // behaviour updates per simulated second
  perception::UncertaintyWeights weights;  // c_r, c_phi, c_b of the localisation reward
};

/// Random start: both robots and the ball inside the lines, apart from each other. Drawn from
/// (run seed, seed index, episode) so paired jobs of one seed see the same starts.
sim::WorldStart DrawWorldStart(const FieldSpec& field, std::uint64_t run_seed,
                               std::int64_t seed_index, std::int64_t episode);

/// Walk command that turns toward a field point and walks at it once roughly facing it.
sim::WalkCommand WalkToward(const sim::RobotModel& robot, const Pose2& pose, const Vec2& target);

/// A uniform point inside the lines, `margin_m` from them.
Vec2 DrawFieldPoint(const FieldSpec& field, RandomStream& rng, double margin_m);

/// Scripted play as an Env: the drawn humanoid (id 0) and RoboSapien (id 1), then the spec's extra
/// robots, all controlled. A decision every 1 / decision_hz simulated seconds; each robot's action
/// is a field point to walk to (WalkToward from its true pose); a humanoid's head follows where its
/// filter believes the ball is. Cameras run at the humanoid's camera rate; every humanoid keeps a
/// pose filter and a ball filter, every RoboSapien a grid localiser. The episode is truncated at
/// episode_seconds, terminal when the physics diverges. Rewards: each humanoid's eq. 2 reward after
/// the step's last frame (0 for RoboSapiens); nothing learns here.
/// The record holds the filters' figures against ground truth (mean over camera frames): the first
/// humanoid's localisation reward (eq. 2, also as return_value, mean_reward and final_reward, over
/// frames), uncertainties, true errors and filter resets, and per-robot columns named by
/// RobotLabels (humanoid_walked_m, robosapien_grid_error_m, then robosapien2_walked_m, ...).
class ScriptedPlayEnv final : public Env {
 public:
  ScriptedPlayEnv(std::shared_ptr<const sim::WorldSpec> world_spec, const ScriptedPlaySpec& spec);
  ~ScriptedPlayEnv() override;

  const EnvSpec& spec() const override { return env_spec_; }
  void Reset(const EpisodeKey& key) override;
  int controlled() const override { return static_cast<int>(observations_.size()); }
  const Observation& Observe(int agent) const override;
  const StepOutcome& Step(std::span<const Action> actions) override;
  const StepOutcome& outcome() const override { return outcome_; }
  EpisodeRecord Finish(const Columns& agent_columns) override;
  const sim::World& world() const override;
  void FillSnapshot(Snapshot& snapshot) const override;

  /// Robots every episode holds (the drawn pair plus the spec's extra robots).
  static int RobotCount(const sim::WorldSpec& world_spec) {
    return 2 + static_cast<int>(world_spec.extra_robots.size());
  }

 private:
  struct Robot;
  void Frame();
  void Refresh();

  std::shared_ptr<const sim::WorldSpec> world_spec_;
  ScriptedPlaySpec spec_;
  EnvSpec env_spec_;
  EpisodeKey key_;
  std::unique_ptr<sim::World> world_;
  std::vector<Robot> robots_;
  std::vector<Observation> observations_;
  StepOutcome outcome_;
  sim::RobotId main_ = 0;
  std::int64_t decisions_ = 0;
  double next_decision_s_ = 0.0;
  bool frames_wanted_ = false;
  std::unique_ptr<Snapshot> frame_snapshot_;  // only while an observer wants frames
  std::unique_ptr<Snapshot> step_snapshot_;   // only while an observer wants physics steps
};

}  // namespace headstart::tasks
