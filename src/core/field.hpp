#pragma once
// The soccer field as plain values, shared read-only by sim (to build colliders) and perception
// (the landmark map). Defaults follow the RoboCup Humanoid League KidSize field of the papers' era
// (2012 rules: 6 x 4 m carpet, 1.5 m goals 0.8 m high); the ball is an orange size-1 style ball.
// Every value can be overridden from config.

#include <array>
#include <string_view>

#include "core/geometry.hpp"

namespace headstart {

/// The objects a robot can look at or detect. Posts 1,2 belong to goal A (x < 0), posts 3,4 to goal
/// B (x > 0); post 1 and 3 are on the +y side.
enum class ObjectId : int { kPost1 = 0, kPost2 = 1, kPost3 = 2, kPost4 = 3, kBall = 4, kRobot = 5 };

inline constexpr int kPostCount = 4;
inline constexpr int kLookTargetCount = 5;  // four posts and the ball: the head task's actions

/// The smallest field the config allows (field.length, field.width). Every task draws its episode
/// starts by rejection (margins from the lines, bodies apart, the head task's ball 0.5-4 m away
/// and in front, each duel robot in its own half, easy dribble balls 0.6-1.2 m before goal B,
/// attacking-half balls beyond x = 0.3 m). On 2 x 1.5 m the tightest sampler, scripted play's
/// three bodies 0.6 m apart, still accepts about 3.5 % of its draws (the head task's and the
/// duel's about 5 %), so all 1000 attempts fail with a chance below 1e-15; 0.1 m less width halves
/// that share.
inline constexpr double kMinFieldLengthM = 2.0;
inline constexpr double kMinFieldWidthM = 1.5;

std::string_view ObjectName(ObjectId id);

struct FieldSpec {
  double length_m = 6.0;         // touchline length, goal line to goal line
  double width_m = 4.0;          // goal line length
  double border_m = 0.7;         // carpet beyond the lines, up to the boundary wall
  double goal_width_m = 1.5;     // inner distance between the posts
  double goal_height_m = 0.8;    // crossbar height
  double goal_depth_m = 0.4;     // net depth behind the goal line
  double post_diameter_m = 0.1;  // posts and crossbar
  double ball_radius_m = 0.065;  // metres
  double ball_mass_kg = 0.1;     // kilograms
  double wall_height_m = 0.3;    // boundary wall around the carpet

  /// Centre of a post on the ground, field frame.
  Vec2 PostPosition(int post_index) const {
    const double x = (post_index < 2 ? -0.5 : 0.5) * length_m;
    const double y = (post_index % 2 == 0 ? 0.5 : -0.5) * (goal_width_m + post_diameter_m);
    return {x, y};
  }
  /// Centre of goal A (index 0, x < 0) or goal B (index 1) on its goal line.
  Vec2 GoalCentre(int goal_index) const { return {(goal_index == 0 ? -0.5 : 0.5) * length_m, 0.0}; }
  bool InsideLines(const Vec2& p) const {
    return std::abs(p.x()) <= 0.5 * length_m && std::abs(p.y()) <= 0.5 * width_m;
  }
};

}  // namespace headstart
