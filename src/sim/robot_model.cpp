#include "sim/robot_model.hpp"

#include <console_bridge/console.h>
#include <libxml/parser.h>
#include <libxml/parserInternals.h>  // xmlParserMaxDepth
#include <libxml/tree.h>
#include <libxml/xmlerror.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>

#include "core/error.hpp"
#include "core/input_file.hpp"

namespace headstart::sim {

std::string RobotName(RobotKind kind) {
  return kind == RobotKind::kHumanoid ? "humanoid" : "robosapien";
}

double RobotModel::total_mass_kg() const {
  double mass = 0.0;
  for (const LinkModel& link : links) mass += link.mass_kg;
  return mass;
}

const JointModel* RobotModel::FindJoint(const std::string& name) const {
  for (const JointModel& joint : joints) {
    if (joint.name == name) return &joint;
  }
  return nullptr;
}

const LinkModel* RobotModel::FindLink(const std::string& name) const {
  for (const LinkModel& link : links) {
    if (link.name == name) return &link;
  }
  return nullptr;
}

std::string RobotUrdfFile(RobotKind kind) {
  return kind == RobotKind::kHumanoid ? "robots/kidsize.urdf" : "robots/robosapien.urdf";
}

LocomotionModel DefaultLocomotion(RobotKind kind) {
  LocomotionModel m;
  if (kind == RobotKind::kHumanoid) {
    // DARwIn-OP class omnidirectional walk as fielded in RoboCup KidSize around 2011-2012: about
    // 0.25 m/s forward, 0.1 m/s backwards and sideways, 0.8 rad/s on the spot (team description
    // papers of the era report 0.2-0.3 m/s). Walk engines ramp over about half a second.
    m.slow_speed_mps = 0.25;  // the humanoid has one forward limit: both gaits equal it
    m.fast_speed_mps = 0.25;
    m.max_backward_mps = 0.10;
    m.max_left_mps = 0.10;
    m.turn_rate_radps = 0.8;
    m.max_accel_mps2 = 0.5;
    m.max_turn_accel_radps2 = 2.0;
    m.odometry_noise_fraction = 0.10;
  } else {
    // RoboSapien V1: two forward gaits (measured on the toy at roughly 0.1 and 0.2 m/s), turns on
    // the spot at about 0.6 rad/s (a full turn in ~10 s), no sidestep. Its shuffling gait slips
    // more than a servo walk, hence the larger odometry error.
    m.slow_speed_mps = 0.10;
    m.fast_speed_mps = 0.20;
    m.max_backward_mps = 0.0;
    m.max_left_mps = 0.0;
    m.turn_rate_radps = 0.6;
    m.max_accel_mps2 = 0.5;
    m.max_turn_accel_radps2 = 2.0;
    m.odometry_noise_fraction = 0.15;
  }
  return m;
}

CameraModel DefaultCamera(RobotKind kind) {
  CameraModel c;
  c.link = "camera";
  c.offset_m = Vec3::Zero();
  if (kind == RobotKind::kHumanoid) {
    // Logitech C905 class webcam of the DARwIn-OP: about 60 x 45 deg; colour-segmented posts and
    // ball are reliable out to about 6 m (the field diagonal is 7.2 m).
    c.horizontal_fov_rad = DegToRad(60.0);
    c.vertical_fov_rad = DegToRad(45.0);
    c.max_range_m = 6.0;
    c.detect_probability_near = 0.95;
    c.detect_probability_far = 0.5;
  } else {
    // Wide-angle lens (about 120 x 90 deg) pitched down in the URDF so that the ball at the feet
    // and a goal are in view at once; the low resolution per degree shortens the useful range.
    c.horizontal_fov_rad = DegToRad(120.0);
    c.vertical_fov_rad = DegToRad(90.0);
    c.max_range_m = 5.0;
    c.detect_probability_near = 0.9;
    c.detect_probability_far = 0.4;
    c.range_sigma_fraction = 0.08;
    c.bearing_sigma_rad = 0.03;
  }
  c.rate_hz = 30.0;
  c.blur_threshold_radps = 2.0;
  return c;
}

namespace {

// ---------------------------------------------------------------------------------------------
// Structural pass over the raw XML: precise messages for what urdfdom would reject with a vague
// one (or accept: a link with two parents is silently overwritten by urdfdom's tree builder).

[[noreturn]] void Fail(const std::string& path, const std::string& element,
                       const std::string& what) {
  throw InputError(path + ": " + element + ": " + what);
}

// libxml2 owns what it returns; these free it.
struct XmlDocFree {
  void operator()(xmlDoc* doc) const { xmlFreeDoc(doc); }
};
struct XmlParserFree {
  void operator()(xmlParserCtxt* context) const { xmlFreeParserCtxt(context); }
};

std::string NodeName(const xmlNode* node) { return reinterpret_cast<const char*>(node->name); }

// An attribute's value with character references decoded, or nullopt when absent.
std::optional<std::string> Attribute(const xmlNode* node, const char* name) {
  xmlChar* value = xmlGetProp(node, reinterpret_cast<const xmlChar*>(name));
  if (!value) return std::nullopt;
  std::string text(reinterpret_cast<const char*>(value));
  xmlFree(value);
  return text;
}

std::string Quote(const std::optional<std::string>& text) {
  return text ? "'" + *text + "'" : "(none)";
}

const xmlNode* FirstChildElement(const xmlNode* node, const char* name) {
  for (const xmlNode* child = node->children; child; child = child->next) {
    if (child->type == XML_ELEMENT_NODE && NodeName(child) == name) return child;
  }
  return nullptr;
}

std::vector<const xmlNode*> ChildElements(const xmlNode* node, const char* name) {
  std::vector<const xmlNode*> children;
  for (const xmlNode* child = node->children; child; child = child->next) {
    if (child->type == XML_ELEMENT_NODE && NodeName(child) == name) children.push_back(child);
  }
  return children;
}

const std::set<std::string>& NumericAttributes() {
  static const std::set<std::string> names{
      "xyz",  "rpy",    "value",  "ixx",   "ixy",   "ixz",      "iyy",    "iyz",     "izz",
      "size", "radius", "length", "lower", "upper", "velocity", "effort", "damping", "friction"};
  return names;
}

// Every number the loader reads must be a finite decimal (strtod accepts "nan" and "inf"). The
// walk keeps its own stack: nesting depth is the input's, not ours to recurse on.
void CheckNumbers(const std::string& path, const std::string& element, const xmlNode* top) {
  std::vector<const xmlNode*> pending{top};
  while (!pending.empty()) {
    const xmlNode* xml = pending.back();
    pending.pop_back();
    for (const xmlAttr* a = xml->properties; a; a = a->next) {
      const std::string name = reinterpret_cast<const char*>(a->name);
      // A prefixed attribute (ns:xyz) is not one the URDF parser reads.
      if (a->ns || !NumericAttributes().count(name)) continue;
      const std::string value = Attribute(xml, name.c_str()).value_or("");
      std::istringstream tokens(value);
      std::string token;
      int count = 0;
      while (tokens >> token) {
        ++count;
        errno = 0;
        char* end = nullptr;
        const double v = std::strtod(token.c_str(), &end);
        if (end == token.c_str() || *end != '\0' || !std::isfinite(v) || errno == ERANGE) {
          Fail(path, element,
               "<" + NodeName(xml) + " " + name + "=\"" + value +
                   "\">: not a finite number (allowed: finite decimal numbers)");
        }
      }
      if (count == 0) {
        Fail(path, element,
             "<" + NodeName(xml) + " " + name + "=\"\">: empty (a number is needed)");
      }
    }
    for (const xmlNode* child = xml->last; child; child = child->prev) {
      if (child->type == XML_ELEMENT_NODE) pending.push_back(child);
    }
  }
}

struct XmlTree {
  std::vector<std::string> link_order, joint_order;  // file order
  std::string root;
};

// Parses with libxml2, which caps element nesting (256 levels) before anything recursive
// (urdfdom's TinyXML) sees the text. The encoding is fixed to UTF-8 and a DOCTYPE is refused so
// both parsers read the same names: no declared re-encoding, no user-defined entities.
std::unique_ptr<xmlDoc, XmlDocFree> ParseXml(const std::string& path, const std::string& text) {
  static std::once_flag init;
  std::call_once(init, [] { xmlInitParser(); });
  const std::unique_ptr<xmlParserCtxt, XmlParserFree> context(xmlNewParserCtxt());
  HEADSTART_DEMAND(context != nullptr, "libxml2 could not allocate a parser");
  if (text.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    throw InputError(path + ": too large for a robot description (" + std::to_string(text.size()) +
                     " bytes)");
  }
  std::unique_ptr<xmlDoc, XmlDocFree> doc(
      xmlCtxtReadMemory(context.get(), text.data(), static_cast<int>(text.size()), path.c_str(),
                        "UTF-8", XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING));
  if (!doc || !context->wellFormed) {
    const xmlError* error = xmlCtxtGetLastError(context.get());
    std::string where, what = "unknown error";
    if (error) {
      if (error->line > 0) {
        where = " at line " + std::to_string(error->line) +
                (error->int2 > 0 ? ", column " + std::to_string(error->int2) : "");
      }
      if (error->code == XML_ERR_INTERNAL_ERROR && error->message &&
          std::string(error->message).find("Excessive depth") != std::string::npos) {
        what = "elements nested deeper than " + std::to_string(xmlParserMaxDepth) +
               " levels (allowed: a URDF file nests a handful)";
      } else if (error->message) {
        what = error->message;
        while (!what.empty() && std::isspace(static_cast<unsigned char>(what.back())))
          what.pop_back();
      }
    }
    throw InputError(path + ": not well-formed XML" + where + ": " + what);
  }
  if (doc->intSubset || doc->extSubset) {
    throw InputError(path +
                     ": has a <!DOCTYPE> declaration (not supported in a robot description: "
                     "URDF files have none)");
  }
  return doc;
}

XmlTree CheckXmlStructure(const std::string& path, const std::string& text) {
  const std::unique_ptr<xmlDoc, XmlDocFree> doc = ParseXml(path, text);
  const xmlNode* robot = xmlDocGetRootElement(doc.get());
  if (!robot || NodeName(robot) != "robot")
    throw InputError(path + ": no <robot> element (a URDF file has one at the top)");

  XmlTree tree;
  std::set<std::string> links;
  for (const xmlNode* e : ChildElements(robot, "link")) {
    const std::optional<std::string> name = Attribute(e, "name");
    if (!name || name->empty()) Fail(path, "a <link>", "has no name attribute");
    const std::string element = "link '" + *name + "'";
    if (!links.insert(*name).second)
      Fail(path, element, "is defined twice (link names are unique)");
    CheckNumbers(path, element, e);
    tree.link_order.push_back(*name);
  }
  if (links.empty())
    throw InputError(path + ": <robot> has no <link> (a robot needs at least one)");

  std::map<std::string, std::string> parent_of;  // child link -> joint
  std::map<std::string, std::string> parent_link_of;
  std::set<std::string> joints;
  for (const xmlNode* e : ChildElements(robot, "joint")) {
    const std::optional<std::string> name = Attribute(e, "name");
    if (!name || name->empty()) Fail(path, "a <joint>", "has no name attribute");
    const std::string element = "joint '" + *name + "'";
    if (!joints.insert(*name).second)
      Fail(path, element, "is defined twice (joint names are unique)");
    CheckNumbers(path, element, e);
    const std::optional<std::string> type = Attribute(e, "type");
    const std::string type_name = type.value_or("");
    if (type_name != "fixed" && type_name != "revolute") {
      Fail(path, element, "type " + Quote(type) + " is not supported (allowed: fixed, revolute)");
    }
    if (type_name == "revolute") {
      const xmlNode* limit = FirstChildElement(e, "limit");
      if (!limit) {
        Fail(path, element,
             "revolute joint without <limit> (needs lower, upper, velocity and effort)");
      }
      for (const char* key : {"lower", "upper", "velocity", "effort"}) {
        if (!Attribute(limit, key)) {
          Fail(path, element,
               "<limit> has no " + std::string(key) +
                   " (a revolute joint needs lower, upper, velocity and effort)");
        }
      }
    }
    const xmlNode* parent = FirstChildElement(e, "parent");
    const xmlNode* child = FirstChildElement(e, "child");
    const std::optional<std::string> parent_link =
        parent ? Attribute(parent, "link") : std::nullopt;
    const std::optional<std::string> child_link = child ? Attribute(child, "link") : std::nullopt;
    if (!parent_link || !child_link) {
      Fail(path, element, "needs <parent link=\"...\"/> and <child link=\"...\"/>");
    }
    if (!links.count(*parent_link)) {
      Fail(path, element, "parent link " + Quote(parent_link) + " is not defined");
    }
    if (!links.count(*child_link)) {
      Fail(path, element, "child link " + Quote(child_link) + " is not defined");
    }
    if (*parent_link == *child_link) {
      Fail(path, element, "connects link " + Quote(child_link) + " to itself");
    }
    const auto [it, inserted] = parent_of.emplace(*child_link, *name);
    if (!inserted) {
      Fail(path, element,
           "link " + Quote(child_link) + " already has parent joint '" + it->second +
               "' (links must form a tree: one parent per link)");
    }
    parent_link_of[*child_link] = *parent_link;
    tree.joint_order.push_back(*name);
  }

  std::vector<std::string> roots;
  for (const std::string& link : tree.link_order) {
    if (!parent_of.count(link)) roots.push_back(link);
  }
  if (roots.size() > 1) {
    Fail(path, "links '" + roots[0] + "' and '" + roots[1] + "'",
         "both have no parent joint (links must form a tree with exactly one root link)");
  }
  // Walk up from every link: in a tree each walk ends at the root within link-count steps.
  for (const std::string& start : tree.link_order) {
    std::string at = start;
    std::vector<std::string> path_up{at};
    for (std::size_t steps = 0; parent_link_of.count(at); ++steps) {
      at = parent_link_of[at];
      path_up.push_back(at);
      if (steps > tree.link_order.size()) {
        std::string cycle;
        for (std::size_t i = path_up.size() - std::min<std::size_t>(path_up.size(), 4);
             i < path_up.size(); ++i) {
          cycle += (cycle.empty() ? "'" : " -> '") + path_up[i] + "'";
        }
        Fail(path, "link '" + start + "'",
             "lies on a cycle of joints (" + cycle +
                 " ...); links must form a tree with exactly one root link");
      }
    }
  }
  if (roots.empty()) {
    Fail(path, "link '" + tree.link_order.front() + "'",
         "lies on a cycle of joints: no root link (links must form a tree)");
  }
  tree.root = roots.front();
  return tree;
}

// ---------------------------------------------------------------------------------------------
// urdfdom logs its reasons through console_bridge; catch them for the error message.

class CapturingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level < console_bridge::CONSOLE_BRIDGE_LOG_WARN) return;
    if (!messages_.empty()) messages_ += "; ";
    messages_ += text;
  }
  const std::string& messages() const { return messages_; }

 private:
  std::string messages_;
};

