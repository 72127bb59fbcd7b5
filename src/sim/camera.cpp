#include "sim/camera.hpp"

#include <algorithm>
#include <cmath>

namespace headstart::sim {

bool InFieldOfView(const CameraModel& camera, const Vec3& point_in_camera) {
  const double depth = point_in_camera.x();
  if (!(depth > 0.0)) return false;
  if (point_in_camera.norm() > camera.max_range_m) return false;
  return std::abs(point_in_camera.y()) <= depth * std::tan(0.5 * camera.horizontal_fov_rad) &&
         std::abs(point_in_camera.z()) <= depth * std::tan(0.5 * camera.vertical_fov_rad);
}

double DetectionProbability(const CameraModel& camera, double range_m) {
  const double t = camera.max_range_m > 0.0 ? std::clamp(range_m / camera.max_range_m, 0.0, 1.0) : 1.0;
  const double p = camera.detect_probability_near +
                   (camera.detect_probability_far - camera.detect_probability_near) * t;
  return std::clamp(p, 0.0, 1.0);
}

double RangeSigma(const CameraModel& camera, double range_m) {
  return camera.range_sigma_fraction * range_m + camera.range_sigma_floor_m;
}

double BearingSigma(const CameraModel& camera, double range_m) {
  return camera.bearing_sigma_rad + camera.bearing_sigma_per_m * range_m;
}

}  // namespace headstart::sim
