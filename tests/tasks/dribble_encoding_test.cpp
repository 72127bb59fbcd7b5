// The dribble state encoding maps observations to bins and back consistently, with not-seen bins,
// and the episode's start states depend on (run seed, seed index, episode) only.

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "learn/encoding_text.hpp"
#include "sim/world.hpp"
#include "smallest_fields.hpp"
#include "tasks/dribble.hpp"

namespace headstart::tasks {
namespace {

TEST(DribbleEncoding, RepresentativesEncodeToTheirOwnState) {
  for (const bool goal_distance : {false, true}) {
    DribbleSpec spec;
    if (goal_distance) spec.goal_distance_edges_m = {0.0, 1.5, 10.0};
    const DribbleEncoding encoding(spec);
    EXPECT_EQ(encoding.states(), goal_distance ? 6 * 4 * 6 * 3 : 6 * 4 * 6);
    for (int s = 0; s < encoding.states(); ++s) {
      EXPECT_EQ(encoding.Encode(encoding.Representative(s)), s) << "state " << s;
    }
  }
}

TEST(DribbleEncoding, NotSeenGoesToTheNotSeenBins) {
  const DribbleSpec spec;
  const DribbleEncoding encoding(spec);
  DribbleObservation nothing;
  const std::vector<int> bins = encoding.tabular().BinsOf(encoding.Encode(nothing));
  EXPECT_EQ(bins, (std::vector<int>{5, 3, 5}));
  DribbleObservation ball_only;
  ball_only.ball_range_m = 0.2;
  ball_only.ball_bearing_rad = 0.0;
  const std::vector<int> b = encoding.tabular().BinsOf(encoding.Encode(ball_only));
  EXPECT_EQ(b, (std::vector<int>{2, 0, 5}));  // ahead, near, goal not seen
}

TEST(DribbleEncoding, BinsFollowTheEdges) {
  const DribbleSpec spec;
  const DribbleEncoding encoding(spec);
  DribbleObservation o;
  o.ball_range_m = 0.5;               // 0.35..1.0 -> bin 1
  o.ball_bearing_rad = DegToRad(30);  // 15..45 deg -> bin 3
  o.goal_range_m = 2.0;
  o.goal_bearing_rad = DegToRad(-20);  // -40..-10 deg -> bin 1
  EXPECT_EQ(encoding.tabular().BinsOf(encoding.Encode(o)), (std::vector<int>{3, 1, 1}));
  // Beyond the last edge is clamped into the last regular bin, never into not-seen.
  o.ball_range_m = 100.0;
  EXPECT_EQ(encoding.tabular().BinsOf(encoding.Encode(o))[1], 2);
}

TEST(DribbleEncoding, TextNamesTheDimensionsAndRoundTrips) {
  const DribbleSpec spec;
  const DribbleEncoding encoding(spec);
  const learn::ParsedEncoding parsed = learn::ParseEncodingText(encoding.Text());
  EXPECT_EQ(parsed.names,
            (std::vector<std::string>{"ball_bearing", "ball_distance", "goal_bearing"}));
  ASSERT_EQ(parsed.bins.size(), 3u);
  EXPECT_EQ(parsed.bins[1].edges, spec.ball_distance_edges_m);
  EXPECT_TRUE(parsed.bins[1].has_not_seen_bin);
}

TEST(DribbleEncoding, BadEdgesNameTheKey) {
  DribbleSpec spec;
  spec.ball_distance_edges_m = {1.0, 0.5};
  try {
    ValidateDribbleSpec(spec);
    FAIL() << "descending edges accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("dribble.ball_distance_edges"), std::string::npos)
        << e.what();
  }
}

TEST(DribbleActions, SharedNamesForBothRobots) {
  DribbleSpec spec;
  const auto robosapien = DribbleActionNames(spec);
  spec.robot = sim::RobotKind::kHumanoid;
  EXPECT_EQ(DribbleActionNames(spec), robosapien);
  EXPECT_EQ(robosapien, (std::vector<std::string>{"walk_slow", "walk_fast", "turn_left",
                                                  "turn_right", "stop"}));
  spec.humanoid_side_steps = true;
  EXPECT_EQ(DribbleActionNames(spec).size(), 7u);
  spec.action_set = DribbleActionSet::kMacro;
  EXPECT_EQ(DribbleActionNames(spec),
            (std::vector<std::string>{"behind_ball", "to_goal", "turn_left", "turn_right"}));
}

TEST(DribbleStarts, DependOnSeedIndexAndEpisodeOnly) {
  const FieldSpec field;
  for (const DribbleStarts starts : {DribbleStarts::kEasy, DribbleStarts::kAttackingHalf,
                                     DribbleStarts::kField, DribbleStarts::kFieldFacingAway}) {
    DribbleSpec spec;
    spec.starts = starts;
    const sim::WorldStart a = DrawDribbleStart(field, spec, 3, 1, 7);
    const sim::WorldStart b = DrawDribbleStart(field, spec, 3, 1, 7);
    const sim::WorldStart c = DrawDribbleStart(field, spec, 3, 1, 8);
    EXPECT_EQ(a.ball_position, b.ball_position);
    ASSERT_EQ(a.robots.size(), 1u);  // the dribbler alone
    EXPECT_EQ(a.robots[0].kind, sim::RobotKind::kRoboSapien);
    EXPECT_EQ(a.robots[0].pose.x, b.robots[0].pose.x);
    EXPECT_NE(a.ball_position, c.ball_position);
    EXPECT_TRUE(field.InsideLines(a.ball_position));
    EXPECT_TRUE(field.InsideLines(a.robots[0].pose.position()));
  }
}

// Every start set, for learners and experts, finds its starts on the smallest field (the config
// refuses smaller ones, so its rejection sampling never gives up on a config's field).
TEST(DribbleStarts, EveryStartSetFindsItsStartsOnTheSmallestField) {
  for (const FieldSpec& field : SmallestFields()) {
    for (const DribbleStarts starts : {DribbleStarts::kEasy, DribbleStarts::kAttackingHalf,
                                       DribbleStarts::kField, DribbleStarts::kFieldFacingAway}) {
      DribbleSpec spec;
      spec.starts = starts;
      for (const char* purpose : {kDribbleLearnerStart, kDribbleExpertStart}) {
        for (const std::uint64_t run_seed : {1u, 7u, 42u}) {
          for (const std::int64_t seed_index : {0, 3}) {
            for (std::int64_t e = 0; e < 200; ++e) {
              sim::WorldStart start;
              ASSERT_NO_THROW(start =
                                  DrawDribbleStart(field, spec, run_seed, seed_index, e, purpose))
                  << "goal width " << field.goal_width_m << ", starts " << static_cast<int>(starts)
                  << ", " << purpose << ", seed " << run_seed << "/" << seed_index << ", episode "
                  << e;
              EXPECT_TRUE(field.InsideLines(start.ball_position));
              EXPECT_TRUE(field.InsideLines(start.robots[0].pose.position()));
              if (starts == DribbleStarts::kAttackingHalf) {
                EXPECT_GE(start.ball_position.x(), 0.3);
              }
            }
          }
        }
      }
    }
  }
}

// The hard start set: goal B is never within kFacingAwayMinBearingRad of the robot's heading, and
// ball and robot spread over both halves of the field.
TEST(DribbleStarts, FacingAwayKeepsGoalBOutOfTheRobotsFront) {
  const FieldSpec field;
  DribbleSpec spec;
  spec.starts = DribbleStarts::kFieldFacingAway;
  double min_bearing = kPi, max_bearing = 0.0;
  int own_half = 0;
  for (int e = 0; e < 400; ++e) {
    const sim::WorldStart start = DrawDribbleStart(field, spec, 5, 0, e);
    const Pose2& robot = start.robots[0].pose;
    const Vec2 to_goal = field.GoalCentre(1) - robot.position();
    const double bearing = std::abs(WrapAngle(std::atan2(to_goal.y(), to_goal.x()) - robot.phi));
    min_bearing = std::min(min_bearing, bearing);
    max_bearing = std::max(max_bearing, bearing);
    own_half += start.ball_position.x() < 0.0;
  }
  EXPECT_GE(min_bearing, kFacingAwayMinBearingRad - 1e-9);
  EXPECT_LT(min_bearing, kFacingAwayMinBearingRad + 0.05);  // the bound is reached
  EXPECT_GT(max_bearing, kPi - 0.05);                       // and so is facing straight away
  EXPECT_GT(own_half, 100);                                 // anywhere: also in goal A's half
}

// A rate runs as a whole number of physics steps or is refused with the nearest allowed rates,
// never rounded to another one (7 Hz at 100 Hz physics would be 14 steps, 7.14 Hz).
TEST(DribbleRates, ARateIsAWholeNumberOfPhysicsStepsOrRefused) {
  // {rate, physics rate}: whole numbers of steps, also for a physics rate that is no integer.
  const std::vector<std::pair<double, double>> whole = {
      {2, 240}, {8, 240}, {60, 240},        {240, 240},        {0.1, 240},
      {30, 30}, {4, 100}, {100.0 / 7, 100}, {333.3 / 3, 333.3}};
  for (const auto& [hz, physics_hz] : whole)
    EXPECT_EQ(StepRateProblem(hz, physics_hz, "r", "p"), "") << hz << " at " << physics_hz;
  EXPECT_EQ(PhysicsStepsPer(2, 240), 120);
  EXPECT_EQ(PhysicsStepsPer(100.0 / 7, 100), 7);
  const std::string seven = StepRateProblem(7, 100, "dribble.decision_hz = 7", "physics.hz = 100");
  EXPECT_EQ(seven,
            "dribble.decision_hz = 7 is not a whole number of physics steps at physics.hz = 100 "
            "(14.2857 steps per period; it would run at 7.14285714286 Hz): allowed physics.hz / n "
            "for a whole number n >= 1 of physics steps per period, the nearest 7.14285714286 Hz "
            "(14 steps) and 6.66666666667 Hz (15 steps)");
  // Typed back as the message writes it, the nearest rate is allowed.
  EXPECT_EQ(StepRateProblem(7.14285714286, 100, "r", "p"), "");
  const std::string above = StepRateProblem(60, 30, "dribble.decision_hz = 60", "physics.hz = 30");
  EXPECT_EQ(above,
            "dribble.decision_hz = 60 exceeds physics.hz = 30 (a period is at least one physics "
            "step; it would run at 30 Hz): allowed physics.hz / n for a whole number n >= 1 of "
            "physics steps per period, the nearest 30 Hz (1 step)");
  // Only the nearest rates inside the key's range are offered (65 Hz is above 60).
  const std::string ranged = StepRateProblem(59, 130, "r", "p", 0.1, 60);
  EXPECT_NE(ranged.find("it would run at 65 Hz"), std::string::npos) << ranged;
  EXPECT_EQ(ranged.substr(ranged.find("the nearest")), "the nearest 43.3333333333 Hz (3 steps)");
}

// The message a DribbleEnv of these specs refuses to be built with ("" if it is built).
std::string RefusalOf(const std::shared_ptr<sim::WorldSpec>& world, const DribbleSpec& spec) {
  try {
    DribbleEnv env(world, spec, DribbleProtocol{});
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(DribbleRates, EnvironmentsRefuseARateThatIsNoWholeNumberOfSteps) {
  auto world = std::make_shared<sim::WorldSpec>(
      sim::DefaultWorldSpec(std::string(HEADSTART_SOURCE_DIR) + "/assets"));
  world->physics.physics_hz = 100;
  DribbleSpec spec;
  spec.macro_hz = 8;  // 12.5 steps, but primitives do not read it
  EXPECT_NO_THROW(DribbleEnv(world, spec, DribbleProtocol{}));
  spec.decision_hz = 7;
  const std::string seven = RefusalOf(world, spec);
  EXPECT_NE(seven.find("dribble.decision_hz = 7 is not a whole number of physics steps at "
                       "physics.hz = 100"),
            std::string::npos)
      << "7 Hz at 100 Hz physics: " << seven;
  spec.decision_hz = 2;
  spec.action_set = DribbleActionSet::kMacro;
  EXPECT_THROW(DribbleEnv(world, spec, DribbleProtocol{}), InputError);
  spec.macro_hz = 10;
  EXPECT_NO_THROW(DribbleEnv(world, spec, DribbleProtocol{}));
  // 20 steps a controller update do not divide a decision of 50: its last update would be 10.
  spec.macro_hz = 5;
  const std::string five = RefusalOf(world, spec);
  EXPECT_NE(five.find("dribble.macro_hz = 5 does not divide the decisions of "
                      "dribble.decision_hz = 2"),
            std::string::npos)
      << "5 Hz macro updates in 2 Hz decisions at 100 Hz physics: " << five;
}

// A decision runs as whole controller updates of a macro-action: none is cut short, and none is
// slower than the decisions (it would update once a decision, at their rate).
TEST(DribbleRates, MacroUpdatesDivideADecision) {
  EXPECT_EQ(MacroRateProblem(120, 30, 240, "m", "d", "p"), "");
  EXPECT_EQ(MacroRateProblem(120, 120, 240, "m", "d", "p"), "");
  EXPECT_EQ(MacroRateProblem(120, 1, 240, "m", "d", "p"), "");
  EXPECT_EQ(MacroRateProblem(120, 48, 240, "dribble.macro_hz = 5", "dribble.decision_hz = 2",
                             "physics.hz = 240"),
            "dribble.macro_hz = 5 does not divide the decisions of dribble.decision_hz = 2 at "
            "physics.hz = 240 (120 steps a decision, 48 steps a controller update: a decision's "
            "last update would be 24 "
            "steps): allowed physics.hz / n for a whole number n of physics steps dividing a "
            "decision, the nearest 4 Hz (60 steps) and 6 Hz (40 steps)");
  const std::string slower = MacroRateProblem(120, 240, 240, "m", "d", "p");
  EXPECT_NE(slower.find("it would update once a decision, at 2 Hz"), std::string::npos) << slower;
  EXPECT_EQ(slower.substr(slower.find("the nearest")), "the nearest 2 Hz (120 steps)");
  // Only rates inside the key's range are offered: 6 Hz (40 steps) is above 5.
  const std::string ranged = MacroRateProblem(120, 48, 240, "m", "d", "p", 0.5, 5);
  EXPECT_EQ(ranged.substr(ranged.find("the nearest")), "the nearest 4 Hz (60 steps)");
}

// An expert's test passes replay the same learners' starts: episode T + k E + i starts where
// T + i does, and its record carries the pass's phase.
TEST(DribbleProtocol, TestPassesShareTheirStarts) {
  DribbleProtocol protocol;
  protocol.training_episodes = 5;
  protocol.expert = true;
  protocol.test_episodes = 3;
  protocol.test_phases = {"test", "test_qhat", "test_random"};
  EXPECT_EQ(DribbleTestPass(protocol, 4), -1);
  EXPECT_EQ(DribbleTestPass(protocol, 5), 0);
  EXPECT_EQ(DribbleTestPass(protocol, 8), 1);
  EXPECT_EQ(DribbleTestPass(protocol, 13), 2);
  // Past the last pass (an open-ended env from Python, never a farm job): the last pass.
  EXPECT_EQ(DribbleTestPass(protocol, 14), 2);
  EXPECT_EQ(DribbleTestPass(protocol, 1000), 2);
  protocol.test_episodes = 0;  // one open-ended pass (learners, teleop)
  EXPECT_EQ(DribbleTestPass(protocol, 1000), 0);

  protocol.test_episodes = 3;
  const auto world = std::make_shared<const sim::WorldSpec>(
      sim::DefaultWorldSpec(std::string(HEADSTART_SOURCE_DIR) + "/assets"));
  DribbleSpec spec;
  spec.episode_seconds = 1.0;
  DribbleEnv env(world, spec, protocol);
  const auto start_of = [&](std::int64_t episode) {
    env.Reset({9, 2, episode});
    return std::pair{env.world().BallPosition(), env.world().RobotPose(sim::RobotId{0}).phi};
  };
  EXPECT_EQ(start_of(6), start_of(9));
  EXPECT_EQ(start_of(6), start_of(12));
  EXPECT_NE(start_of(6), start_of(7));
  EXPECT_NE(start_of(4), start_of(5));  // the last training start is the expert's own
}

}  // namespace
}  // namespace headstart::tasks
