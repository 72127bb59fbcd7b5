#pragma once
// The uncertainty terms and the localisation reward of the head-actuation method (docs/methods.md,
// eq. 2): R = 1/2 [exp(-c_b(s_bx^2 + s_by^2)) + exp(-c_r(s_rx^2 + s_ry^2) - c_phi s_rphi^2)].

#include "perception/estimate.hpp"

namespace headstart::perception {

/// Weights of the variances. The paper gives no values; ours weigh the terms equally at "well
/// localised" (s = 0.1 m per axis, 5 deg, ball s = 0.1 m): c_r(s_x^2 + s_y^2) ~ c_phi s_phi^2 ~
/// 0.05 and the ball term ~ 0.1 (the robot's total), so R ~ 0.90 there; "lost" (1 m, 45 deg) gives
/// ~1e-4.
struct UncertaintyWeights {
  double c_r = 2.5;    // 1/m^2, robot position
  double c_phi = 6.5;  // 1/rad^2, robot heading
  double c_b = 5.0;    // 1/m^2, ball position
};

/// Throws InputError naming the weight when one is negative or not finite.
void ValidateUncertaintyWeights(const UncertaintyWeights& weights);

/// Total robot pose uncertainty c_r(s_x^2 + s_y^2) + c_phi s_phi^2 (a state entry of the head
/// task).
double RobotUncertainty(const UncertaintyWeights& weights, const PoseVariances& pose);

/// Total ball uncertainty c_b(s_bx^2 + s_by^2).
double BallUncertainty(const UncertaintyWeights& weights, const BallVariances& ball);

/// Eq. 2 in [0, 1], 1 = perfect localisation of robot and ball.
double LocalisationReward(const UncertaintyWeights& weights, const PoseVariances& pose,
                          const BallVariances& ball);

}  // namespace headstart::perception