urdf::ModelInterfaceSharedPtr ParseWithUrdfdom(const std::string& path, const std::string& text) {
  // The output handler is process-wide; one parse at a time keeps messages apart.
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  CapturingHandler handler;
  console_bridge::useOutputHandler(&handler);
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(text);
  } catch (const std::exception& e) {
    console_bridge::restorePreviousOutputHandler();
    throw InputError(path + ": rejected by the URDF parser: " + e.what());
  }
  console_bridge::restorePreviousOutputHandler();
  if (!model) {
    throw InputError(
        path + ": rejected by the URDF parser: " +
        (handler.messages().empty() ? std::string("no reason given") : handler.messages()));
  }
  return model;
}

// ---------------------------------------------------------------------------------------------
// Semantic checks on the parsed model.

Vec3 ToVec(const urdf::Vector3& v) { return {v.x, v.y, v.z}; }

Vec3 ToRpy(const urdf::Rotation& r) {
  double roll = 0, pitch = 0, yaw = 0;
  r.getRPY(roll, pitch, yaw);
  return {roll, pitch, yaw};
}

Eigen::Matrix3d ToMatrix(const urdf::Rotation& r) {
  return Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
}

bool Finite(const Vec3& v) { return v.allFinite(); }

std::string Num(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

LinkModel ConvertLink(const std::string& path, const urdf::Link& link) {
  const std::string element = "link '" + link.name + "'";
  LinkModel out;
  out.name = link.name;
  if (!link.inertial) {
    Fail(path, element, "has no <inertial> (every link needs a mass > 0 and an inertia)");
  }
  const urdf::Inertial& in = *link.inertial;
  if (!std::isfinite(in.mass) || in.mass <= 0.0) {
    Fail(path, element, "mass " + Num(in.mass) + " kg is not allowed (mass must be > 0)");
  }
  out.mass_kg = in.mass;
  out.com_m = ToVec(in.origin.position);
  Eigen::Matrix3d inertia;
  inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  if (!inertia.allFinite()) Fail(path, element, "inertia has a non-finite entry");
  // Inertia in the link frame (the inertial frame may be rotated), then its principal values.
  const Eigen::Matrix3d rotation = ToMatrix(in.origin.rotation);
  const Eigen::Matrix3d in_link = rotation * inertia * rotation.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(in_link);
  const auto& principal = solver.eigenvalues();
  const double scale = std::max(principal.cwiseAbs().maxCoeff(), 1e-300);
  if (principal.minCoeff() <= 1e-12 * scale || principal.minCoeff() <= 0.0) {
    Fail(path, element,
         "inertia is not positive definite (principal values " + Num(principal.x()) + ", " +
             Num(principal.y()) + ", " + Num(principal.z()) + "; all must be > 0)");
  }
  if (principal.x() + principal.y() < principal.z() * (1.0 - 1e-6)) {
    Fail(path, element,
         "inertia violates the triangle inequality (I1 + I2 >= I3 holds for any rigid body)");
  }
  // Assign each principal value to the link axis its principal direction is closest to.
  const auto& axes = solver.eigenvectors();
  Vec3 diagonal = principal;
  std::array<bool, 3> used{false, false, false};
  for (int k = 0; k < 3; ++k) {
    int best = -1;
    for (int a = 0; a < 3; ++a) {
      if (!used[a] && (best < 0 || std::abs(axes(a, k)) > std::abs(axes(best, k)))) best = a;
    }
    used[best] = true;
    diagonal[best] = principal[k];
  }
  out.inertia_diagonal = diagonal;

  if (!link.collision) {
    Fail(path, element, "has no <collision> (every link needs one: box, cylinder or sphere)");
  }
  if (link.collision_array.size() > 1) {
    Fail(path, element,
         "has " + std::to_string(link.collision_array.size()) +
             " <collision> elements (one per link is supported)");
  }
  const urdf::Collision& collision = *link.collision;
  if (!collision.geometry) Fail(path, element, "<collision> has no <geometry>");
  out.origin_m = ToVec(collision.origin.position);
  out.origin_rpy = ToRpy(collision.origin.rotation);
  switch (collision.geometry->type) {
    case urdf::Geometry::BOX: {
      const auto& box = static_cast<const urdf::Box&>(*collision.geometry);
      out.shape = LinkModel::Shape::kBox;
      out.size_m = ToVec(box.dim);
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& cylinder = static_cast<const urdf::Cylinder&>(*collision.geometry);
      out.shape = LinkModel::Shape::kCylinder;
      out.size_m = {cylinder.radius, cylinder.radius, cylinder.length};
      break;
    }
    case urdf::Geometry::SPHERE: {
      const auto& sphere = static_cast<const urdf::Sphere&>(*collision.geometry);
      out.shape = LinkModel::Shape::kSphere;
      out.size_m = {sphere.radius, sphere.radius, sphere.radius};
      break;
    }
    default:
      Fail(path, element, "collision geometry is not supported (allowed: box, cylinder, sphere)");
  }
  if (!Finite(out.size_m) || out.size_m.minCoeff() <= 0.0) {
    Fail(path, element, "collision geometry has a size that is not > 0");
  }
  if (!Finite(out.origin_m) || !Finite(out.origin_rpy) || !Finite(out.com_m)) {
    Fail(path, element, "has a non-finite origin");
  }
  return out;
}

JointModel ConvertJoint(const std::string& path, const urdf::Joint& joint) {
  const std::string element = "joint '" + joint.name + "'";
  JointModel out;
  out.name = joint.name;
  out.parent = joint.parent_link_name;
  out.child = joint.child_link_name;
  out.origin_m = ToVec(joint.parent_to_joint_origin_transform.position);
  out.origin_rpy = ToRpy(joint.parent_to_joint_origin_transform.rotation);
  if (!Finite(out.origin_m) || !Finite(out.origin_rpy))
    Fail(path, element, "has a non-finite origin");
  if (joint.type == urdf::Joint::FIXED) {
    out.type = JointModel::Type::kFixed;
    return out;
  }
  if (joint.type != urdf::Joint::REVOLUTE) {
    Fail(path, element, "type is not supported (allowed: fixed, revolute)");
  }
  out.type = JointModel::Type::kRevolute;
  out.axis = ToVec(joint.axis);
  if (!Finite(out.axis) || out.axis.norm() < 1e-9) {
    Fail(path, element, "axis must be a finite non-zero vector");
  }
  out.axis.normalize();
  if (!joint.limits) Fail(path, element, "revolute joint without <limit>");
  out.lower_rad = joint.limits->lower;
  out.upper_rad = joint.limits->upper;
  out.max_speed_radps = joint.limits->velocity;
  out.max_effort_nm = joint.limits->effort;
  if (!(out.lower_rad < out.upper_rad)) {
    Fail(path, element,
         "limit lower " + Num(out.lower_rad) + " is not below upper " + Num(out.upper_rad) +
             " (allowed: lower < upper)");
  }
  // A revolute joint turns at most one full turn either way from zero; wider "limits" (1e9 rad)
  // are no limits and would let the joint controllers wind up without bound.
  constexpr double kTurnRad = 2.0 * 3.14159265358979323846;
  if (!(out.lower_rad >= -kTurnRad && out.upper_rad <= kTurnRad)) {
    Fail(path, element,
         "limit lower " + Num(out.lower_rad) + " / upper " + Num(out.upper_rad) +
             " rad is beyond the joint's physical range (allowed: -6.2832 .. 6.2832 rad, one turn "
             "either way)");
  }
  if (!(out.max_speed_radps > 0.0)) {
    Fail(path, element,
         "limit velocity " + Num(out.max_speed_radps) + " is not allowed (must be > 0)");
  }
  if (!(out.max_effort_nm > 0.0)) {
    Fail(path, element, "limit effort " + Num(out.max_effort_nm) + " is not allowed (must be > 0)");
  }
  return out;
}

void CheckKindNeeds(const RobotModel& model) {
  if (!model.FindLink(model.camera.link)) {
    Fail(model.urdf_path, "link '" + model.camera.link + "'",
         "is missing (the " + RobotName(model.kind) + "'s camera is mounted on it)");
  }
  if (model.kind != RobotKind::kHumanoid) return;
  for (const char* name : {"head_pan", "head_tilt"}) {
    const JointModel* joint = model.FindJoint(name);
    if (!joint || joint->type != JointModel::Type::kRevolute) {
      Fail(
          model.urdf_path, "joint '" + std::string(name) + "'",
          "is missing or not revolute (the humanoid's head needs revolute head_pan and head_tilt)");
    }
  }
}

constexpr const char* kNameReadDifferently =
    "the URDF parser reads this name differently (allowed: names in plain UTF-8 text)";

}  // namespace

