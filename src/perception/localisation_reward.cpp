#include "perception/localisation_reward.hpp"

#include <cmath>
#include <sstream>

#include "core/error.hpp"

namespace headstart::perception {
namespace {

void CheckWeight(const char* key, double value) {
  if (std::isfinite(value) && value >= 0.0) return;
  std::ostringstream error;
  error << "uncertainty weight " << key << " must be finite and >= 0, got " << value;
  throw InputError(error.str());
}

}  // namespace

void ValidateUncertaintyWeights(const UncertaintyWeights& weights) {
  CheckWeight("c_r", weights.c_r);
  CheckWeight("c_phi", weights.c_phi);
  CheckWeight("c_b", weights.c_b);
}

double RobotUncertainty(const UncertaintyWeights& weights, const PoseVariances& pose) {
  return weights.c_r * (pose.x + pose.y) + weights.c_phi * pose.phi;
}

double BallUncertainty(const UncertaintyWeights& weights, const BallVariances& ball) {
  return weights.c_b * (ball.x + ball.y);
}

double LocalisationReward(const UncertaintyWeights& weights, const PoseVariances& pose,
                          const BallVariances& ball) {
  return 0.5 *
         (std::exp(-BallUncertainty(weights, ball)) + std::exp(-RobotUncertainty(weights, pose)));
}

}  // namespace headstart::perception
