// The duel's state encoding (the dribble dimensions, then the opponent's bearing and distance with
// not-seen bins), the second robot's view of goal A, the kick-off starts, and a duel episode run
// through the one episode loop with both robots' transitions.

#include "tasks/duel.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "agents/dribble_agents.hpp"
#include "core/error.hpp"
#include "learn/encoding_text.hpp"
#include "smallest_fields.hpp"
#include "tasks/dribble_perception.hpp"
#include "tasks/episode_loop.hpp"

namespace headstart::tasks {
namespace {

std::shared_ptr<const sim::WorldSpec> Spec() {
  static const auto spec = std::make_shared<const sim::WorldSpec>(
      sim::DefaultWorldSpec(std::string(HEADSTART_SOURCE_DIR) + "/assets"));
  return spec;
}

TEST(DuelEncoding, AppendsTheOpponentToTheDribbleState) {
  const DuelSpec spec;
  const DuelEncoding duel(spec);
  const DribbleEncoding dribble(spec.dribble);
  // Opponent bearing: 3 bins + not seen; distance: 2 bins + not seen.
  EXPECT_EQ(duel.opponent_states(), 4 * 3);
  EXPECT_EQ(duel.states(), dribble.states() * 12);
  EXPECT_EQ(duel.names().back(), "opponent_distance");
  EXPECT_EQ(duel.names()[duel.names().size() - 2], "opponent_bearing");

  DuelObservation o;
  o.own.ball_range_m = 0.2;
  o.own.ball_bearing_rad = 0.0;
  o.own.goal_range_m = 2.0;
  o.own.goal_bearing_rad = 0.5;
  // Not seen: the last bin of both opponent dimensions, so the state is the dribble state's block
  // end.
  const int unseen = duel.Encode(o);
  EXPECT_EQ(unseen, dribble.Encode(o.own) * 12 + 3 * 3 + 2);
  EXPECT_EQ(duel.StateOf(dribble.Encode(o.own), 3 * 3 + 2), unseen);
  // Ahead and near: bearing bin 1 (-30..30 deg), distance bin 0 (< 0.6 m).
  o.opponent_range_m = 0.4;
  o.opponent_bearing_rad = 0.1;
  EXPECT_EQ(duel.Encode(o), dribble.Encode(o.own) * 12 + 1 * 3 + 0);
  // Left and far.
  o.opponent_range_m = 3.0;
  o.opponent_bearing_rad = 1.5;
  const std::vector<int> bins = duel.tabular().BinsOf(duel.Encode(o));
  EXPECT_EQ(bins[bins.size() - 2], 2);
  EXPECT_EQ(bins.back(), 1);
  // The stored encoding names every dimension.
  EXPECT_NE(duel.Text().find("opponent_bearing"), std::string::npos);
  EXPECT_NE(duel.Text().find("ball_bearing"), std::string::npos);
}

TEST(DuelEncoding, RawKeepsTheDribbleObservationFirst) {
  DuelObservation o;
  o.own.ball_range_m = 0.3;
  o.own.ball_bearing_rad = -0.2;
  o.opponent_range_m = 1.1;
  o.opponent_bearing_rad = 0.4;
  const VecX raw = DuelRaw(o);
  ASSERT_EQ(raw.size(), 6);
  const DribbleObservation back = DribbleObservationFromRaw(raw);  // what the FSM reads
  EXPECT_EQ(back.ball_range_m, 0.3);
  EXPECT_EQ(back.ball_bearing_rad, -0.2);
  EXPECT_TRUE(std::isnan(back.goal_range_m));
  EXPECT_EQ(raw[4], 1.1);
  EXPECT_EQ(raw[5], 0.4);
}

TEST(DuelEncoding, BadEdgesAndSideStepsNameTheKey) {
  DuelSpec spec;
  spec.opponent_distance_edges_m = {1.0};
  try {
    ValidateDuelSpec(spec);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("duel.opponent_distance_edges"), std::string::npos)
        << e.what();
  }
  DuelSpec steps;
  steps.robots = {sim::RobotKind::kHumanoid, sim::RobotKind::kHumanoid};
  steps.dribble.humanoid_side_steps = true;
  EXPECT_THROW(ValidateDuelSpec(steps), InputError);
}

// Robot 1 attacks goal A: from the centre facing -x it sees posts 1 and 2 as its goal ahead, and
// goal B's posts behind it are not its goal.
TEST(DuelPerception, TheSecondRobotAttacksGoalA) {
  const FieldSpec field;
  const DribbleSpec spec;
  const Pose2 pose{0.0, 0.0, kPi};
  DribblePerception goal_a(spec, field, pose, 0);
  DribblePerception goal_b(spec, field, pose, 1);
  CameraFrame frame;
  frame.time_s = 0.0;
  for (const int post : {0, 1}) {
    const RangeBearing rb = ToRangeBearing(pose, field.PostPosition(post));
    Detection d;
    d.object = static_cast<ObjectId>(post);
    d.range_m = rb.range;
    d.bearing_rad = rb.bearing;
    frame.detections.push_back(d);
  }
  goal_a.Update({}, 0.0, frame);
  goal_b.Update({}, 0.0, frame);
  const DribbleObservation a = goal_a.Observe(0.0);
  ASSERT_TRUE(a.goal_known());
  EXPECT_NEAR(a.goal_range_m, 0.5 * field.length_m, 1e-9);
  EXPECT_NEAR(a.goal_bearing_rad, 0.0, 1e-9);
  EXPECT_FALSE(goal_b.Observe(0.0).goal_known());

  // One post alone (its side unknown) is placed as in dribbling turned by 180 degrees: post 2 seen
  // by robot 1 gives what post 3 seen from the mirrored pose gives a dribbler of goal B.
  DribblePerception lone_a(spec, field, pose, 0);
  DribblePerception lone_b(spec, field, {0.0, 0.0, 0.0}, 1);
  for (const bool side_known : {true, false}) {
    CameraFrame one;
    one.detections.push_back(
        frame.detections[1]);  // post 2, at -y: on the left of a robot facing -x
    one.detections.back().side_known = side_known;
    lone_a.Update({}, 0.0, one);
    one.detections.back().object = ObjectId::kPost3;
    lone_b.Update({}, 0.0, one);
    const DribbleObservation la = lone_a.Observe(0.0), lb = lone_b.Observe(0.0);
    ASSERT_TRUE(la.goal_known());
    EXPECT_EQ(la.goal_range_m, lb.goal_range_m);
    EXPECT_EQ(la.goal_bearing_rad, lb.goal_bearing_rad);
    EXPECT_NEAR(la.goal_bearing_rad, 0.0, 0.05);  // toward the middle of the goal, not the post
  }
}

TEST(DuelStart, KickOffsRepeatAndPutEachRobotInItsHalf) {
  const FieldSpec field;
  const DuelSpec spec;
  for (int e = 0; e < 50; ++e) {
    const sim::WorldStart a = DrawDuelStart(field, spec, 7, 1, e, kDuelStart);
    const sim::WorldStart b = DrawDuelStart(field, spec, 7, 1, e, kDuelStart);
    ASSERT_EQ(a.robots.size(), 2u);
    EXPECT_EQ(a.ball_position, b.ball_position);
    EXPECT_EQ(a.robots[0].pose.x, b.robots[0].pose.x);
    EXPECT_LT(a.robots[0].pose.x, 0.0);
    EXPECT_GT(a.robots[1].pose.x, 0.0);
    EXPECT_EQ(a.robots[0].team, 0);
    EXPECT_EQ(a.robots[1].team, 1);
    EXPECT_LT(std::abs(a.ball_position.x()), 0.31);
  }
  EXPECT_NE(DrawDuelStart(field, spec, 7, 1, 0, kDuelStart).ball_position,
            DrawDuelStart(field, spec, 7, 1, 0, kDuelEvalStart).ball_position);
}

// Training, expert and evaluation kick-offs are found on the smallest field the config allows,
// each robot in its own half.
TEST(DuelStart, KickOffsAreFoundOnTheSmallestField) {
  const DuelSpec spec;
  for (const FieldSpec& field : SmallestFields()) {
    for (const char* purpose : {kDuelStart, kDuelExpertStart, kDuelEvalStart}) {
      for (const std::uint64_t run_seed : {1u, 7u, 42u}) {
        for (const std::int64_t seed_index : {0, 3}) {
          for (std::int64_t e = 0; e < 200; ++e) {
            sim::WorldStart start;
            ASSERT_NO_THROW(start = DrawDuelStart(field, spec, run_seed, seed_index, e, purpose))
                << "goal width " << field.goal_width_m << ", " << purpose << ", seed " << run_seed
                << "/" << seed_index << ", episode " << e;
            EXPECT_TRUE(field.InsideLines(start.ball_position));
            EXPECT_LT(start.robots[0].pose.x, 0.0);
            EXPECT_GT(start.robots[1].pose.x, 0.0);
            for (const sim::RobotPlacement& robot : start.robots)
              EXPECT_TRUE(field.InsideLines(robot.pose.position()));
          }
        }
      }
    }
  }
}

// The duel's robots decide at dribble.decision_hz: refused unless a whole number of physics steps.
TEST(DuelRates, ARateThatIsNoWholeNumberOfStepsIsRefused) {
  auto world = std::make_shared<sim::WorldSpec>(*Spec());
  world->physics.physics_hz = 30;
  DuelSpec spec;
  spec.dribble.decision_hz = 60;
  try {
    DuelEnv env(world, spec, DuelProtocol{});
    FAIL() << "60 Hz decisions at 30 Hz physics were accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("dribble.decision_hz = 60 exceeds physics.hz = 30"),
              std::string::npos)
        << e.what();
  }
  spec.dribble.decision_hz = 3;
  EXPECT_NO_THROW(DuelEnv(world, spec, DuelProtocol{}));
}

