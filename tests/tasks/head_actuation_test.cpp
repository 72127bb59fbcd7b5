// The head-actuation MDP: Lambda(s), the reward, the state encoding, starts and the look-at action.

#include "tasks/head_actuation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/error.hpp"
#include "learn/encoding_text.hpp"
#include "smallest_fields.hpp"

namespace headstart::tasks {
namespace {

std::shared_ptr<const sim::WorldSpec> Spec() {
  static const auto spec = std::make_shared<const sim::WorldSpec>(
      sim::DefaultWorldSpec(std::string(HEADSTART_SOURCE_DIR) + "/assets"));
  return spec;
}

constexpr int kBall = kPostCount;

TEST(HeadLambda, ExcludesPostsBehindTheHeadLimits) {
  const FieldSpec field;
  // At the centre facing goal B (+x): goal A's posts are at ~165 deg, beyond the 135 deg pan limit.
  const learn::ActionMask allowed =
      ReachableObjects(field, Pose2{0.0, 0.0, 0.0}, false, Vec2(1.0, 0.0), true, DegToRad(135.0));
  EXPECT_FALSE(allowed[0]);
  EXPECT_FALSE(allowed[1]);
  EXPECT_TRUE(allowed[2]);
  EXPECT_TRUE(allowed[3]);
  EXPECT_TRUE(allowed[kBall]);
}

TEST(HeadLambda, ExcludesABallBehindTheRobot) {
  const FieldSpec field;
  const learn::ActionMask allowed =
      ReachableObjects(field, Pose2{0.0, 0.0, 0.0}, false, Vec2(-1.0, 0.1), true, DegToRad(135.0));
  EXPECT_FALSE(allowed[kBall]);
  // The same ball is reachable with a wider pan limit.
  EXPECT_TRUE(ReachableObjects(field, Pose2{0.0, 0.0, 0.0}, false, Vec2(-1.0, 0.1), true,
                               DegToRad(175.0))[kBall]);
}

TEST(HeadLambda, LostRobotAndUnknownBallMayReachEverything) {
  const FieldSpec field;
  const learn::ActionMask lost =
      ReachableObjects(field, Pose2{0.0, 0.0, 0.0}, true, Vec2(-1.0, 0.0), true, DegToRad(135.0));
  EXPECT_EQ(learn::CountAllowed(lost), kHeadActions);
  const learn::ActionMask unknown_ball =
      ReachableObjects(field, Pose2{0.0, 0.0, 0.0}, false, Vec2(-1.0, 0.0), false, DegToRad(135.0));
  EXPECT_TRUE(unknown_ball[kBall]);
  EXPECT_FALSE(unknown_ball[0]);
}

TEST(HeadLambda, NeverEmpty) {
  const FieldSpec field;
  // A 10 deg pan limit from a corner facing the wall reaches nothing: the nearest object is
  // allowed.
  const learn::ActionMask allowed = ReachableObjects(field, Pose2{0.0, 1.9, 0.5 * kPi}, false,
                                                     Vec2(0.0, -1.0), true, DegToRad(10.0));
  EXPECT_EQ(learn::CountAllowed(allowed), 1);
}

TEST(HeadReward, EqualsEquationTwo) {
  const perception::UncertaintyWeights w{2.0, 3.0, 4.0};
  const perception::PoseVariances pose{0.01, 0.04, 0.02};
  const perception::BallVariances ball{0.09, 0.16};
  const double expected =
      0.5 * (std::exp(-4.0 * (0.09 + 0.16)) + std::exp(-2.0 * (0.01 + 0.04) - 3.0 * 0.02));
  EXPECT_DOUBLE_EQ(HeadReward(w, pose, ball), expected);
  EXPECT_DOUBLE_EQ(HeadReward(w, {}, {}), 1.0);
  EXPECT_NEAR(HeadReward(w, {100, 100, 100}, {100, 100}), 0.0, 1e-12);
}

TEST(HeadReward, EpisodeRewardIsEquationTwoOfItsFilters) {
  HeadTaskParams params;
  const HeadEpisodeStart start = DrawHeadStart(Spec()->field, HeadPhase::kSoccer, 3, 0, 0);
  HeadEpisode episode(Spec(), params, start, 11);
  for (int d = 0; d < 3; ++d) {
    int action = 0;
    while (!episode.allowed()[static_cast<std::size_t>(action)]) ++action;
    const double r = episode.Act(action);
    const perception::PoseVariances pv = episode.pose_filter().Variances();
    const perception::BallVariances bv = episode.ball_filter().Variances();
    const auto& w = params.weights;
    const double expected = 0.5 * (std::exp(-w.c_b * (bv.x + bv.y)) +
                                   std::exp(-w.c_r * (pv.x + pv.y) - w.c_phi * pv.phi));
    EXPECT_NEAR(r, expected, 1e-12);
    EXPECT_GE(r, 0.0);
    EXPECT_LE(r, 1.0);
  }
}

TEST(HeadState, EncodingSquashesIntoTauAndRoundTripsAsText) {
  HeadTaskParams params;
  const learn::ContinuousEncoding e = HeadStateEncoding(params);
  ASSERT_EQ(e.dims.size(), static_cast<std::size_t>(kHeadStateDims));
  const std::vector<double> raw = {0.0, 7.0, 50.0, 0.3, 0.0, 0.0, 1e6, 2.0, 0.5, 3.0};
  const VecX x = e.Apply(raw);
  for (int i = 0; i < kHeadStateDims; ++i) {
    EXPECT_GE(x[i], 0.0);
    EXPECT_LE(x[i], params.tau);
  }
  // Priority tau (1 - exp(-c_p t / c)): 0 in view, tau when never seen.
  EXPECT_DOUBLE_EQ(x[5], 0.0);
  EXPECT_NEAR(x[6], params.tau, 1e-9);
  EXPECT_NEAR(x[7], params.tau * (1.0 - std::exp(-params.priority_cp * 2.0)), 1e-12);
  const learn::ParsedEncoding parsed =
      learn::ParseEncodingText(learn::EncodingText(e, HeadStateNames()));
  EXPECT_EQ(parsed.names, HeadStateNames());
}

// Soccer, fixed-position and test starts and the kidnapped positions are found on the smallest
// field the config allows, the ball in front of the robot and in range.
TEST(HeadStarts, AreFoundOnTheSmallestField) {
  const auto check = [](const FieldSpec& field, const HeadEpisodeStart& start) {
    EXPECT_TRUE(field.InsideLines(start.robot.position()));
    EXPECT_TRUE(field.InsideLines(start.ball));
    EXPECT_TRUE(field.InsideLines(start.opponent.position()));
    const RangeBearing seen = ToRangeBearing(start.robot, start.ball);
    EXPECT_GT(seen.range, 0.5);
    EXPECT_LT(std::abs(seen.bearing), DegToRad(120.0));
  };
  for (const FieldSpec& field : SmallestFields()) {
    for (const std::uint64_t run_seed : {1u, 7u, 42u}) {
      for (const std::int64_t seed_index : {0, 3}) {
        for (const HeadPhase phase : {HeadPhase::kSoccer, HeadPhase::kFixed, HeadPhase::kTest}) {
          for (std::int64_t e = 0; e < 200; ++e) {
            HeadEpisodeStart start;
            ASSERT_NO_THROW(start = DrawHeadStart(field, phase, run_seed, seed_index, e))
                << "goal width " << field.goal_width_m << ", " << HeadPhaseName(phase) << ", seed "
                << run_seed << "/" << seed_index << ", episode " << e;
            check(field, start);
          }
        }
        std::vector<HeadEpisodeStart> positions;
        ASSERT_NO_THROW(positions = KidnappedPositions(field, run_seed, seed_index, 200));
        ASSERT_EQ(positions.size(), 200u);
        for (const HeadEpisodeStart& start : positions) check(field, start);
      }
    }
  }
}

TEST(HeadStarts, KidnappedPositionsDependOnSeedIndexOnly) {
  const FieldSpec field;
  const auto a = KidnappedPositions(field, 5, 2, 15);
  const auto b = KidnappedPositions(field, 5, 2, 15);
  const auto fewer = KidnappedPositions(field, 5, 2, 4);
  const auto other = KidnappedPositions(field, 5, 3, 15);
  ASSERT_EQ(a.size(), 15u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].robot.x, b[i].robot.x);
    EXPECT_EQ(a[i].robot.phi, b[i].robot.phi);
    EXPECT_EQ(a[i].ball, b[i].ball);
    EXPECT_TRUE(a[i].start_lost);
    EXPECT_TRUE(field.InsideLines(a[i].robot.position()));
    EXPECT_TRUE(field.InsideLines(a[i].ball));
    if (i < fewer.size()) {
      EXPECT_EQ(a[i].robot.x, fewer[i].robot.x);
    }
  }
  EXPECT_NE(a[0].robot.x, other[0].robot.x);
}

