#include "tasks/dribble_skills.hpp"

#include <algorithm>
#include <cmath>

namespace headstart::tasks {

namespace {

double Bearing(const Vec2& p) { return std::atan2(p.y(), p.x()); }

Primitive TurnToward(double bearing) {
  return bearing >= 0.0 ? Primitive::kTurnLeft : Primitive::kTurnRight;
}

// Turn on the spot until roughly facing the target, then walk: both robots can do this.
Primitive StepToward(const Vec2& target, const DribbleSkillParams& p) {
  const double bearing = Bearing(target);
  if (std::abs(bearing) > p.facing_rad) return TurnToward(bearing);
  return target.norm() > p.fast_beyond_m ? Primitive::kWalkFast : Primitive::kWalkSlow;
}

}  // namespace

bool BehindBallFacingGoal(const DribbleObservation& o, const DribbleSkillParams& p) {
  if (!o.ball_known() || !o.goal_known()) return false;
  const Vec2 ball = o.ball(), goal = o.goal();
  if (ball.norm() > p.near_ball_m || std::abs(Bearing(ball)) > p.aligned_rad) return false;
  const Vec2 ball_to_goal = goal - ball;
  return std::abs(AngleDifference(Bearing(ball_to_goal), Bearing(ball))) < p.aligned_rad;
}

Primitive BehindBallStep(const DribbleObservation& o, const DribbleSkillParams& p) {
  if (!o.ball_known()) return Primitive::kTurnLeft;  // search
  const Vec2 ball = o.ball();
  if (!o.goal_known()) {
    // Go to the ball, then look around for the goal (the ego memory keeps the ball meanwhile).
    if (ball.norm() > p.near_ball_m) return StepToward(ball, p);
    return Primitive::kTurnLeft;
  }
  const Vec2 goal = o.goal();
  const Vec2 away = (ball - goal).normalized();  // from the goal through the ball
  const Vec2 behind = ball + p.behind_distance_m * away;
  Vec2 target = behind;
  // Walking straight at the point behind would push the ball: detour around its side.
  const double along = ball.dot(behind) / std::max(behind.squaredNorm(), 1e-9);
  const Vec2 closest = std::clamp(along, 0.0, 1.0) * behind;
  if (along > 0.0 && along < 1.0 && (ball - closest).norm() < p.clearance_m) {
    Vec2 side(-away.y(), away.x());
    if (side.dot(-ball) < 0.0) side = -side;  // the robot's side of the ball
    target = ball + (p.behind_distance_m + p.clearance_m) * side;
  }
  if (target.norm() < 0.1) return TurnToward(Bearing(ball));
  return StepToward(target, p);
}

Primitive ToGoalStep(const DribbleObservation& o, const DribbleSkillParams& p) {
  if (!o.goal_known()) {
    if (o.ball_known() && std::abs(Bearing(o.ball())) > p.facing_rad)
      return TurnToward(Bearing(o.ball()));
    return Primitive::kWalkFast;
  }
  const Vec2 goal = o.goal();
  Vec2 target = goal;
  if (o.ball_known() && o.ball().norm() < 2.0 * p.near_ball_m) {
    // Aim a little beyond the ball toward the goal, so the ball is pushed goalward.
    target = o.ball() + p.behind_distance_m * (goal - o.ball()).normalized();
  }
  const double bearing = Bearing(target);
  if (std::abs(bearing) > p.facing_rad) return TurnToward(bearing);
  return Primitive::kWalkFast;
}

}  // namespace headstart::tasks
