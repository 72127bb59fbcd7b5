#pragma once
// A robot as plain values: its links and joints from URDF (validated) plus the locomotion and
// camera parameters that URDF cannot say. Built once, shared read-only.

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry.hpp"

namespace headstart::sim {

enum class RobotKind { kHumanoid, kRoboSapien };
std::string RobotName(RobotKind kind);  // "humanoid", "robosapien"

/// One rigid link: collision box or cylinder or sphere, mass and inertia, pose relative to parent
/// joint. Units SI.
struct LinkModel {
  std::string name;
  double mass_kg = 0.0;
  Vec3 inertia_diagonal{0, 0, 0};  // kg m^2 about the link's centre of mass, principal axes
  enum class Shape { kBox, kCylinder, kSphere } shape = Shape::kBox;
  Vec3 size_m{0, 0, 0};  // box: full extents; cylinder: (radius, radius, length); sphere: (r, r, r)
  Vec3 origin_m{0, 0, 0};    // visual/collision origin in the link frame
  Vec3 origin_rpy{0, 0, 0};  // collision frame rotation (URDF roll, pitch, yaw)
  Vec3 com_m{0, 0, 0};       // centre of mass in the link frame
};

struct JointModel {
  std::string name;
  std::string parent, child;
  enum class Type { kFixed, kRevolute } type = Type::kFixed;
  Vec3 origin_m{0, 0, 0};  // child frame in parent frame (translation)
  Vec3 origin_rpy{0, 0, 0};
  Vec3 axis{0, 0, 1};
  double lower_rad = 0.0, upper_rad = 0.0;
  double max_speed_radps = 0.0;
  double max_effort_nm = 0.0;
};

struct CameraModel {
  std::string link;        // link the camera is fixed to
  Vec3 offset_m{0, 0, 0};  // camera origin in that link's frame; optical axis +x
  double horizontal_fov_rad = 0.0;
  double vertical_fov_rad = 0.0;
  double max_range_m = 0.0;
  double rate_hz = 30.0;
  double detect_probability_near =
      0.95;  // at 0 m; falls linearly to detect_probability_far at max range
  double detect_probability_far = 0.5;
  double range_sigma_fraction = 0.05;  // range noise sigma = fraction x range + range_sigma_floor_m
  double range_sigma_floor_m = 0.02;
  double bearing_sigma_rad = 0.02;  // grows with distance by bearing_sigma_per_m
  double bearing_sigma_per_m = 0.005;
  double false_positive_rate = 0.0;   // expected false detections per frame
  double blur_threshold_radps = 2.0;  // no detections while the head turns faster than this
  // The difficulty model (README "Sensor difficulty"): 0 is today's camera, which has none of
  // these.
  double edge_detect_loss = 0.0;          // share of the detection chance lost at the image edge
  double head_blur_loss_per_radps = 0.0;  // share lost per rad/s of head speed below the threshold
  double walk_blur_loss = 0.0;            // share lost while walking or turning at top speed
  double wrong_goal_probability =
      0.0;                             // per frame and goal: its posts reported as the other goal's
  double side_lost_probability = 0.0;  // a post with its partner in view still comes without side
  double clutter_ball_rate = 0.0;      // ball-coloured clutter beyond the lines, per frame
  double latency_s = 0.0;              // image to detections: frames reach the filters this late
};

struct LocomotionModel {
  double slow_speed_mps = 0.0;  // RoboSapien gaits; humanoid: max forward speed
  double fast_speed_mps = 0.0;
  double max_left_mps = 0.0;             // humanoid sidestep; 0 for RoboSapien
  double turn_rate_radps = 0.0;          // on the spot
  double max_accel_mps2 = 0.0;           // how fast the commanded velocity is reached
  double odometry_noise_fraction = 0.1;  // sigma of odometry error per unit of motion
  double max_backward_mps = 0.0;         // humanoid walking backwards; 0 for RoboSapien
  double max_turn_accel_radps2 = 0.0;    // how fast the commanded turn rate is reached
};

struct RobotModel {
  RobotKind kind = RobotKind::kHumanoid;
  std::string urdf_path;
  std::string base_link;
  std::vector<LinkModel> links;
  std::vector<JointModel> joints;
  LocomotionModel locomotion;
  CameraModel camera;
  double total_mass_kg() const;
  const JointModel* FindJoint(const std::string& name) const;
  const LinkModel* FindLink(const std::string& name) const;
};

/// A URDF larger than this is refused before it is read (the shipped ones are a few kilobytes;
/// robots of hundreds of links stay far below it).
inline constexpr std::uintmax_t kMaxUrdfFileBytes = std::uintmax_t{64} << 20;

/// Parses and validates a URDF with urdfdom. Throws InputError naming the file and the element on
/// a parse failure, non-positive mass, inertia that is not positive definite, non-finite numbers,
/// a revolute joint without limits, or links that do not form a tree; before parsing, for a file
/// that is missing, not a regular file or larger than kMaxUrdfFileBytes.
/// Locomotion and camera are the kind's defaults; the URDF must have a link named "camera" and,
/// for the humanoid, revolute joints "head_pan" and "head_tilt".
RobotModel LoadRobotModel(const std::string& urdf_path, RobotKind kind);

/// The URDF of a robot kind relative to the assets directory ("robots/kidsize.urdf", ...).
std::string RobotUrdfFile(RobotKind kind);
/// Walk and camera parameters of a robot kind (URDF cannot say them); sources in robot_model.cpp.
LocomotionModel DefaultLocomotion(RobotKind kind);
CameraModel DefaultCamera(RobotKind kind);
/// Loads assets_dir/RobotUrdfFile(kind) with the default locomotion and camera. Throws InputError
/// like LoadRobotModel.
RobotModel DefaultRobotModel(RobotKind kind, const std::string& assets_dir);

}  // namespace headstart::sim