TEST(HeadEpisodeRun, LookingAtTheBallShrinksItsUncertainty) {
  HeadTaskParams params;
  HeadEpisodeStart start;
  start.phase = HeadPhase::kFixed;
  start.robot = {-1.0, 0.0, 0.0};
  start.ball = {0.0, 0.3};
  start.start_lost = false;
  HeadEpisode episode(Spec(), params, start, 21);
  // Let the ball estimate go stale by looking at a post first.
  episode.Act(2);
  const double before = episode.raw_state()[4];
  episode.Act(kBall);
  EXPECT_LT(episode.raw_state()[4], before);
  EXPECT_EQ(episode.raw_state()[5 + kBall], 0.0);  // just seen: in view, priority 0
  EXPECT_EQ(episode.stats().chosen[kBall], 1);
  EXPECT_EQ(episode.stats().seen_target, 2);
  EXPECT_FALSE(episode.stats().diverged);
}

TEST(HeadEpisodeRun, KidnappedRobotRelocalisesByScanning) {
  HeadTaskParams params;
  const auto positions = KidnappedPositions(Spec()->field, 1, 0, 1);
  HeadEpisode episode(Spec(), params, positions[0], 5);
  EXPECT_TRUE(episode.pose_filter().lost());
  EXPECT_EQ(learn::CountAllowed(episode.allowed()), kHeadActions);
  const double r0 = episode.reward();
  double r = r0;
  for (int d = 0; d < 8; ++d) r = episode.Act(d % 4);
  EXPECT_GT(r, r0);
  EXPECT_GE(episode.stats().full_scans, 1);
}

TEST(HeadParams, BadValuesNameTheKey) {
  HeadTaskParams params;
  params.scan_seconds = 0.0;
  try {
    ValidateHeadTaskParams(params);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("head.scan_seconds"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace headstart::tasks
