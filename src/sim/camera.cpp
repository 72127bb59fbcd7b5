#include "sim/camera.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace headstart::sim {

bool InFieldOfView(const CameraModel& camera, const Vec3& point_in_camera) {
  const double depth = point_in_camera.x();
  if (!(depth > 0.0)) return false;
  if (point_in_camera.norm() > camera.max_range_m) return false;
  return std::abs(point_in_camera.y()) <= depth * std::tan(0.5 * camera.horizontal_fov_rad) &&
         std::abs(point_in_camera.z()) <= depth * std::tan(0.5 * camera.vertical_fov_rad);
}

double DetectionProbability(const CameraModel& camera, double range_m) {
  const double t =
      camera.max_range_m > 0.0 ? std::clamp(range_m / camera.max_range_m, 0.0, 1.0) : 1.0;
  const double p = camera.detect_probability_near +
                   (camera.detect_probability_far - camera.detect_probability_near) * t;
  return std::clamp(p, 0.0, 1.0);
}

double DetectionProbability(const CameraModel& camera, double range_m, const ViewConditions& view) {
  double p = DetectionProbability(camera, range_m);
  // Each factor is skipped at 0 so that today's cameras give DetectionProbability(range) exactly.
  const auto apply = [&p](double loss, double amount) {
    if (loss > 0.0) p *= std::clamp(1.0 - loss * amount, 0.0, 1.0);
  };
  const double edge = std::clamp(view.off_axis, 0.0, 1.0);
  apply(camera.edge_detect_loss, edge * edge);
  apply(camera.head_blur_loss_per_radps, std::max(0.0, view.head_speed_radps));
  apply(camera.walk_blur_loss, std::clamp(view.walk_fraction, 0.0, 1.0));
  return p;
}

bool BlurredOut(const CameraModel& camera, double head_speed_radps) {
  return head_speed_radps > camera.blur_threshold_radps;
}

double RangeSigma(const CameraModel& camera, double range_m) {
  return camera.range_sigma_fraction * range_m + camera.range_sigma_floor_m;
}

double BearingSigma(const CameraModel& camera, double range_m) {
  return camera.bearing_sigma_rad + camera.bearing_sigma_per_m * range_m;
}

double DistanceToFieldEdge(const Vec2& from, double heading_rad, double half_length_m,
                           double half_width_m) {
  if (std::abs(from.x()) > half_length_m || std::abs(from.y()) > half_width_m) return 0.0;
  const double c = std::cos(heading_rad), s = std::sin(heading_rad);
  double t = std::numeric_limits<double>::infinity();
  if (c > 0.0) t = std::min(t, (half_length_m - from.x()) / c);
  if (c < 0.0) t = std::min(t, (-half_length_m - from.x()) / c);
  if (s > 0.0) t = std::min(t, (half_width_m - from.y()) / s);
  if (s < 0.0) t = std::min(t, (-half_width_m - from.y()) / s);
  return t;
}

namespace {

// base + scale (target - base), clamped; exactly target at scale 1.
double Lerp(double base, double target, double scale, double low, double high) {
  if (scale == 1.0) return target;
  return std::clamp(base + scale * (target - base), low, high);
}

}  // namespace

CameraModel ScaleDifficulty(const CameraModel& base, const CameraModel& target, double scale) {
  constexpr double kHuge = std::numeric_limits<double>::max();
  CameraModel c = target;
  c.detect_probability_near =
      Lerp(base.detect_probability_near, target.detect_probability_near, scale, 0.0, 1.0);
  c.detect_probability_far =
      Lerp(base.detect_probability_far, target.detect_probability_far, scale, 0.0, 1.0);
  c.range_sigma_fraction =
      Lerp(base.range_sigma_fraction, target.range_sigma_fraction, scale, 0.0, 10.0);
  c.range_sigma_floor_m =
      Lerp(base.range_sigma_floor_m, target.range_sigma_floor_m, scale, 0.0, 10.0);
  c.bearing_sigma_rad = Lerp(base.bearing_sigma_rad, target.bearing_sigma_rad, scale, 0.0, 1.0);
  c.bearing_sigma_per_m =
      Lerp(base.bearing_sigma_per_m, target.bearing_sigma_per_m, scale, 0.0, 1.0);
  c.false_positive_rate =
      Lerp(base.false_positive_rate, target.false_positive_rate, scale, 0.0, 50.0);
  // Harder means a lower threshold; it cannot reach 0 (a still head always sees).
  c.blur_threshold_radps =
      Lerp(base.blur_threshold_radps, target.blur_threshold_radps, scale, 0.05, kHuge);
  c.edge_detect_loss = Lerp(base.edge_detect_loss, target.edge_detect_loss, scale, 0.0, 1.0);
  c.head_blur_loss_per_radps =
      Lerp(base.head_blur_loss_per_radps, target.head_blur_loss_per_radps, scale, 0.0, 100.0);
  c.walk_blur_loss = Lerp(base.walk_blur_loss, target.walk_blur_loss, scale, 0.0, 1.0);
  c.wrong_goal_probability =
      Lerp(base.wrong_goal_probability, target.wrong_goal_probability, scale, 0.0, 0.5);
  c.side_lost_probability =
      Lerp(base.side_lost_probability, target.side_lost_probability, scale, 0.0, 1.0);
  c.clutter_ball_rate = Lerp(base.clutter_ball_rate, target.clutter_ball_rate, scale, 0.0, 50.0);
  c.latency_s = Lerp(base.latency_s, target.latency_s, scale, 0.0, 2.0);
  return c;
}

LocomotionModel ScaleDifficulty(const LocomotionModel& base, const LocomotionModel& target,
                                double scale) {
  LocomotionModel l = target;
  l.odometry_noise_fraction =
      Lerp(base.odometry_noise_fraction, target.odometry_noise_fraction, scale, 0.0, 2.0);
  return l;
}

}  // namespace headstart::sim
