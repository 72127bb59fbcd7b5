#include "sim/kinematics.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace headstart::sim {

Eigen::Matrix3d RotationFromRpy(const Vec3& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
      .toRotationMatrix();
}

namespace {
Eigen::Isometry3d OriginTransform(const Vec3& xyz, const Vec3& rpy) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = RotationFromRpy(rpy);
  t.translation() = xyz;
  return t;
}
}  // namespace

Eigen::Isometry3d JointTransform(const JointModel& joint, double position_rad) {
  Eigen::Isometry3d t = OriginTransform(joint.origin_m, joint.origin_rpy);
  if (joint.type == JointModel::Type::kRevolute) {
    t.linear() =
        t.linear() * Eigen::AngleAxisd(position_rad, joint.axis.normalized()).toRotationMatrix();
  }
  return t;
}

KinematicTree::KinematicTree(const RobotModel& model) {
  const int link_count = static_cast<int>(model.links.size());
  for (const LinkModel& link : model.links) {
    link_names_.push_back(link.name);
    collision_in_link_.push_back(OriginTransform(link.origin_m, link.origin_rpy));
  }
  for (const JointModel& joint : model.joints) joint_names_.push_back(joint.name);
  link_in_base_.assign(link_count, Eigen::Isometry3d::Identity());
  link_moves_.assign(link_count, false);
  parent_link_.assign(link_count, -1);
  parent_joint_.assign(link_count, -1);

  const int root = LinkIndex(model.base_link);
  if (root < 0) {
    throw InputError(model.urdf_path + ": base link '" + model.base_link + "' is not a link");
  }
  // Breadth-first from the root so that parents come before children.
  std::vector<bool> reached(link_count, false);
  reached[root] = true;
  std::vector<int> frontier{root};
  for (std::size_t next = 0; next < frontier.size(); ++next) {
    const int parent = frontier[next];
    for (int j = 0; j < static_cast<int>(model.joints.size()); ++j) {
      const JointModel& joint = model.joints[j];
      if (joint.parent != link_names_[parent]) continue;
      const int child = LinkIndex(joint.child);
      if (child < 0 || reached[child]) {
        throw InputError(model.urdf_path + ": joint '" + joint.name +
                         "' does not extend the link tree (child '" + joint.child +
                         "' is missing or already has a parent)");
      }
      reached[child] = true;
      const bool revolute = joint.type == JointModel::Type::kRevolute;
      order_.push_back({j, parent, child, revolute,
                        OriginTransform(joint.origin_m, joint.origin_rpy),
                        joint.axis.normalized()});
      link_moves_[child] = link_moves_[parent] || revolute;
      parent_link_[child] = parent;
      parent_joint_[child] = j;
      frontier.push_back(child);
    }
  }
  for (int l = 0; l < link_count; ++l) {
    if (!reached[l]) {
      throw InputError(model.urdf_path + ": link '" + link_names_[l] +
                       "' is not connected to the root link '" + model.base_link + "'");
    }
  }
  const std::vector<double> zeros(model.joints.size(), 0.0);
  Compute(zeros, true);
}

void KinematicTree::Update(std::span<const double> joint_positions) {
  Compute(joint_positions, false);
}

void KinematicTree::Compute(std::span<const double> joint_positions, bool all_links) {
  HEADSTART_DEMAND(joint_positions.size() == joint_names_.size(),
                   "one position per joint is needed");
  for (const Edge& edge : order_) {
    // Links with no revolute joint above them never move: computed once, in the constructor.
    if (!all_links && !link_moves_[edge.child_link]) continue;
    Eigen::Isometry3d joint_in_parent = edge.origin;
    if (edge.revolute) {
      joint_in_parent.linear() =
          edge.origin.linear() *
          Eigen::AngleAxisd(joint_positions[edge.joint], edge.axis).toRotationMatrix();
    }
    link_in_base_[edge.child_link] = link_in_base_[edge.parent_link] * joint_in_parent;
  }
}

