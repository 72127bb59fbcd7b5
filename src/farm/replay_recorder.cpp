#include "farm/replay_recorder.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "sim/kinematics.hpp"

namespace headstart::farm {

namespace {

// The camera's height, forward offset and fixed downward pitch with the head joints at zero; the
// page's pinhole view turns it by the recorded pan and tilt.
io::ReplayCamera CameraOf(const sim::RobotModel& model) {
  sim::KinematicTree tree(model);
  const std::vector<double> zeros(model.joints.size(), 0.0);
  tree.Update(zeros);
  const int link = tree.LinkIndex(model.camera.link);
  HEADSTART_DEMAND(link >= 0, "the robot model has no camera link " + model.camera.link);
  const Eigen::Isometry3d camera = tree.LinkInBase(link) * Eigen::Translation3d(model.camera.offset_m);
  const Vec3 axis = camera.linear().col(0);  // the optical axis
  io::ReplayCamera out;
  out.horizontal_fov_rad = model.camera.horizontal_fov_rad;
  out.vertical_fov_rad = model.camera.vertical_fov_rad;
  out.max_range_m = model.camera.max_range_m;
  out.height_m = camera.translation().z() + sim::StanceHeight(model);
  out.forward_m = camera.translation().x();
  out.pitch_rad = -std::asin(std::clamp(axis.z(), -1.0, 1.0));
  return out;
}

// Footprint for drawing: the widest ground-plane extent of any link, about the body's origin.
double FootprintRadius(const sim::RobotModel& model) {
  double radius = 0.0;
  for (const sim::LinkModel& link : model.links) {
    const double half = link.shape == sim::LinkModel::Shape::kBox ? 0.5 * std::max(link.size_m.x(), link.size_m.y())
                                                                  : link.size_m.x();
    radius = std::max(radius, half);
  }
  return radius > 0.0 ? radius : 0.12;
}

}  // namespace

void ReplayRecorder::OnBuilt(const sim::World& world) {
  replay_ = io::Replay{};
  kinds_.clear();
  replay_.field = world.spec().field;
  for (const sim::RobotKind kind : {sim::RobotKind::kHumanoid, sim::RobotKind::kRoboSapien}) {
    if (!world.present(kind)) continue;
    const sim::RobotModel& model = kind == sim::RobotKind::kHumanoid ? world.spec().humanoid : world.spec().robosapien;
    io::ReplayRobot robot;
    robot.name = sim::RobotName(kind);
    robot.kind = robot.name;
    robot.radius_m = FootprintRadius(model);
    robot.camera = CameraOf(model);
    robot.height_m = robot.camera->height_m;
    replay_.robots.push_back(std::move(robot));
    kinds_.push_back(kind);
  }
  if (!kinds_.empty()) {
    const sim::RobotModel& model = kinds_.front() == sim::RobotKind::kHumanoid ? world.spec().humanoid : world.spec().robosapien;
    replay_.camera_period_s = 1.0 / model.camera.rate_hz;
  }
  last_steps_ = -1;
  goals_a_ = goals_b_ = 0;
  ball_out_ = false;
  built_ = true;
  AddFrame(world);
}

void ReplayRecorder::OnState(const sim::World& world) {
  if (built_) AddFrame(world);
}

void ReplayRecorder::AddFrame(const sim::World& world) {
  // A Place* between two steps changes the current frame rather than adding one.
  const bool same = world.steps() == last_steps_;
  last_steps_ = world.steps();
  if (same) {
    replay_.time_s.pop_back();
    replay_.ball.pop_back();
    for (io::ReplayRobot& robot : replay_.robots) {
      robot.poses.pop_back();
      if (!robot.pan_rad.empty()) {
        robot.pan_rad.pop_back();
        robot.tilt_rad.pop_back();
      }
    }
  }
  replay_.time_s.push_back(world.time_s());
  replay_.ball.push_back(world.BallPosition());
  for (std::size_t i = 0; i < kinds_.size(); ++i) {
    io::ReplayRobot& robot = replay_.robots[i];
    robot.poses.push_back(world.RobotPose(kinds_[i]));
    if (kinds_[i] == sim::RobotKind::kHumanoid) {
      const sim::HeadState head = world.head();
      robot.pan_rad.push_back(head.pan_rad);
      robot.tilt_rad.push_back(head.tilt_rad);
    }
  }
  const auto frame = static_cast<std::int64_t>(replay_.time_s.size()) - 1;
  const sim::WorldStats& stats = world.stats();
  if (stats.goals_b > goals_b_) replay_.events.push_back({frame, -1, "goal", "goal B"});
  if (stats.goals_a > goals_a_) replay_.events.push_back({frame, -1, "goal", "goal A"});
  if (stats.ball_out && !ball_out_) replay_.events.push_back({frame, -1, "ball_out", ""});
  goals_a_ = stats.goals_a;
  goals_b_ = stats.goals_b;
  ball_out_ = stats.ball_out;
}

void ReplayRecorder::OnCapture(const sim::World& /*world*/, sim::RobotKind robot, const CameraFrame& frame) {
  if (!built_) return;
  const auto it = std::find(kinds_.begin(), kinds_.end(), robot);
  HEADSTART_DEMAND(it != kinds_.end(), "a camera frame of a robot that is not in the world");
  io::ReplayRobot& r = replay_.robots[static_cast<std::size_t>(it - kinds_.begin())];
  io::ReplayCameraFrame camera;
  camera.frame = static_cast<std::int64_t>(replay_.time_s.size()) - 1;
  for (const Detection& d : frame.detections) {
    camera.detections.push_back({static_cast<int>(d.object), d.range_m, d.bearing_rad, d.side_known, d.false_positive});
  }
  for (const ObjectId o : frame.occluded) camera.occluded.push_back(static_cast<int>(o));
  // Two captures in one frame (a task looking twice): the later one is what the robot saw.
  if (!r.camera_frames.empty() && r.camera_frames.back().frame == camera.frame) r.camera_frames.back() = camera;
  else r.camera_frames.push_back(std::move(camera));
}

io::Replay ReplayRecorder::Take() {
  HEADSTART_DEMAND(built_, "no world was built while recording");
  built_ = false;
  return std::move(replay_);
}

}  // namespace headstart::farm
