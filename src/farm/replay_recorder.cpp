#include "farm/replay_recorder.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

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
  const Eigen::Isometry3d camera =
      tree.LinkInBase(link) * Eigen::Translation3d(model.camera.offset_m);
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
    const double half = link.shape == sim::LinkModel::Shape::kBox
                            ? 0.5 * std::max(link.size_m.x(), link.size_m.y())
                            : link.size_m.x();
    radius = std::max(radius, half);
  }
  return radius > 0.0 ? radius : 0.12;
}

}  // namespace

ReplayRecorder::ReplayRecorder(std::shared_ptr<const sim::WorldSpec> world)
    : world_(std::move(world)) {
  HEADSTART_DEMAND(world_ != nullptr, "a replay recorder needs the job's world");
}

void ReplayRecorder::Start(const tasks::Snapshot& snapshot) {
  replay_ = io::Replay{};
  replay_.field = world_->field;
  for (const tasks::RobotSnapshot& r : snapshot.robots) {
    const sim::RobotModel& model = world_->model(r.kind);
    io::ReplayRobot robot;
    robot.name = r.label;
    robot.kind = sim::RobotName(r.kind);
    robot.radius_m = FootprintRadius(model);
    robot.camera = CameraOf(model);
    robot.height_m = robot.camera->height_m;
    replay_.robots.push_back(std::move(robot));
  }
  if (!snapshot.robots.empty())
    replay_.camera_period_s = 1.0 / world_->model(snapshot.robots.front().kind).camera.rate_hz;
  history_.assign(snapshot.robots.size(), RobotHistory{});
  decision_stream_.assign(snapshot.robots.size(), -1);
  chosen_at_.assign(snapshot.robots.size(), 0);
  key_ = snapshot.key;
  first_step_ = snapshot.physics_steps;
  goals_a_ = goals_b_ = 0;
  ball_out_ = false;
  started_ = true;
}

std::int64_t ReplayRecorder::Frame(const tasks::Snapshot& s) {
  const std::int64_t frame = s.physics_steps - first_step_;
  const auto frames = static_cast<std::int64_t>(replay_.frames());
  HEADSTART_DEMAND(frame == frames || frame == frames - 1,
                   "replay recorder: physics step " + std::to_string(s.physics_steps) + " after " +
                       std::to_string(first_step_ + frames - 1) +
                       " (one recorder per episode, every step)");
  HEADSTART_DEMAND(s.robots.size() == replay_.robots.size(),
                   "replay recorder: the number of robots changed");
  if (frame == frames) {
    replay_.time_s.push_back(s.time_s);
    replay_.ball.push_back(s.ball_position.head<2>());
    for (std::size_t i = 0; i < s.robots.size(); ++i) {
      io::ReplayRobot& robot = replay_.robots[i];
      robot.poses.push_back(s.robots[i].pose);
      if (s.robots[i].kind == sim::RobotKind::kHumanoid) {
        robot.pan_rad.push_back(s.robots[i].head_pan_rad);
        robot.tilt_rad.push_back(s.robots[i].head_tilt_rad);
      }
    }
  } else {
    // A later snapshot of the same step (a camera frame, a decision) holds the newest truth.
    const auto f = static_cast<std::size_t>(frame);
    replay_.ball[f] = s.ball_position.head<2>();
    for (std::size_t i = 0; i < s.robots.size(); ++i) {
      io::ReplayRobot& robot = replay_.robots[i];
      robot.poses[f] = s.robots[i].pose;
      if (!robot.pan_rad.empty()) {
        robot.pan_rad[f] = s.robots[i].head_pan_rad;
        robot.tilt_rad[f] = s.robots[i].head_tilt_rad;
      }
    }
  }
  if (s.goals_b > goals_b_) replay_.events.push_back({frame, -1, "goal", "goal B"});
  if (s.goals_a > goals_a_) replay_.events.push_back({frame, -1, "goal", "goal A"});
  if (s.ball_out && !ball_out_) replay_.events.push_back({frame, -1, "ball_out", ""});
  goals_a_ = s.goals_a;
  goals_b_ = s.goals_b;
  ball_out_ = s.ball_out;
  return frame;
}

namespace {

io::ReplayFilter& FilterNamed(io::ReplayRobot& robot, const std::string& name,
                              const std::string& kind) {
  for (io::ReplayFilter& f : robot.filters) {
    if (f.name == name) return f;
  }
  robot.filters.push_back({name, kind, {}});
  return robot.filters.back();
}

// A filter's sample; a second one in the same frame replaces the first.
void AddSample(io::ReplayFilter& filter, const io::ReplayEstimate& sample) {
  if (!filter.samples.empty() && filter.samples.back().frame == sample.frame)
    filter.samples.back() = sample;
  else
    filter.samples.push_back(sample);
}

}  // namespace

