#pragma once
// Eigen aliases, planar poses and angle helpers. Field frame: origin at the centre spot, x towards
// goal B (the opponent goal of the dribble task), y to the left, phi counter-clockwise from +x.

#include <Eigen/Core>
#include <cmath>
#include <numbers>

namespace headstart {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;

inline constexpr double kPi = std::numbers::pi;

/// Wraps an angle into [-pi, pi).
inline double WrapAngle(double angle) {
  double wrapped = std::fmod(angle + kPi, 2.0 * kPi);
  if (wrapped < 0.0) wrapped += 2.0 * kPi;
  return wrapped - kPi;
}

/// Signed smallest difference a - b, in [-pi, pi).
inline double AngleDifference(double a, double b) { return WrapAngle(a - b); }

inline double DegToRad(double degrees) { return degrees * kPi / 180.0; }
inline double RadToDeg(double radians) { return radians * 180.0 / kPi; }

/// A planar pose: position in metres and heading in radians, in the field frame.
struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double phi = 0.0;

  Vec2 position() const { return {x, y}; }
  /// Maps a point from this pose's frame into the parent frame.
  Vec2 ToParent(const Vec2& local) const {
    const double c = std::cos(phi), s = std::sin(phi);
    return {x + c * local.x() - s * local.y(), y + s * local.x() + c * local.y()};
  }
  /// Maps a point from the parent frame into this pose's frame.
  Vec2 ToLocal(const Vec2& parent) const {
    const double c = std::cos(phi), s = std::sin(phi);
    const double dx = parent.x() - x, dy = parent.y() - y;
    return {c * dx + s * dy, -s * dx + c * dy};
  }
};

/// Range (m) and bearing (rad, relative to the pose's heading) of a field point seen from a pose.
struct RangeBearing {
  double range = 0.0;
  double bearing = 0.0;
};

inline RangeBearing ToRangeBearing(const Pose2& from, const Vec2& point) {
  const Vec2 local = from.ToLocal(point);
  return {local.norm(), std::atan2(local.y(), local.x())};
}

}  // namespace headstart