Eigen::Isometry3d KinematicTree::CollisionInBase(int link) const {
  return link_in_base_[link] * collision_in_link_[link];
}

int KinematicTree::LinkIndex(const std::string& name) const {
  for (int i = 0; i < static_cast<int>(link_names_.size()); ++i) {
    if (link_names_[i] == name) return i;
  }
  return -1;
}

int KinematicTree::JointIndex(const std::string& name) const {
  for (int i = 0; i < static_cast<int>(joint_names_.size()); ++i) {
    if (joint_names_[i] == name) return i;
  }
  return -1;
}

double StanceHeight(const RobotModel& model) {
  const KinematicTree tree(model);
  double lowest = 0.0;
  for (int l = 0; l < tree.link_count(); ++l) {
    const LinkModel& link = model.links[l];
    const Vec3 half = link.shape == LinkModel::Shape::kBox ? Vec3(0.5 * link.size_m)
                      : link.shape == LinkModel::Shape::kCylinder
                          ? Vec3(link.size_m.x(), link.size_m.x(), 0.5 * link.size_m.z())
                          : Vec3::Constant(link.size_m.x());
    const Eigen::Isometry3d frame = tree.CollisionInBase(l);
    double z = frame.translation().z() - (frame.linear().cwiseAbs() * half).z();
    if (link.shape == LinkModel::Shape::kSphere) z = frame.translation().z() - link.size_m.x();
    if (l == 0 || z < lowest) lowest = z;
  }
  return -lowest + kStanceGapM;
}

HeadAim AimHead(const RobotModel& model, const Pose2& body, const Vec3& point_field) {
  KinematicTree tree(model);
  const int pan = tree.JointIndex("head_pan"), tilt = tree.JointIndex("head_tilt");
  const int camera = tree.LinkIndex(model.camera.link);
  if (pan < 0 || tilt < 0 || camera < 0) {
    throw InputError(model.urdf_path + ": joints 'head_pan', 'head_tilt' and link '" +
                     model.camera.link + "' are needed to aim a head");
  }
  const Vec2 local = body.ToLocal(point_field.head<2>());
  const Vec3 target(local.x(), local.y(), point_field.z() - StanceHeight(model));
  const JointModel& pan_joint = model.joints[pan];
  const JointModel& tilt_joint = model.joints[tilt];
  std::vector<double> q(model.joints.size(), 0.0);
  HeadAim aim;
  // Newton-like steps: turn each joint by the target's angle off the optical axis.
  for (int iteration = 0; iteration < 12; ++iteration) {
    q[pan] = aim.pan_rad;
    q[tilt] = aim.tilt_rad;
    tree.Update(q);
    Eigen::Isometry3d camera_in_base = tree.LinkInBase(camera);
    camera_in_base.translation() += camera_in_base.linear() * model.camera.offset_m;
    const Vec3 p = camera_in_base.inverse() * target;
    const double azimuth = std::atan2(p.y(), p.x());
    const double elevation = std::atan2(p.z(), std::hypot(p.x(), p.y()));
    aim.pan_rad = WrapAngle(aim.pan_rad + azimuth);
    aim.tilt_rad -= elevation;
    if (std::abs(azimuth) < 1e-9 && std::abs(elevation) < 1e-9) break;
  }
  aim.reachable = aim.pan_rad >= pan_joint.lower_rad && aim.pan_rad <= pan_joint.upper_rad &&
                  aim.tilt_rad >= tilt_joint.lower_rad && aim.tilt_rad <= tilt_joint.upper_rad;
  aim.pan_rad = std::clamp(aim.pan_rad, pan_joint.lower_rad, pan_joint.upper_rad);
  aim.tilt_rad = std::clamp(aim.tilt_rad, tilt_joint.lower_rad, tilt_joint.upper_rad);
  return aim;
}

}  // namespace headstart::sim
