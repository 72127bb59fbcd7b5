#pragma once
// What an episode looks like at one instant, for recorders (replay files, live viewers): plain
// values only, so that a consumer needs neither Bullet nor the filters. An Env hands a Snapshot to
// its EpisodeObserver after every decision (and after every camera frame, and every physics step,
// when the observer asks for them); with no observer attached, or one that asks for nothing, no
// snapshot is filled.

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "core/geometry.hpp"
#include "core/observation.hpp"
#include "sim/world.hpp"
#include "tasks/env.hpp"

namespace headstart::tasks {

/// One robot at the instant: ground truth, its sensors and beliefs, and its last decision.
struct RobotSnapshot {
  sim::RobotId id = 0;
  sim::RobotKind kind = sim::RobotKind::kHumanoid;
  int team = 0;
  std::string label;                               // sim::RobotLabels
  Pose2 pose;                                      // ground truth
  double head_pan_rad = 0.0, head_tilt_rad = 0.0;  // zeros without a head
  std::vector<Detection> detections;               // the robot's last camera frame
  std::vector<ObjectId> occluded;  // ... objects in its view and range but hidden (ground truth)
  // Beliefs the task keeps for this robot (has_* false when it keeps none).
  bool has_pose_belief = false;
  Eigen::Vector3d pose_mean = Eigen::Vector3d::Zero();  // x, y, phi
  Eigen::Matrix3d pose_covariance = Eigen::Matrix3d::Zero();
  bool has_ball_belief = false;
  Eigen::Vector4d ball_mean = Eigen::Vector4d::Zero();  // x, y, vx, vy
  Eigen::Matrix4d ball_covariance = Eigen::Matrix4d::Zero();
  // Grid (Markov) localiser belief: probabilities indexed (heading * cells_y + y) * cells_x + x.
  int grid_cells_x = 0, grid_cells_y = 0, grid_heading_bins = 0;
  std::vector<double> grid_probabilities;
  double grid_x0_m = 0.0, grid_y0_m = 0.0, grid_cell_m = 0.0;  // lower corner, cell size
  // The filters' history so far (counts since the episode started): wide or numerical resets of
  // the pose, ball or grid filter, and grid estimates handed to a lost pose filter.
  bool pose_lost = false;
  int filter_resets = 0;
  int relocalisations = 0;
  // Times the robot was moved to a pose it was not told (the head task's kidnapped-robot test and
  // fixed-position starts: its pose filter reset wide), and how, the last time.
  int kidnaps = 0;
  std::string kidnap;
  // Beliefs without a covariance (dribbling keeps a memory of sightings, no filter by vision):
  // the dead-reckoned pose and the remembered ball and goal B in the field frame (vision's
  // odometry frame placed at the robot's true start pose); NaN where nothing is remembered (the
  // pose and goal with localisation, whose filter and map give them).
  bool has_memory = false;
  Pose2 memory_pose{std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0};
  Vec2 memory_ball = Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
  Vec2 memory_goal = Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
  // The decision that led here (controlled robots only; index -1 and NaN reward otherwise).
  bool controlled = false;
  Action action;
  learn::ActionMask allowed;  // the actions the decision was chosen among (empty: all)
  double reward = std::numeric_limits<double>::quiet_NaN();
  AgentExtras agent;
};

struct Snapshot {
  EpisodeKey key;
  std::int64_t decision = 0;  // decisions taken so far in the episode
  std::int64_t physics_steps = 0;
  double time_s = 0.0;
  bool decision_point = false;  // true after a decision (or the reset), false after a camera frame
  // True after a physics step (WantsPhysicsSteps): the world's part only (FillWorldSnapshot), no
  // beliefs, detections or decisions; `decision` is then -1.
  bool physics_step = false;
  Vec3 ball_position = Vec3::Zero();
  Vec2 ball_velocity = Vec2::Zero();
  int goals_a = 0, goals_b = 0;  // sim::WorldStats so far
  bool ball_out = false;
  const EnvSpec* spec = nullptr;      // the task's action and state names (decision snapshots)
  std::vector<RobotSnapshot> robots;  // by RobotId
  bool terminal = false, truncated = false;
};

/// Receives snapshots; attach with Env::SetObserver. The Snapshot is reused between calls (copy
/// what you keep).
class EpisodeObserver {
 public:
  virtual ~EpisodeObserver() = default;
  /// Asked once per episode at Reset: whether to fill snapshots at all, and also per camera frame.
  virtual bool WantsDecisions() const { return true; }
  virtual bool WantsFrames() const { return false; }
  /// Also after every physics step (a replay at physics-frame resolution).
  virtual bool WantsPhysicsSteps() const { return false; }
  virtual void OnSnapshot(const Snapshot& snapshot) = 0;
};

/// Fills the world's part of a snapshot (ball, every robot's truth and head); tasks add beliefs.
void FillWorldSnapshot(const sim::World& world, Snapshot& snapshot);

/// What an Env calls in Reset once it has built the episode's world: when the observer wants
/// physics steps, the world hands it a world-only snapshot (in `storage`, made on first use) after
/// every step. Nothing is hooked otherwise.
void WatchPhysicsSteps(sim::World& world, EpisodeObserver* observer, const EpisodeKey& key,
                       std::unique_ptr<Snapshot>& storage);

}  // namespace headstart::tasks
