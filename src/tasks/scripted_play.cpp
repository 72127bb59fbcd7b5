#include "tasks/scripted_play.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "core/random.hpp"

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

  EpisodeRecord record;
  record.episode = episode;
  record.phase = "play";
  const double decision_period = 1.0 / spec.decision_hz;
  while (world.time_s() < spec.episode_seconds && !world.stats().diverged) {
    for (int r = 0; r < 2; ++r) {
      const Pose2 pose = world.RobotPose(robots[r]);
      Vec2 target = world.BallPosition();
      if (spec.behaviour == ScriptedBehaviour::kWander) {
        if ((pose.position() - waypoint[r]).norm() < 0.3) waypoint[r] = DrawPoint(field, waypoint_rng, 0.5);
        target = waypoint[r];
      }
      world.SetWalk(robots[r], WalkToward(*models[r], pose, target));
    }
    // The humanoid's head follows the ball: pan to its bearing, tilt down to its distance.
    const Pose2 humanoid = world.RobotPose(sim::RobotKind::kHumanoid);
    const RangeBearing ball = ToRangeBearing(humanoid, world.BallPosition());
    world.SetHeadTarget(ball.bearing, -std::atan2(0.4, std::max(ball.range, 0.1)));
    world.Advance(decision_period);
    ++record.decisions;
  }
  const sim::WorldStats& stats = world.stats();
  record.sim_seconds = world.time_s();
  record.goals = stats.goals_a + stats.goals_b;
  record.Measure("humanoid_walked_m", stats.humanoid_walked_m);
  record.Measure("robosapien_walked_m", stats.robosapien_walked_m);
  record.Measure("ball_travel_m", stats.ball_travel_m);
  record.Measure("tip_overs_count", stats.tip_overs);
  record.Measure("diverged_count", stats.diverged ? 1.0 : 0.0);
  record.Measure("ball_out_count", stats.ball_out ? 1.0 : 0.0);
  return record;
}

}  // namespace headstart::tasks
