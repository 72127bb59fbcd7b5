#pragma once
// Hand-coded dribbling skills on the robot's own observation (body frame), shared by the
// macro-actions and the FSM expert: get behind the ball facing the goal, then walk toward the goal.
// Each returns the primitive to apply now; callers re-evaluate it as often as they decide.

#include "tasks/dribble.hpp"

namespace headstart::tasks {

/// Geometry thresholds of the skills (m, rad).
struct DribbleSkillParams {
  double behind_distance_m = 0.3;  // the point behind the ball on the goal-ball line
  double clearance_m = 0.25;   // detour when the path to that point passes this close to the ball
  double near_ball_m = 0.45;   // "at the ball"
  double aligned_rad = 0.3;    // robot-ball-goal collinear within this angle
  double facing_rad = 0.35;    // turn before walking when the target is further off
  double fast_beyond_m = 0.6;  // walk fast beyond this distance to the target
};

/// True when the ball is close in front and the goal lies beyond it.
bool BehindBallFacingGoal(const DribbleObservation& observation,
                          const DribbleSkillParams& params = {});
/// A step toward the point behind the ball (searching by turning when the ball or goal is unknown).
Primitive BehindBallStep(const DribbleObservation& observation,
                         const DribbleSkillParams& params = {});
/// A dribbling step: face the goal through the ball and walk fast.
Primitive ToGoalStep(const DribbleObservation& observation, const DribbleSkillParams& params = {});

}  // namespace headstart::tasks
