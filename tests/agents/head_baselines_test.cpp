// The farm-side head baselines on hand-built filter states: Infogain picks the look that its UKF
// predicts to help most (and not one the camera cannot detect); Rules follows its documented lines.

#include "agents/head_baselines.hpp"

#include <gtest/gtest.h>

#include "agents/head_agents.hpp"
#include "core/error.hpp"
#include "perception/localisation_reward.hpp"
#include "sim/camera.hpp"
#include "sim/robot_model.hpp"

namespace headstart::agents {
namespace {

constexpr int kPost1 = 0, kPost2 = 1, kPost3 = 2, kPost4 = 3, kBall = 4;

// A robot at (1.5, 0.5) facing +y: posts 3 and 4 (goal B) 1.5-2 m away on its right, posts 1 and
// 2 about 4.5 m away on its left, all within the pan limit; the ball 0.6 m ahead.
struct Scene {
  FieldSpec field;
  perception::PoseFilter pose{field, {}, {1.5, 0.5, 0.5 * kPi}};
  perception::BallFilter ball;
  sim::CameraModel camera = sim::DefaultCamera(sim::RobotKind::kHumanoid);

  Scene() {
    SetPoseSigmas(0.15, 0.15, 0.05);
    // The ball is certain: 2 cm sigma, at rest.
    Eigen::Vector4d mean(1.5, 1.1, 0.0, 0.0);
    ball.Reset(mean, Eigen::Vector4d(4e-4, 4e-4, 1e-4, 1e-4).asDiagonal().toDenseMatrix());
  }
  void SetPoseSigmas(double sx, double sy, double sphi) {
    pose.Reset({1.5, 0.5, 0.5 * kPi},
               Eigen::Vector3d(sx * sx, sy * sy, sphi * sphi).asDiagonal().toDenseMatrix());
  }
  tasks::HeadBelief Belief() const {
    tasks::HeadBelief b;
    b.field = &field;
    b.pose_filter = &pose;
    b.ball_filter = &ball;
    b.camera = &camera;
    b.unseen_s = {1.0, 1.0, 1.0, 1.0, 0.5};
    b.head_turn_rad = {1.5, 1.8, 1.4, 2.3, 0.2};
    b.travel_s = {0.3, 0.36, 0.28, 0.46, 0.04};
    return b;
  }
  double RobotUncertaintyAfter(int post) const {
    const RangeBearing z = ToRangeBearing(pose.pose(), field.PostPosition(post));
    const Eigen::Matrix3d after = pose.CovarianceAfterSighting(
        post, sim::RangeSigma(camera, z.range), sim::BearingSigma(camera, z.range));
    return perception::RobotUncertainty({}, {after(0, 0), after(1, 1), after(2, 2)});
  }
};

TEST(Infogain, PicksThePostThatHalvesThePoseUncertainty) {
  Scene scene;
  const double now = scene.pose.Uncertainty({});
  // The premise: post 3 would halve the robot's uncertainty, post 1 would not, the ball is certain.
  ASSERT_LT(scene.RobotUncertaintyAfter(kPost3), 0.5 * now);
  ASSERT_GT(scene.RobotUncertaintyAfter(kPost1), 0.5 * now);
  ASSERT_LT(scene.ball.Uncertainty({}), 0.01);
  const learn::ActionMask allowed = {true, false, true, false, true};
  RandomStream random(1);
  EXPECT_EQ(ChooseByInfogain({}, scene.Belief(), allowed, random), kPost3);
  const auto looks = PredictLooks({}, scene.Belief(), allowed);
  EXPECT_GT(looks[kPost3].expected_gain, looks[kPost1].expected_gain);
  EXPECT_GT(looks[kPost3].expected_gain, 5.0 * looks[kBall].expected_gain);
  EXPECT_EQ(looks[kPost2].score, 0.0);  // not allowed: not predicted
}

TEST(Infogain, DoesNotPickAPostTheCameraCannotDetect) {
  Scene scene;
  // A camera that sees 1 m far: detection probability 0 for post 3 (1.5 m), the ball (0.6 m) stays.
  scene.camera.max_range_m = 1.0;
  const learn::ActionMask allowed = {true, false, true, false, true};
  const auto looks = PredictLooks({}, scene.Belief(), allowed);
  EXPECT_EQ(looks[kPost3].detection_probability, 0.0);
  EXPECT_EQ(looks[kPost3].expected_gain, 0.0);
  EXPECT_GT(looks[kBall].detection_probability, 0.0);
  RandomStream random(1);
  EXPECT_NE(ChooseByInfogain({}, scene.Belief(), allowed, random), kPost3);
}

TEST(Infogain, TravelTimeCostsTheBestGainPerDecisionLost) {
  Scene scene;
  const learn::ActionMask allowed = {false, false, true, true, false};
  tasks::HeadBelief b = scene.Belief();
  const auto looks = PredictLooks({}, b, allowed);
  const double best = std::max(looks[kPost3].expected_gain, looks[kPost4].expected_gain);
  EXPECT_NEAR(looks[kPost4].decisions_lost, 0.46 / 0.5, 1e-12);
  EXPECT_NEAR(looks[kPost4].score,
              looks[kPost4].expected_gain - looks[kPost4].decisions_lost * best, 1e-12);
  // Deterministic: the same belief gives the same choice whatever the random stream.
  RandomStream a(1), c(99);
  EXPECT_EQ(ChooseByInfogain({}, b, allowed, a), ChooseByInfogain({}, b, allowed, c));
  // A post across the head's whole range costs more than it gains: the nearer one wins.
  b.travel_s[kPost3] = 5.0;
  RandomStream r(1);
  EXPECT_EQ(ChooseByInfogain({}, b, allowed, r), kPost4);
}

TEST(Rules, LostRobotLooksAtTheLongestUnseenPostNearestInHeadTurn) {
  Scene scene;
  scene.pose.ResetWide();
  ASSERT_TRUE(scene.pose.lost());
  tasks::HeadBelief b = scene.Belief();
  b.unseen_s = {1e6, 1e6, 1e6, 3.0, 1e6};  // post 4 was seen 3 s ago, the others never
  RandomStream random(1);
  const learn::ActionMask all = learn::AllowAll(5);
  EXPECT_EQ(ChooseByRules({}, b, all, random), kPost3);  // 1.4 rad: the nearest of posts 1-3
  b.head_turn_rad[kPost1] = 0.3;
  EXPECT_EQ(ChooseByRules({}, b, all, random), kPost1);
  // Unseen times within the tolerance count as equally long.
  b.unseen_s = {3.0, 3.05, 1.0, 1.0, 0.0};
  b.head_turn_rad = {1.0, 0.6, 0.1, 0.1, 0.1};
  EXPECT_EQ(ChooseByRules({}, b, all, random), kPost2);
  RulesParams strict;
  strict.unseen_tolerance_s = 0.0;
  EXPECT_EQ(ChooseByRules(strict, b, all, random), kPost2);
  b.unseen_s = {3.05, 3.0, 1.0, 1.0, 0.0};
  EXPECT_EQ(ChooseByRules(strict, b, all, random), kPost1);
}

TEST(Rules, PoorlyLocalisedRobotLocalisesFirst) {
  Scene scene;
  scene.SetPoseSigmas(0.5, 0.5, 0.3);  // uncertainty 1.84 > 0.22
  ASSERT_GT(scene.pose.Uncertainty({}), RulesParams{}.pose_uncertainty_max);
  RandomStream random(1);
  const int a = ChooseByRules({}, scene.Belief(), learn::AllowAll(5), random);
  EXPECT_LT(a, kPostCount);
  EXPECT_EQ(a, kPost3);  // all unseen 1 s: the nearest turn
}

TEST(Rules, LocalisedRobotLooksForAnUncertainBallThenTracksIt) {
  Scene scene;
  scene.SetPoseSigmas(0.05, 0.05, 0.05);
  ASSERT_LT(scene.pose.Uncertainty({}), RulesParams{}.pose_uncertainty_max);
  const learn::ActionMask all = learn::AllowAll(5);
  RandomStream random(1);
  // Ball certain, posts seen 1 s ago (< 2 s): track the ball.
  EXPECT_EQ(ChooseByRules({}, scene.Belief(), all, random), kBall);
  // A post unseen for longer than the interval: glance at it.
  tasks::HeadBelief b = scene.Belief();
  b.unseen_s[kPost2] = 2.5;
  EXPECT_EQ(ChooseByRules({}, b, all, random), kPost2);
  // The ball unknown (never seen), or uncertain: look for it, even with a post overdue.
  perception::BallFilter unknown;
  b.ball_filter = &unknown;
  EXPECT_EQ(ChooseByRules({}, b, all, random), kBall);
  perception::BallFilter uncertain;
  uncertain.Reset(Eigen::Vector4d(1.5, 1.1, 0, 0),
                  Eigen::Vector4d(0.1, 0.1, 0.1, 0.1).asDiagonal().toDenseMatrix());
  ASSERT_GT(uncertain.Uncertainty({}), RulesParams{}.ball_uncertainty_max);
  b.ball_filter = &uncertain;
  EXPECT_EQ(ChooseByRules({}, b, all, random), kBall);
}

TEST(Rules, RespectsLambda) {
  Scene scene;
  scene.SetPoseSigmas(0.05, 0.05, 0.05);
  RandomStream random(1);
  // The ball out of reach: a post even though the ball would be tracked.
  EXPECT_EQ(ChooseByRules({}, scene.Belief(), {false, true, false, true, false}, random), kPost2);
  // Only the ball allowed: the ball even though the robot is lost.
  scene.pose.ResetWide();
  EXPECT_EQ(ChooseByRules({}, scene.Belief(), {false, false, false, false, true}, random), kBall);
}

TEST(HeadBaselines, AreHeadAgentKindsThatReadTheFilters) {
  for (const char* name : {"rules", "infogain"}) {
    HeadAgentParams p;
    p.kind = ParseHeadAgentKind(name);
    p.order = 3;
    HeadAgent agent(p);
    EXPECT_TRUE(agent.reads_filters());
    EXPECT_FALSE(agent.learns());
    EXPECT_FALSE(agent.motivated());
    EXPECT_EQ(agent.q_weights().size(), 0);
    Scene scene;
    scene.SetPoseSigmas(0.5, 0.5, 0.3);
    const learn::ActionMask all = learn::AllowAll(5);
    RandomStream random(1), same(1);
    const int expected = agent.kind() == HeadAgentKind::kRules
                             ? ChooseByRules({}, scene.Belief(), all, same)
                             : ChooseByInfogain({}, scene.Belief(), all, same);
    EXPECT_EQ(agent.Choose(VecX::Zero(10), scene.Belief(), all, false, random), expected) << name;
    EXPECT_THROW(agent.Choose(VecX::Zero(10), all, false, random), InternalError) << name;
  }
  HeadAgentParams bad;
  bad.rules.post_interval_s = -1.0;
  EXPECT_THROW(ValidateHeadAgentParams(bad), InputError);
  bad = {};
  bad.infogain.decision_seconds = 0.0;
  EXPECT_THROW(ValidateHeadAgentParams(bad), InputError);
}

}  // namespace
}  // namespace headstart::agents
