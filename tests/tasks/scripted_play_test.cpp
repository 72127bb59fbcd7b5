// Scripted play's episode starts: found on every field the config allows, the bodies apart.

#include "tasks/scripted_play.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "core/error.hpp"
#include "smallest_fields.hpp"

namespace headstart::tasks {
namespace {

TEST(ScriptedStarts, DependOnSeedIndexAndEpisodeOnly) {
  const FieldSpec field;
  const sim::WorldStart a = DrawWorldStart(field, 3, 1, 7);
  const sim::WorldStart b = DrawWorldStart(field, 3, 1, 7);
  const sim::WorldStart c = DrawWorldStart(field, 3, 1, 8);
  ASSERT_EQ(a.robots.size(), 2u);
  EXPECT_EQ(a.ball_position, b.ball_position);
  EXPECT_EQ(a.robots[0].pose.x, b.robots[0].pose.x);
  EXPECT_EQ(a.robots[1].pose.phi, b.robots[1].pose.phi);
  EXPECT_NE(a.ball_position, c.ball_position);
}

// The config refuses smaller fields, so the rejection sampling never gives up on a config's field.
TEST(ScriptedStarts, AreFoundOnTheSmallestField) {
  for (const FieldSpec& field : SmallestFields()) {
    for (const std::uint64_t run_seed : {1u, 7u, 42u}) {
      for (const std::int64_t seed_index : {0, 3}) {
        for (std::int64_t e = 0; e < 200; ++e) {
          sim::WorldStart start;
          ASSERT_NO_THROW(start = DrawWorldStart(field, run_seed, seed_index, e))
              << "goal width " << field.goal_width_m << ", seed " << run_seed << "/" << seed_index
              << ", episode " << e;
          ASSERT_EQ(start.robots.size(), 2u);
          const Vec2 humanoid = start.robots[0].pose.position();
          const Vec2 robosapien = start.robots[1].pose.position();
          EXPECT_TRUE(field.InsideLines(humanoid));
          EXPECT_TRUE(field.InsideLines(robosapien));
          EXPECT_TRUE(field.InsideLines(start.ball_position));
          EXPECT_GT((humanoid - robosapien).norm(), 0.6);
          EXPECT_GT((humanoid - start.ball_position).norm(), 0.6);
          EXPECT_GT((robosapien - start.ball_position).norm(), 0.6);
        }
      }
    }
  }
}

}  // namespace
}  // namespace headstart::tasks
