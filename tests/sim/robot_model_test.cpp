#include "sim/robot_model.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "sim/kinematics.hpp"
#include "sim_test_util.hpp"

namespace headstart::sim {
namespace {

// Lowest and highest point of the collision shapes with all joints at zero (boxes and cylinders
// upright or lying, as in our URDFs: the AABB of each shape in the base frame).
std::pair<double, double> HeightRange(const RobotModel& model) {
  const KinematicTree tree(model);
  double lo = 1e9, hi = -1e9;
  for (int l = 0; l < tree.link_count(); ++l) {
    const LinkModel& link = model.links[l];
    Vec3 half = 0.5 * link.size_m;
    if (link.shape != LinkModel::Shape::kBox)
      half = {link.size_m.x(), link.size_m.x(), 0.5 * link.size_m.z()};
    const Eigen::Isometry3d frame = tree.CollisionInBase(l);
    const Vec3 extent = frame.linear().cwiseAbs() * half;
    lo = std::min(lo, frame.translation().z() - extent.z());
    hi = std::max(hi, frame.translation().z() + extent.z());
  }
  return {lo, hi};
}

TEST(RobotModel, KidSizeHumanoidMatchesTheRealRobot) {
  const RobotModel m = DefaultRobotModel(RobotKind::kHumanoid, testing::AssetsDir());
  EXPECT_EQ(m.kind, RobotKind::kHumanoid);
  EXPECT_EQ(m.base_link, "torso");
  EXPECT_NEAR(m.total_mass_kg(), 2.9, 0.1);
  const auto [lo, hi] = HeightRange(m);
  EXPECT_NEAR(hi - lo, 0.45, 0.02);
  const JointModel* pan = m.FindJoint("head_pan");
  const JointModel* tilt = m.FindJoint("head_tilt");
  ASSERT_NE(pan, nullptr);
  ASSERT_NE(tilt, nullptr);
  EXPECT_EQ(pan->type, JointModel::Type::kRevolute);
  EXPECT_NEAR(pan->lower_rad, -DegToRad(135), 1e-4);
  EXPECT_NEAR(pan->upper_rad, DegToRad(135), 1e-4);
  EXPECT_NEAR(tilt->lower_rad, -DegToRad(90), 1e-4);
  EXPECT_NEAR(tilt->upper_rad, DegToRad(90), 1e-4);
  EXPECT_GT(pan->max_speed_radps, 0.0);
  EXPECT_GT(pan->max_effort_nm, 0.0);
  EXPECT_NEAR(pan->axis.z(), 1.0, 1e-12);
  EXPECT_NEAR(tilt->axis.y(), 1.0, 1e-12);
  ASSERT_NE(m.FindLink("camera"), nullptr);
  for (const LinkModel& link : m.links) {
    EXPECT_GT(link.mass_kg, 0.0) << link.name;
    EXPECT_GT(link.inertia_diagonal.minCoeff(), 0.0) << link.name;
  }
}

TEST(RobotModel, RoboSapienMatchesTheToy) {
  const RobotModel m = DefaultRobotModel(RobotKind::kRoboSapien, testing::AssetsDir());
  EXPECT_NEAR(m.total_mass_kg(), 2.0, 0.1);
  const auto [lo, hi] = HeightRange(m);
  EXPECT_NEAR(hi - lo, 0.34, 0.02);
  for (const JointModel& joint : m.joints) {
    EXPECT_EQ(joint.type, JointModel::Type::kFixed) << joint.name << ": the head is fixed";
  }
  // Camera pitched down: its optical axis points below the horizon.
  const KinematicTree tree(m);
  const Vec3 axis = tree.LinkInBase(tree.LinkIndex("camera")).linear().col(0);
  EXPECT_LT(axis.z(), -0.5);
}

TEST(RobotModel, DefaultParametersDescribeTwoDifferentRobots) {
  const LocomotionModel h = DefaultLocomotion(RobotKind::kHumanoid);
  const LocomotionModel r = DefaultLocomotion(RobotKind::kRoboSapien);
  EXPECT_NEAR(h.fast_speed_mps, 0.25, 0.05);
  EXPECT_GT(h.max_left_mps, 0.0);
  EXPECT_EQ(r.max_left_mps, 0.0);
  EXPECT_LT(r.slow_speed_mps, r.fast_speed_mps);
  const CameraModel hc = DefaultCamera(RobotKind::kHumanoid);
  const CameraModel rc = DefaultCamera(RobotKind::kRoboSapien);
  EXPECT_GT(rc.horizontal_fov_rad, hc.horizontal_fov_rad);
  EXPECT_GT(rc.vertical_fov_rad, hc.vertical_fov_rad);
}

// ---- broken URDFs ------------------------------------------------------------------------------

std::string Inertial(const std::string& mass = "1",
                     const std::string& inertia =
                         "ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"") {
  return "<inertial><mass value=\"" + mass + "\"/><inertia " + inertia + "/></inertial>";
}
const std::string kBox = "<collision><geometry><box size=\"0.1 0.1 0.1\"/></geometry></collision>";

std::string Link(const std::string& name, const std::string& inside = Inertial() + kBox) {
  return "<link name=\"" + name + "\">" + inside + "</link>";
}
std::string Joint(const std::string& name, const std::string& parent, const std::string& child,
                  const std::string& type = "fixed", const std::string& inside = "") {
  return "<joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent +
         "\"/><child link=\"" + child + "\"/><origin xyz=\"0 0 0.1\" rpy=\"0 0 0\"/>" + inside +
         "</joint>";
}
std::string Repeat(const std::string& text, int times) {
  std::string out;
  for (int i = 0; i < times; ++i) out += text;
  return out;
}
std::string Robot(const std::string& body) {
  return "<?xml version=\"1.0\"?><robot name=\"t\">" + body + "</robot>";
}
// A valid robot: a body and a camera on a fixed joint, plus whatever a case adds.
std::string Valid(const std::string& extra = "") {
  return Robot(Link("body") + Link("camera") + Joint("camera_mount", "body", "camera") + extra);
}
const std::string kLimit =
    "<axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" velocity=\"2\" effort=\"1\"/>";

struct BrokenCase {
  std::string name;
  std::string urdf;                   // empty: no file at all
  std::vector<std::string> expected;  // substrings of the message besides the file name
  RobotKind kind = RobotKind::kRoboSapien;
};

std::ostream& operator<<(std::ostream& out, const BrokenCase& c) { return out << c.name; }

class BrokenUrdf : public ::testing::TestWithParam<BrokenCase> {};

TEST_P(BrokenUrdf, ThrowsInputErrorNamingFileAndElement) {
  const BrokenCase& c = GetParam();
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "headstart_sim_urdf";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / (c.name + ".urdf")).string();
  std::filesystem::remove(path);
  if (!c.urdf.empty()) std::ofstream(path) << c.urdf;
  try {
    LoadRobotModel(path, c.kind);
    FAIL() << "no error for " << c.name;
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path), std::string::npos) << message;
    for (const std::string& part : c.expected) {
      EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' not in: " << message;
    }
  }
  std::filesystem::remove(path);
}

