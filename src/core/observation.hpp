#pragma once
// What a robot's sensors hand to its filters: camera detections and walk odometry. Produced by sim,
// consumed by perception and tasks; neither side knows the other.

#include <vector>

#include "core/field.hpp"

namespace headstart {

/// One object seen in one camera frame, relative to the robot's body (not the head): range on the
/// ground plane in metres, bearing in radians from the body's forward axis, and the standard
/// deviations the camera model used, so filters can weight it.
struct Detection {
  ObjectId object = ObjectId::kBall;
  double range_m = 0.0;
  double bearing_rad = 0.0;
  double range_sigma_m = 0.0;
  double bearing_sigma_rad = 0.0;
  // false when the camera can tell which goal a post belongs to (colour) but not whether it is the
  // left or the right one (only one post of that goal in view): the filter must associate it.
  bool side_known = true;
  bool false_positive =
      false;  // ground truth for tests and statistics only; filters must not read it
};

struct CameraFrame {
  double time_s = 0.0;
  std::vector<Detection> detections;
  // Objects inside the field of view and range but hidden behind something (ground truth for
  // recorders; filters must not read it).
  std::vector<ObjectId> occluded;
};

/// Measured body motion since the previous reading, in the body frame at the previous reading.
struct Odometry {
  double dx_m = 0.0;
  double dy_m = 0.0;
  double dphi_rad = 0.0;
};

}  // namespace headstart
