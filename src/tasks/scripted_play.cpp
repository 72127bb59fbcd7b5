#include "tasks/scripted_play.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "core/random.hpp"
#include "perception/ball_filter.hpp"
#include "perception/grid_localiser.hpp"
#include "perception/pose_filter.hpp"
#include "tasks/filter_tuning.hpp"

namespace headstart::tasks {

ScriptedBehaviour ParseScriptedBehaviour(const std::string& name) {
  if (name == "chase") return ScriptedBehaviour::kChase;
  if (name == "wander") return ScriptedBehaviour::kWander;
  throw InputError("scripted behaviour '" + name + "' is unknown: allowed chase, wander");
}

std::string ScriptedBehaviourName(ScriptedBehaviour behaviour) {
  return behaviour == ScriptedBehaviour::kChase ? "chase" : "wander";
}

namespace {

Vec2 DrawPoint(const FieldSpec& field, RandomStream& rng, double margin_m) {
  return {rng.Uniform(-0.5 * field.length_m + margin_m, 0.5 * field.length_m - margin_m),
          rng.Uniform(-0.5 * field.width_m + margin_m, 0.5 * field.width_m - margin_m)};
}

}  // namespace

sim::WorldStart DrawWorldStart(const FieldSpec& field, std::uint64_t run_seed,
                               std::int64_t seed_index, std::int64_t episode) {
  RandomStream rng(DeriveSeed(run_seed, "episode-start", static_cast<std::uint64_t>(seed_index),
                              static_cast<std::uint64_t>(episode)));
  sim::WorldStart start;
  // Rejection keeps bodies apart at the start; 0.6 m clears a robot's footprint plus the ball.
  constexpr double kMinSeparation = 0.6;
  for (int attempt = 0; attempt < 1000; ++attempt) {
    const Vec2 humanoid = DrawPoint(field, rng, 0.4);
    const Vec2 robosapien = DrawPoint(field, rng, 0.4);
    const Vec2 ball = DrawPoint(field, rng, 0.3);
    start.humanoid_pose = {humanoid.x(), humanoid.y(), rng.Uniform(-kPi, kPi)};
    start.robosapien_pose = {robosapien.x(), robosapien.y(), rng.Uniform(-kPi, kPi)};
    start.ball_position = ball;
    if ((humanoid - robosapien).norm() > kMinSeparation && (humanoid - ball).norm() > kMinSeparation &&
        (robosapien - ball).norm() > kMinSeparation) {
      return start;
    }
  }
  HEADSTART_DEMAND(false, "no separated start found; the field is too small");
}

sim::WalkCommand WalkToward(const sim::RobotModel& robot, const Pose2& pose, const Vec2& target) {
  const RangeBearing rb = ToRangeBearing(pose, target);
  sim::WalkCommand command;
  // Turn on the spot until roughly facing the target, then walk: both robots can do this.
  if (std::abs(rb.bearing) > 0.35) {
    command.turn_radps = std::copysign(robot.locomotion.turn_rate_radps, rb.bearing);
  } else if (rb.range > 0.15) {
    command.forward_mps = rb.range > 0.8 ? robot.locomotion.fast_speed_mps : robot.locomotion.slow_speed_mps;
  }
  return command;
}

namespace {

// Running means of one episode's localisation figures.
struct LocalisationTally {
  double frames = 0, reward = 0, final_reward = 0, pose_uncertainty = 0, ball_uncertainty = 0;
  double pose_error = 0, heading_error = 0, ball_error = 0, ball_frames = 0, detections = 0;
  double grid_error = 0, grid_entropy = 0, grid_frames = 0;
};

double Mean(double sum, double count) { return count > 0 ? sum / count : std::nan(""); }

}  // namespace

EpisodeRecord RunScriptedEpisode(const std::shared_ptr<const sim::WorldSpec>& world_spec,
                                 const ScriptedPlaySpec& spec, std::uint64_t run_seed,
                                 std::int64_t seed_index, std::int64_t episode) {
  const FieldSpec& field = world_spec->field;
  const sim::WorldStart start = DrawWorldStart(field, run_seed, seed_index, episode);
  sim::World world(world_spec, start,
                   DeriveSeed(run_seed, "world", static_cast<std::uint64_t>(seed_index),
                              static_cast<std::uint64_t>(episode)));
  RandomStream waypoint_rng(DeriveSeed(run_seed, "waypoints", static_cast<std::uint64_t>(seed_index),
                                       static_cast<std::uint64_t>(episode)));
  Vec2 waypoint[2] = {DrawPoint(field, waypoint_rng, 0.5), DrawPoint(field, waypoint_rng, 0.5)};
  const sim::RobotKind robots[2] = {sim::RobotKind::kHumanoid, sim::RobotKind::kRoboSapien};
  const sim::RobotModel* models[2] = {&world_spec->humanoid, &world_spec->robosapien};

  // Both robots start where the referee put them, so their filters start at the true pose.
  perception::PoseFilter pose_filter(field, PoseFilterParamsFor(world_spec->humanoid), start.humanoid_pose);
  perception::BallFilter ball_filter(BallFilterParamsFor(*world_spec));
  perception::GridLocaliser grid(field);
  grid.Reset(start.robosapien_pose, 0.2, 0.2);

  EpisodeRecord record;
  record.episode = episode;
  record.phase = "play";
  LocalisationTally tally;
  const double camera_period = 1.0 / world_spec->humanoid.camera.rate_hz;
  const double decision_period = 1.0 / spec.decision_hz;
  double next_decision = 0.0;
  while (world.time_s() < spec.episode_seconds && !world.stats().diverged) {
    if (world.time_s() >= next_decision) {
      for (int r = 0; r < 2; ++r) {
        const Pose2 pose = world.RobotPose(robots[r]);
        Vec2 target = world.BallPosition();
        if (spec.behaviour == ScriptedBehaviour::kWander) {
          if ((pose.position() - waypoint[r]).norm() < 0.3) waypoint[r] = DrawPoint(field, waypoint_rng, 0.5);
          target = waypoint[r];
        }
        world.SetWalk(robots[r], WalkToward(*models[r], pose, target));
      }
      // The humanoid's head follows where its filter believes the ball is (the true ball until
      // the first sighting): pan to the bearing, tilt down to the distance.
      const Pose2 believed = pose_filter.pose();
      const Vec2 ball_guess = ball_filter.initialised() ? ball_filter.position() : world.BallPosition();
      const RangeBearing ball = ToRangeBearing(believed, ball_guess);
      // Positive tilt pitches the head down (kidsize.urdf); the camera is about 0.4 m up.
      world.SetHeadTarget(ball.bearing, std::atan2(0.4, std::max(ball.range, 0.1)));
      next_decision += decision_period;
      ++record.decisions;
    }
    world.Advance(camera_period);
    // Humanoid: odometry, then the frame, into the UKFs.
    pose_filter.Predict(world.TakeOdometry(sim::RobotKind::kHumanoid), camera_period);
    ball_filter.Predict(camera_period);
    const CameraFrame frame = world.Capture(sim::RobotKind::kHumanoid);
    pose_filter.Update(frame);
    ball_filter.Update(frame, pose_filter.Estimate());
    tally.detections += static_cast<double>(frame.detections.size());
    // RoboSapien: the grid localiser of the imitative paper's robot.
    grid.Predict(world.TakeOdometry(sim::RobotKind::kRoboSapien));
    grid.Update(world.Capture(sim::RobotKind::kRoboSapien));

    const perception::PoseVariances pose_var = pose_filter.Variances();
    const perception::BallVariances ball_var = ball_filter.Variances();
    const double reward = perception::LocalisationReward(spec.weights, pose_var, ball_var);
    const Pose2 truth = world.RobotPose(sim::RobotKind::kHumanoid);
    const Pose2 believed = pose_filter.pose();
    tally.frames += 1;
    tally.reward += reward;
    tally.final_reward = reward;
    tally.pose_uncertainty += perception::RobotUncertainty(spec.weights, pose_var);
    tally.ball_uncertainty += perception::BallUncertainty(spec.weights, ball_var);
    tally.pose_error += (truth.position() - believed.position()).norm();
    tally.heading_error += std::abs(AngleDifference(truth.phi, believed.phi));
    if (ball_filter.initialised()) {
      tally.ball_error += (world.BallPosition() - ball_filter.position()).norm();
      tally.ball_frames += 1;
    }
    const Pose2 sapien = world.RobotPose(sim::RobotKind::kRoboSapien);
    tally.grid_error += (sapien.position() - grid.Estimate().mean.position()).norm();
    tally.grid_entropy += grid.Entropy();
    tally.grid_frames += 1;
  }
  const sim::WorldStats& stats = world.stats();
  record.sim_seconds = world.time_s();
  record.goals = stats.goals_a + stats.goals_b;
  record.return_value = tally.reward;
  record.mean_reward = Mean(tally.reward, tally.frames);
  record.final_reward = tally.final_reward;
  const perception::PoseFilterCounters pose_counters = pose_filter.counters();
  const perception::BallFilterCounters ball_counters = ball_filter.counters();
  record.Measure("humanoid_walked_m", stats.humanoid_walked_m);
  record.Measure("robosapien_walked_m", stats.robosapien_walked_m);
  record.Measure("ball_travel_m", stats.ball_travel_m);
  record.Measure("localisation_reward", record.mean_reward);
  record.Measure("pose_uncertainty", Mean(tally.pose_uncertainty, tally.frames));
  record.Measure("ball_uncertainty", Mean(tally.ball_uncertainty, tally.frames));
  record.Measure("pose_error_m", Mean(tally.pose_error, tally.frames));
  record.Measure("heading_error_rad", Mean(tally.heading_error, tally.frames));
  record.Measure("ball_error_m", Mean(tally.ball_error, tally.ball_frames));
  record.Measure("detections_per_frame", Mean(tally.detections, tally.frames));
  record.Measure("filter_resets_count", pose_counters.ukf.resets + pose_counters.lost_resets +
                                            ball_counters.ukf.resets);
  record.Measure("robosapien_grid_error_m", Mean(tally.grid_error, tally.grid_frames));
  record.Measure("robosapien_grid_entropy_nats", Mean(tally.grid_entropy, tally.grid_frames));
  record.Measure("tip_overs_count", stats.tip_overs);
  record.Measure("diverged_count", stats.diverged ? 1.0 : 0.0);
  record.Measure("ball_out_count", stats.ball_out ? 1.0 : 0.0);
  return record;
}

}  // namespace headstart::tasks