void ReplayRecorder::AddCameraFrame(std::int64_t frame, const tasks::Snapshot& s) {
  for (std::size_t i = 0; i < s.robots.size(); ++i) {
    const tasks::RobotSnapshot& r = s.robots[i];
    io::ReplayRobot& robot = replay_.robots[i];
    RobotHistory& history = history_[i];
    const bool grid = r.grid_cells_x > 0;
    // Robots the task keeps no beliefs for and that saw nothing have no camera of their own here.
    if (!r.has_pose_belief && !r.has_ball_belief && !grid && !r.has_memory &&
        r.detections.empty() && r.occluded.empty())
      continue;
    io::ReplayCameraFrame camera;
    camera.frame = frame;
    for (const Detection& d : r.detections) {
      camera.detections.push_back(
          {static_cast<int>(d.object), d.range_m, d.bearing_rad, d.side_known, d.false_positive});
    }
    for (const ObjectId o : r.occluded) camera.occluded.push_back(static_cast<int>(o));
    if (!robot.camera_frames.empty() && robot.camera_frames.back().frame == frame)
      robot.camera_frames.back() = camera;
    else
      robot.camera_frames.push_back(std::move(camera));

    if (r.has_pose_belief) {
      io::ReplayEstimate e;
      e.frame = frame;
      e.x_m = r.pose_mean.x();
      e.y_m = r.pose_mean.y();
      e.phi_rad = r.pose_mean.z();
      e.cov_xx = r.pose_covariance(0, 0);
      e.cov_xy = r.pose_covariance(0, 1);
      e.cov_yy = r.pose_covariance(1, 1);
      e.cov_phiphi = r.pose_covariance(2, 2);
      AddSample(FilterNamed(robot, grid ? "grid localiser" : "pose filter", "pose"), e);
    }
    if (r.has_ball_belief || history.ball_seen) {
      // Once seen, a ball filter that loses its estimate says so (an invalid sample).
      io::ReplayEstimate e;
      e.frame = frame;
      e.valid = r.has_ball_belief;
      e.x_m = r.ball_mean.x();
      e.y_m = r.ball_mean.y();
      e.cov_xx = r.ball_covariance(0, 0);
      e.cov_xy = r.ball_covariance(0, 1);
      e.cov_yy = r.ball_covariance(1, 1);
      AddSample(FilterNamed(robot, "ball filter", "ball"), e);
      history.ball_seen = true;
    }
    if (r.has_memory) AddMemory(frame, r, robot, history);
    if (grid) {
      if (!robot.grid) {
        robot.grid.emplace();
        robot.grid->x0_m = r.grid_x0_m;
        robot.grid->y0_m = r.grid_y0_m;
        robot.grid->cell_m = r.grid_cell_m;
        robot.grid->nx = r.grid_cells_x;
        robot.grid->ny = r.grid_cells_y;
      }
      io::ReplayGrid& g = *robot.grid;
      const auto cells = static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny);
      HEADSTART_DEMAND(
          r.grid_probabilities.size() == cells * static_cast<std::size_t>(r.grid_heading_bins),
          "replay recorder: the grid's size changed");
      std::vector<float> belief(cells, 0.0f);  // summed over headings
      const double* p = r.grid_probabilities.data();
      for (int h = 0; h < r.grid_heading_bins; ++h, p += cells) {
        for (std::size_t c = 0; c < cells; ++c) belief[c] += static_cast<float>(p[c]);
      }
      if (!g.frames.empty() && g.frames.back() == frame)
        g.belief.back() = std::move(belief);
      else {
        g.frames.push_back(frame);
        g.belief.push_back(std::move(belief));
      }
    }
  }
}

void ReplayRecorder::AddMemory(std::int64_t frame, const tasks::RobotSnapshot& r,
                               io::ReplayRobot& robot, RobotHistory& history) {
  // A memory has means only: its covariances are NaN ("not known"), never zero.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto point = [&](const Vec2& at) {
    io::ReplayEstimate e{frame, at.x(), at.y(), 0.0, nan, nan, nan, nan, std::isfinite(at.x())};
    if (!e.valid) e.x_m = e.y_m = nan;
    return e;
  };
  if (std::isfinite(r.memory_pose.x)) {
    io::ReplayEstimate e = point(r.memory_pose.position());
    e.phi_rad = r.memory_pose.phi;
    AddSample(FilterNamed(robot, "dead reckoning", "pose"), e);
  }
  // Once remembered, a forgotten point says so (an invalid sample).
  history.memory_ball = history.memory_ball || std::isfinite(r.memory_ball.x());
  history.memory_goal = history.memory_goal || std::isfinite(r.memory_goal.x());
  if (history.memory_ball)
    AddSample(FilterNamed(robot, "ball memory", "ball"), point(r.memory_ball));
  if (history.memory_goal)
    AddSample(FilterNamed(robot, "goal B memory", "goal"), point(r.memory_goal));
}

