#pragma once
// The camera model's geometry and noise as plain functions: field of view, detection probability
// and the measurement sigmas, and the difficulty model's effects (viewing angle, motion blur while
// the head turns or the robot walks). World::Capture applies them after its occlusion ray tests.

#include "sim/robot_model.hpp"

namespace headstart::sim {

/// True when a point in the camera frame (x along the optical axis, y left, z up) is in front of
/// the camera, inside both fields of view (pinhole) and no farther than max_range_m.
bool InFieldOfView(const CameraModel& camera, const Vec3& point_in_camera);

/// Chance of detecting a visible object at a ground range: linear from detect_probability_near at
/// 0 m to detect_probability_far at max_range_m, clamped to [0, 1].
double DetectionProbability(const CameraModel& camera, double range_m);

/// What else decides whether a visible object is found in one frame.
struct ViewConditions {
  double off_axis = 0.0;  // |horizontal angle from the optical axis| / half the field of view, 0..1
  double head_speed_radps = 0.0;  // pan/tilt speed of the head (0 for a body-fixed camera)
  double walk_fraction =
      0.0;  // body speed / the robot's top speed (the larger of walking, turning), 0..1
};

/// DetectionProbability(range) times the difficulty factors: (1 - edge_detect_loss off_axis^2)
/// for the image edge, (1 - head_blur_loss_per_radps head speed) for blur below the hard blur
/// threshold and (1 - walk_blur_loss walk_fraction) for the shaking of walking, each clamped to
/// [0, 1]. With the factors at 0 (today's cameras) it equals DetectionProbability(range).
double DetectionProbability(const CameraModel& camera, double range_m, const ViewConditions& view);

/// True when the head turns too fast for anything to be recognised (hard blur threshold).
bool BlurredOut(const CameraModel& camera, double head_speed_radps);

/// Sigma of the reported range: range_sigma_fraction x range + range_sigma_floor_m.
double RangeSigma(const CameraModel& camera, double range_m);

/// Sigma of the reported bearing: bearing_sigma_rad + bearing_sigma_per_m x range.
double BearingSigma(const CameraModel& camera, double range_m);

/// Distance along a ground ray from `from` (inside the field) in direction `heading_rad` to where
/// it leaves the rectangle of the field lines (half sizes half_length_m, half_width_m); 0 when
/// `from` is already outside. Ball-coloured clutter is placed beyond this distance.
double DistanceToFieldEdge(const Vec2& from, double heading_rad, double half_length_m,
                           double half_width_m);

/// camera and locomotion moved from `base` (scale 0) to `target` (scale 1) along every difficulty
/// parameter, extrapolated beyond 1 and clamped to the parameters' ranges; scale 1 returns target
/// unchanged. Geometry (link, offset, fields of view, range, rate) stays `target`'s.
CameraModel ScaleDifficulty(const CameraModel& base, const CameraModel& target, double scale);
LocomotionModel ScaleDifficulty(const LocomotionModel& base, const LocomotionModel& target,
                                double scale);

}  // namespace headstart::sim
