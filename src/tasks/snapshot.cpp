#include "tasks/snapshot.hpp"

#include <algorithm>

#include "tasks/snapshot_fill.hpp"

namespace headstart::tasks {

void FillWorldSnapshot(const sim::World& world, Snapshot& snapshot) {
  snapshot.physics_steps = world.steps();
  snapshot.time_s = world.time_s();
  snapshot.ball_position = world.BallPosition3();
  snapshot.ball_velocity = world.BallVelocity();
  const sim::WorldStats& stats = world.stats();
  snapshot.goals_a = stats.goals_a;
  snapshot.goals_b = stats.goals_b;
  snapshot.ball_out = stats.ball_out;
  snapshot.robots.resize(static_cast<std::size_t>(world.robot_count()));
  for (sim::RobotId id = 0; id < world.robot_count(); ++id) {
    RobotSnapshot& r = snapshot.robots[static_cast<std::size_t>(id)];
    r = RobotSnapshot{};
    r.id = id;
    r.kind = world.kind(id);
    r.team = world.team(id);
    r.label = world.label(id);
    r.pose = world.RobotPose(id);
    const sim::HeadState head = world.head(id);
    r.head_pan_rad = head.pan_rad;
    r.head_tilt_rad = head.tilt_rad;
  }
}

void WatchPhysicsSteps(sim::World& world, EpisodeObserver* observer, const EpisodeKey& key,
                       std::unique_ptr<Snapshot>& storage) {
  if (observer == nullptr || !observer->WantsPhysicsSteps()) return;
  if (!storage) storage = std::make_unique<Snapshot>();
  Snapshot* snapshot = storage.get();
  const sim::World* watched = &world;
  world.SetStepHook([watched, observer, key, snapshot] {
    snapshot->key = key;
    snapshot->decision = -1;
    snapshot->decision_point = false;
    snapshot->physics_step = true;
    FillWorldSnapshot(*watched, *snapshot);
    observer->OnSnapshot(*snapshot);
  });
}

void FillPoseBelief(const perception::PoseFilter& filter, RobotSnapshot& robot) {
  const perception::PoseEstimate estimate = filter.Estimate();
  robot.has_pose_belief = true;
  robot.pose_mean = {estimate.mean.x, estimate.mean.y, estimate.mean.phi};
  robot.pose_covariance = estimate.covariance;
  const perception::PoseFilterCounters counters = filter.counters();
  robot.pose_lost = filter.lost();
  robot.filter_resets += counters.lost_resets + counters.ukf.resets;
  robot.relocalisations += counters.handoffs;
}

void FillBallBelief(const perception::BallFilter& filter, RobotSnapshot& robot) {
  robot.has_ball_belief = filter.initialised();
  robot.ball_mean = filter.mean();
  robot.ball_covariance = filter.covariance();
  const perception::BallFilterCounters counters = filter.counters();
  // The first sighting initialises the ball filter; later reinitialisations are resets.
  robot.filter_resets += counters.ukf.resets + std::max(0, counters.reinitialisations - 1);
}

void FillGridBelief(const perception::GridLocaliser& grid, RobotSnapshot& robot) {
  const perception::PoseEstimate estimate = grid.Estimate();
  robot.has_pose_belief = true;
  robot.pose_mean = {estimate.mean.x, estimate.mean.y, estimate.mean.phi};
  robot.pose_covariance = estimate.covariance;
  robot.grid_cells_x = grid.cells_x();
  robot.grid_cells_y = grid.cells_y();
  robot.grid_heading_bins = grid.heading_bins();
  robot.grid_probabilities = grid.probabilities();
  robot.grid_x0_m = grid.x0_m();
  robot.grid_y0_m = grid.y0_m();
  robot.grid_cell_m = grid.params().cell_size_m;
  robot.filter_resets += grid.counters().resets;
}

}  // namespace headstart::tasks
