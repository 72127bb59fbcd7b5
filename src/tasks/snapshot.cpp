#include "tasks/snapshot.hpp"

#include "tasks/snapshot_fill.hpp"

namespace headstart::tasks {

void FillWorldSnapshot(const sim::World& world, Snapshot& snapshot) {
  snapshot.physics_steps = world.steps();
  snapshot.time_s = world.time_s();
  snapshot.ball_position = world.BallPosition3();
  snapshot.ball_velocity = world.BallVelocity();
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

void FillPoseBelief(const perception::PoseFilter& filter, RobotSnapshot& robot) {
  const perception::PoseEstimate estimate = filter.Estimate();
  robot.has_pose_belief = true;
  robot.pose_mean = {estimate.mean.x, estimate.mean.y, estimate.mean.phi};
  robot.pose_covariance = estimate.covariance;
}

void FillBallBelief(const perception::BallFilter& filter, RobotSnapshot& robot) {
  robot.has_ball_belief = filter.initialised();
  robot.ball_mean = filter.mean();
  robot.ball_covariance = filter.covariance();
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
}

}  // namespace headstart::tasks
