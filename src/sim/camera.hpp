#pragma once
// The camera model's geometry and noise as plain functions: field of view, detection probability
// and the measurement sigmas. World::Capture applies them after its occlusion ray tests.

#include "sim/robot_model.hpp"

namespace headstart::sim {

/// True when a point in the camera frame (x along the optical axis, y left, z up) is in front of the
/// camera, inside both fields of view (pinhole) and no farther than max_range_m.
bool InFieldOfView(const CameraModel& camera, const Vec3& point_in_camera);

/// Chance of detecting a visible object at a ground range: linear from detect_probability_near at
/// 0 m to detect_probability_far at max_range_m, clamped to [0, 1].
double DetectionProbability(const CameraModel& camera, double range_m);

/// Sigma of the reported range: range_sigma_fraction x range + range_sigma_floor_m.
double RangeSigma(const CameraModel& camera, double range_m);

/// Sigma of the reported bearing: bearing_sigma_rad + bearing_sigma_per_m x range.
double BearingSigma(const CameraModel& camera, double range_m);

}  // namespace headstart::sim