RobotModel LoadRobotModel(const std::string& urdf_path, RobotKind kind) {
  const std::string text =
      ReadInputFile(urdf_path, kMaxUrdfFileBytes, RobotName(kind) + " URDF file");

  const XmlTree tree = CheckXmlStructure(urdf_path, text);
  const urdf::ModelInterfaceSharedPtr parsed = ParseWithUrdfdom(urdf_path, text);

  RobotModel model;
  model.kind = kind;
  model.urdf_path = urdf_path;
  model.base_link = tree.root;
  for (const std::string& name : tree.link_order) {
    const urdf::LinkConstSharedPtr link = parsed->getLink(name);
    // Both parsers read the same bytes; a name they decode differently is the file's problem.
    if (!link) Fail(urdf_path, "link '" + name + "'", kNameReadDifferently);
    model.links.push_back(ConvertLink(urdf_path, *link));
  }
  for (const std::string& name : tree.joint_order) {
    const urdf::JointConstSharedPtr joint = parsed->getJoint(name);
    if (!joint) Fail(urdf_path, "joint '" + name + "'", kNameReadDifferently);
    model.joints.push_back(ConvertJoint(urdf_path, *joint));
  }
  model.locomotion = DefaultLocomotion(kind);
  model.camera = DefaultCamera(kind);
  CheckKindNeeds(model);
  return model;
}

RobotModel DefaultRobotModel(RobotKind kind, const std::string& assets_dir) {
  return LoadRobotModel(assets_dir + "/" + RobotUrdfFile(kind), kind);
}

}  // namespace headstart::sim
