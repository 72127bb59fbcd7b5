#pragma once
// Forward kinematics of a RobotModel's link tree: where every link frame is relative to the root
// link for given joint positions. Plain Eigen; the world uses it for the head and the camera.

#include <Eigen/Geometry>
#include <span>
#include <string>
#include <vector>

#include "sim/robot_model.hpp"

namespace headstart::sim {

/// Rotation of URDF roll-pitch-yaw angles (fixed axes x, y, z: R = Rz(yaw) Ry(pitch) Rx(roll)).
Eigen::Matrix3d RotationFromRpy(const Vec3& rpy);

/// Child frame of a joint in its parent link's frame at the given joint position (ignored for fixed
/// joints).
Eigen::Isometry3d JointTransform(const JointModel& joint, double position_rad);

/// The link tree of one model, ordered once so that Update() only multiplies (no allocation). It
/// copies what it needs, so the model need not outlive it.
class KinematicTree {
 public:
  /// Throws InputError when the joints do not form a tree rooted at model.base_link.
  explicit KinematicTree(const RobotModel& model);

  /// Recomputes every link frame; joint_positions is indexed like model.joints (size must match).
  void Update(std::span<const double> joint_positions);

  /// Link frame in the root link's frame, as of the last Update (all joints at 0 before it).
  const Eigen::Isometry3d& LinkInBase(int link) const { return link_in_base_[link]; }
  /// Collision frame of a link (link frame times its collision origin) in the root frame.
  Eigen::Isometry3d CollisionInBase(int link) const;
  /// True when a revolute joint lies between the root and this link.
  bool LinkMoves(int link) const { return link_moves_[link]; }
  /// The link's parent link and the joint between them (-1 for the root).
  int ParentLink(int link) const { return parent_link_[link]; }
  int ParentJoint(int link) const { return parent_joint_[link]; }
  int LinkIndex(const std::string& name) const;   // -1 if absent
  int JointIndex(const std::string& name) const;  // -1 if absent
  int link_count() const { return static_cast<int>(link_in_base_.size()); }

 private:
  void Compute(std::span<const double> joint_positions, bool all_links);

  struct Edge {
    int joint, parent_link, child_link;
    bool revolute;
    Eigen::Isometry3d origin;  // joint frame in the parent link frame
    Vec3 axis;
  };
  std::vector<Edge> order_;  // parents before children
  std::vector<std::string> link_names_, joint_names_;
  std::vector<Eigen::Isometry3d> collision_in_link_;
  std::vector<Eigen::Isometry3d> link_in_base_;
  std::vector<bool> link_moves_;
  std::vector<int> parent_link_, parent_joint_;
};

/// Robots in the world hover this far above the carpet (they do not touch it, see world.cpp).
inline constexpr double kStanceGapM = 0.001;

/// Height of the root link's origin above the carpet in the world: the lowest collision point (all
/// joints at zero) kStanceGapM above it.
double StanceHeight(const RobotModel& model);

/// Head angles that put a field point on the humanoid camera's optical axis.
struct HeadAim {
  double pan_rad = 0.0;
  double tilt_rad = 0.0;   // positive looks down
  bool reachable = false;  // false: the point needs angles beyond the joint limits (then clamped)
};

/// Aims the head_pan / head_tilt joints of `model` at a field point seen from a body pose standing
/// at StanceHeight. Exact to 1e-6 rad for points in front of the camera (a few Newton steps on
/// the kinematic tree). Throws InputError when the model has no head joints.
HeadAim AimHead(const RobotModel& model, const Pose2& body, const Vec3& point_field);

}  // namespace headstart::sim