// Two FSMs through the episode loop, twice: the same records (a fresh world per episode), both
// robots' rewards zero-sum at a goal, win/draw/loss exclusive, humanoid against RoboSapien.
TEST(DuelEnv, EpisodesRepeatAndOutcomesAreExclusive) {
  for (const sim::RobotKind opponent : {sim::RobotKind::kRoboSapien, sim::RobotKind::kHumanoid}) {
    DuelSpec spec;
    spec.robots = {sim::RobotKind::kRoboSapien, opponent};
    spec.episode_seconds = 25.0;
    DuelEnv env(Spec(), spec, {5, false});
    const int states = env.encoding().states();
    DribbleSpec s0 = spec.dribble, s1 = spec.dribble;
    s1.robot = opponent;
    agents::FsmExpert fsm0(s0, states, {}, 0.0, agents::FsmValues::kOffPolicy),
        fsm1(s1, states, {}, 0.0, agents::FsmValues::kOffPolicy);
    double contacts = 0.0;
    for (int e = 0; e < 3; ++e) {
      EpisodeRecord records[2];
      for (auto& record : records) {
        AgentSlot slots[2] = {{&fsm0, RandomStream(1)}, {&fsm1, RandomStream(2)}};
        record = RunEpisode(env, {3, 0, e}, slots, true);
      }
      ASSERT_EQ(records[0].measurements.size(), records[1].measurements.size());
      for (std::size_t m = 0; m < records[0].measurements.size(); ++m) {
        EXPECT_EQ(records[0].measurements[m], records[1].measurements[m]);
      }
      const auto value = [&](const std::string& name) {
        for (const auto& [n, v] : records[0].measurements)
          if (n == name) return v;
        ADD_FAILURE() << name;
        return 0.0;
      };
      EXPECT_EQ(value("win_count") + value("loss_count") + value("draw_count"), 1.0);
      EXPECT_EQ(records[0].goals, static_cast<std::int64_t>(value("win_count")));
      EXPECT_LE(value(env.labels()[0] + "_possession_s") + value(env.labels()[1] + "_possession_s"),
                records[0].sim_seconds + 1e-9);
      EXPECT_EQ(value("diverged_count"), 0.0);
      contacts += value("robot_contact_count");
      if (value("win_count") > 0) {
        EXPECT_GT(records[0].final_reward, 0.0);
      }
      if (value("loss_count") > 0) {
        EXPECT_LT(records[0].final_reward, 0.0);
      }
    }
    // Two FSMs racing for a ball at the centre spot run into each other.
    EXPECT_GT(contacts, 0.0) << sim::RobotName(opponent);
  }
}

}  // namespace
}  // namespace headstart::tasks