INSTANTIATE_TEST_SUITE_P(
    Table, BrokenUrdf,
    ::testing::Values(
        BrokenCase{"missing_file", "", {"cannot open"}},
        BrokenCase{"bad_xml", "<robot name=\"t\"><link name=\"body\">", {"not well-formed XML"}},
        BrokenCase{"no_robot", "<?xml version=\"1.0\"?><model/>", {"<robot>"}},
        // Nesting deeper than the XML parser's cap is refused before any recursive walk.
        BrokenCase{"deep_nesting",
                   Robot(Link("body", Repeat("<b>", 20000) + Repeat("</b>", 20000))),
                   {"not well-formed XML", "nested deeper than 256"}},
        BrokenCase{"doctype",
                   "<!DOCTYPE robot [<!ENTITY n \"body\">]><robot name=\"t\">" + Link("&n;") +
                       Link("camera") + Joint("camera_mount", "body", "camera") + "</robot>",
                   {"<!DOCTYPE>"}},
        BrokenCase{"not_utf8",
                   Robot(Link("b\xe9") + Link("camera") + Joint("m", "b\xe9", "camera")),
                   {"not well-formed XML", "line 1"}},
        BrokenCase{"zero_mass",
                   Robot(Link("body", Inertial("0") + kBox) + Link("camera") +
                         Joint("camera_mount", "body", "camera")),
                   {"link 'body'", "mass", "> 0"}},
        BrokenCase{"negative_mass",
                   Robot(Link("body", Inertial("-2") + kBox) + Link("camera") +
                         Joint("camera_mount", "body", "camera")),
                   {"link 'body'", "mass"}},
        BrokenCase{
            "non_pd_inertia",
            Robot(Link("body",
                       Inertial("1",
                                "ixx=\"1\" ixy=\"2\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"") +
                           kBox) +
                  Link("camera") + Joint("camera_mount", "body", "camera")),
            {"link 'body'", "positive definite"}},
        BrokenCase{
            "zero_inertia",
            Robot(Link("body",
                       Inertial("1",
                                "ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"") +
                           kBox) +
                  Link("camera") + Joint("camera_mount", "body", "camera")),
            {"link 'body'", "positive definite"}},
        BrokenCase{
            "impossible_inertia",
            Robot(Link("body",
                       Inertial("1",
                                "ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"5\"") +
                           kBox) +
                  Link("camera") + Joint("camera_mount", "body", "camera")),
            {"link 'body'", "triangle"}},
        BrokenCase{"nan_mass",
                   Robot(Link("body", Inertial("nan") + kBox) + Link("camera") +
                         Joint("camera_mount", "body", "camera")),
                   {"link 'body'", "finite"}},
        BrokenCase{
            "inf_inertia",
            Robot(Link("body",
                       Inertial("1",
                                "ixx=\"inf\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"") +
                           kBox) +
                  Link("camera") + Joint("camera_mount", "body", "camera")),
            {"link 'body'", "finite"}},
        BrokenCase{
            "nan_joint_origin",
            Robot(Link("body") + Link("camera") +
                  "<joint name=\"camera_mount\" type=\"fixed\"><parent link=\"body\"/><child "
                  "link=\"camera\"/><origin xyz=\"0 NaN 0\"/></joint>"),
            {"joint 'camera_mount'", "finite"}},
        BrokenCase{"revolute_without_limits",
                   Valid(Link("arm") +
                         Joint("shoulder", "body", "arm", "revolute", "<axis xyz=\"0 0 1\"/>")),
                   {"joint 'shoulder'", "limit"}},
        BrokenCase{"revolute_limit_missing_velocity",
                   Valid(Link("arm") + Joint("shoulder", "body", "arm", "revolute",
                                             "<limit lower=\"-1\" upper=\"1\" effort=\"1\"/>")),
                   {"joint 'shoulder'", "velocity"}},
        BrokenCase{"inverted_limits",
                   Valid(Link("arm") +
                         Joint("shoulder", "body", "arm", "revolute",
                               "<limit lower=\"1\" upper=\"-1\" velocity=\"2\" effort=\"1\"/>")),
                   {"joint 'shoulder'", "lower < upper"}},
        BrokenCase{"zero_velocity_limit",
                   Valid(Link("arm") +
                         Joint("shoulder", "body", "arm", "revolute",
                               "<limit lower=\"-1\" upper=\"1\" velocity=\"0\" effort=\"1\"/>")),
                   {"joint 'shoulder'", "velocity"}},
        BrokenCase{"continuous_joint",
                   Valid(Link("wheel") + Joint("axle", "body", "wheel", "continuous", kLimit)),
                   {"joint 'axle'", "fixed, revolute"}},
        BrokenCase{"two_roots", Valid(Link("loose")), {"'body'", "'loose'", "one root"}},
        BrokenCase{"cycle",
                   Robot(Link("body") + Link("camera") + Joint("camera_mount", "body", "camera") +
                         Joint("back", "camera", "body")),
                   {"link 'body'", "cycle"}},
        BrokenCase{"two_parents",
                   Valid(Link("arm") + Joint("a", "body", "arm") + Joint("b", "camera", "arm")),
                   {"joint 'b'", "'arm'", "already has parent"}},
        BrokenCase{"unknown_child",
                   Valid(Joint("ghost", "body", "nobody")),
                   {"joint 'ghost'", "'nobody'"}},
        BrokenCase{"missing_collision",
                   Robot(Link("body", Inertial()) + Link("camera") +
                         Joint("camera_mount", "body", "camera")),
                   {"link 'body'", "collision"}},
        BrokenCase{
            "missing_inertial",
            Robot(Link("body", kBox) + Link("camera") + Joint("camera_mount", "body", "camera")),
            {"link 'body'", "inertial"}},
        BrokenCase{
            "mesh_collision",
            Robot(
                Link("body",
                     Inertial() +
                         "<collision><geometry><mesh filename=\"b.stl\"/></geometry></collision>") +
                Link("camera") + Joint("camera_mount", "body", "camera")),
            {"link 'body'", "box, cylinder, sphere"}},
        BrokenCase{
            "zero_size_box",
            Robot(
                Link("body",
                     Inertial() +
                         "<collision><geometry><box size=\"0.1 0 0.1\"/></geometry></collision>") +
                Link("camera") + Joint("camera_mount", "body", "camera")),
            {"link 'body'", "size"}},
        BrokenCase{"duplicate_link", Valid(Link("body")), {"link 'body'", "twice"}},
        BrokenCase{"no_camera_link", Robot(Link("body")), {"link 'camera'", "missing"}},
        BrokenCase{"humanoid_without_head", Valid(), {"joint 'head_pan'"}, RobotKind::kHumanoid}),
    [](const ::testing::TestParamInfo<BrokenCase>& param_info) { return param_info.param.name; });

TEST(RobotModel, DevicesAndMissingFilesAreRefusedUnread) {
  for (const auto& [path, expected] : std::vector<std::pair<std::string, std::string>>{
           {"/dev/zero",
            "/dev/zero: not a regular file (a device, pipe or socket), not a humanoid URDF file"},
           {"/nonexistent/kidsize.urdf",
            "/nonexistent/kidsize.urdf: cannot open humanoid URDF file (no such file)"}}) {
    try {
      LoadRobotModel(path, RobotKind::kHumanoid);
      ADD_FAILURE() << path << " was read";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), expected);
    }
  }
}

TEST(RobotModel, JointLimitsBeyondOneTurnAreRefused) {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / "headstart_wide_limits.urdf";
  std::ofstream(path) << Valid(Link("arm") +
                               Joint("shoulder", "body", "arm", "revolute",
                                     "<axis xyz=\"0 0 1\"/><limit lower=\"-1e9\" upper=\"1e9\" "
                                     "velocity=\"2\" effort=\"1\"/>"));
  try {
    LoadRobotModel(path.string(), RobotKind::kRoboSapien);
    FAIL() << "limits of 1e9 rad were accepted";
  } catch (const InputError& e) {
    const std::string message = e.what();
    for (const std::string& part :
         {path.string(), std::string("joint 'shoulder'"), std::string("physical range"),
          std::string("-6.2832 .. 6.2832 rad")}) {
      EXPECT_NE(message.find(part), std::string::npos) << part << " not in: " << message;
    }
  }
  std::filesystem::remove(path);
}

TEST(RobotModel, TheValidTemplateOfTheTableLoads) {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / "headstart_sim_valid.urdf";
  std::ofstream(path) << Valid(Link("arm") + Joint("shoulder", "body", "arm", "revolute", kLimit));
  const RobotModel m = LoadRobotModel(path.string(), RobotKind::kRoboSapien);
  EXPECT_EQ(m.base_link, "body");
  ASSERT_EQ(m.links.size(), 3u);
  ASSERT_NE(m.FindJoint("shoulder"), nullptr);
  EXPECT_EQ(m.FindJoint("shoulder")->upper_rad, 1.0);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace headstart::sim