void ReplayRecorder::AddEvents(std::int64_t frame, const tasks::Snapshot& s) {
  for (std::size_t i = 0; i < s.robots.size(); ++i) {
    const tasks::RobotSnapshot& r = s.robots[i];
    RobotHistory& history = history_[i];
    const int robot = static_cast<int>(i);
    // One event per count, so that a replay's events add up to the episode row's counts.
    for (int k = history.kidnaps; k < r.kidnaps; ++k)
      replay_.events.push_back({frame, robot, "kidnapped", r.kidnap});
    for (int k = history.filter_resets; k < r.filter_resets; ++k)
      replay_.events.push_back({frame, robot, "filter_reset", ""});
    for (int k = history.relocalisations; k < r.relocalisations; ++k)
      replay_.events.push_back({frame, robot, "relocalised", ""});
    if (r.pose_lost && !history.lost) replay_.events.push_back({frame, robot, "lost", ""});
    history.kidnaps = std::max(history.kidnaps, r.kidnaps);
    history.filter_resets = std::max(history.filter_resets, r.filter_resets);
    history.relocalisations = std::max(history.relocalisations, r.relocalisations);
    history.lost = r.pose_lost;
  }
}

void ReplayRecorder::AddDecisions(std::int64_t frame, const tasks::Snapshot& s) {
  if (s.spec == nullptr) return;
  // Discrete actions by index, or continuous ones by their values (scripted play's field point).
  const std::size_t actions = s.spec->action_names.size();
  const std::size_t values = actions > 0 ? 0 : s.spec->action_value_names.size();
  if (actions == 0 && values == 0) return;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < s.robots.size(); ++i) {
    const tasks::RobotSnapshot& r = s.robots[i];
    // The reset's snapshot (decision 0) has no decision.
    if (!r.controlled || s.decision <= 0 || (values == 0 && r.action.index < 0)) continue;
    if (decision_stream_[i] < 0) {
      decision_stream_[i] = static_cast<int>(replay_.decisions.size());
      io::ReplayDecisions d;
      d.robot = static_cast<int>(i);
      d.actions = s.spec->action_names;
      if (values > 0) d.value_names = s.spec->action_value_names;
      d.extras = {{"novelty", {}}, {"motivation", {}}, {"expert weight 1-λ", {}}};
      replay_.decisions.push_back(std::move(d));
    }
    io::ReplayDecisions& d = replay_.decisions[static_cast<std::size_t>(decision_stream_[i])];
    // The snapshot follows the decision's step; the page draws a decision from where it was taken.
    d.frames.push_back(chosen_at_[i]);
    d.reward.push_back(r.reward);
    if (values > 0) {
      HEADSTART_DEMAND(values <= r.action.values.size(), "replay recorder: too many action values");
      d.values.emplace_back(r.action.values.begin(),
                            r.action.values.begin() + static_cast<std::ptrdiff_t>(values));
    } else {
      d.action.push_back(r.action.index);
      d.allowed.push_back(r.allowed.size() == actions ? r.allowed
                                                      : std::vector<bool>(actions, true));
      d.q.push_back(r.agent.q_values.size() == actions ? r.agent.q_values
                                                       : std::vector<double>(actions, nan));
    }
    d.extras[0].second.push_back(r.agent.novelty);
    d.extras[1].second.push_back(r.agent.motivation);
    d.extras[2].second.push_back(r.agent.expert_weight);
  }
  // Every robot's next decision is taken here (the first one at the reset's snapshot).
  std::fill(chosen_at_.begin(), chosen_at_.end(), frame);
}

void ReplayRecorder::OnSnapshot(const tasks::Snapshot& snapshot) {
  if (!started_) Start(snapshot);
  HEADSTART_DEMAND(snapshot.key.episode == key_.episode &&
                       snapshot.key.seed_index == key_.seed_index &&
                       snapshot.key.run_seed == key_.run_seed,
                   "replay recorder: a snapshot of another episode (one recorder per episode)");
  const std::int64_t frame = Frame(snapshot);
  if (snapshot.physics_step) return;
  AddCameraFrame(frame, snapshot);
  AddEvents(frame, snapshot);
  if (snapshot.decision_point) AddDecisions(frame, snapshot);
}

io::Replay ReplayRecorder::Take() {
  HEADSTART_DEMAND(started_, "no episode was recorded");
  started_ = false;
  // Values no decision had (a Q-less agent, no novelty) are left out rather than drawn as gaps.
  const auto known = [](double v) { return !std::isnan(v); };
  for (io::ReplayDecisions& d : replay_.decisions) {
    std::erase_if(d.extras, [&](const auto& extra) {
      return std::none_of(extra.second.begin(), extra.second.end(), known);
    });
    const bool any_q = std::any_of(d.q.begin(), d.q.end(), [&](const std::vector<double>& q) {
      return std::any_of(q.begin(), q.end(), known);
    });
    if (!any_q) d.q.clear();
  }
  return std::move(replay_);
}

}  // namespace headstart::farm
