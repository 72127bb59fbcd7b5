#include "perception/localisation_reward.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"

namespace headstart::perception {
namespace {

TEST(LocalisationReward, EqualsEquationTwoForGivenVariances) {
  const UncertaintyWeights w{1.5, 3.0, 4.0};
  const PoseVariances pose{0.04, 0.09, 0.02};
  const BallVariances ball{0.01, 0.25};
  const double robot_term = 1.5 * (0.04 + 0.09) + 3.0 * 0.02;
  const double ball_term = 4.0 * (0.01 + 0.25);
  EXPECT_DOUBLE_EQ(RobotUncertainty(w, pose), robot_term);
  EXPECT_DOUBLE_EQ(BallUncertainty(w, ball), ball_term);
  EXPECT_DOUBLE_EQ(LocalisationReward(w, pose, ball),
                   0.5 * (std::exp(-ball_term) + std::exp(-robot_term)));
  EXPECT_DOUBLE_EQ(LocalisationReward(w, {}, {}), 1.0);
}

TEST(LocalisationReward, DefaultsSeparateWellLocalisedFromLost) {
  const UncertaintyWeights w;
  const double s5 = DegToRad(5.0), s45 = DegToRad(45.0);
  const double good = LocalisationReward(w, {0.01, 0.01, s5 * s5}, {0.01, 0.01});
  const double lost = LocalisationReward(w, {1.0, 1.0, s45 * s45}, {1.0, 1.0});
  EXPECT_NEAR(good, 0.9, 0.02);
  EXPECT_LT(lost, 0.01);
  // Seeing only the ball (robot lost) is worth about half.
  EXPECT_NEAR(LocalisationReward(w, {1.0, 1.0, s45 * s45}, {0.01, 0.01}), 0.45, 0.02);
}

TEST(LocalisationReward, NegativeOrNonFiniteWeightsAreRejected) {
  EXPECT_NO_THROW(ValidateUncertaintyWeights({}));
  EXPECT_THROW(ValidateUncertaintyWeights({-1.0, 1.0, 1.0}), InputError);
  EXPECT_THROW(ValidateUncertaintyWeights({1.0, NAN, 1.0}), InputError);
  EXPECT_THROW(ValidateUncertaintyWeights({1.0, 1.0, INFINITY}), InputError);
}

}  // namespace
}  // namespace headstart::perception
