#include "tasks/head_actuation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/error.hpp"
#include "core/random.hpp"
#include "perception/landmarks.hpp"
#include "tasks/scripted_play.hpp"
#include "tasks/snapshot.hpp"
#include "tasks/snapshot_fill.hpp"

namespace headstart::tasks {

// Defaults of HeadTaskParams and why:
// - tau = 10: the paper's domain (its novelty bound m tau^2 = 1000 assumes it).
// - Goal distances 0..7.2 m on the 6 x 4 m field: a sigmoid centred at 3 m with slope 1/m spreads
//   them over 0.5..9.8. Ball distance: growth 0.4/m (0.5 m -> 1.8, 3 m -> 7).
// - Uncertainties: growth 0.5 maps "well localised" (~0.1, see UncertaintyWeights) to ~0.5 and a
//   lost robot (tens) to ~tau, so the useful range is spread out.
// - c_p = 0.5 rad/s: an object unseen for 2 s that needs 1 rad of head turn has priority 6.3.
// - The scan sweeps at 1.5 rad/s, below the camera's 2 rad/s blur threshold; 3.5 s covers one sweep
//   of the whole +-135 deg reachable view (4.7 rad), which an unlocalised robot needs.
// - scan_sigmas 2: the sweep covers +-2 sigma of the predicted bearing (95 %).

void ValidateHeadTaskParams(const HeadTaskParams& p) {
  const auto need = [](bool ok, const std::string& key, const std::string& allowed) {
    if (!ok) throw InputError("head." + key + " " + allowed);
  };
  const auto positive = [&](double v, const std::string& key) {
    need(std::isfinite(v) && v > 0.0, key, "must be finite and > 0");
  };
  positive(p.tau, "tau");
  positive(p.goal_distance_a, "goal_distance_a");
  need(std::isfinite(p.goal_distance_b), "goal_distance_b", "must be finite");
  positive(p.robot_uncertainty_a, "robot_uncertainty_a");
  positive(p.ball_distance_a, "ball_distance_a");
  positive(p.ball_uncertainty_a, "ball_uncertainty_a");
  positive(p.priority_cp, "priority_cp");
  positive(p.scan_seconds, "scan_seconds");
  positive(p.scan_speed_radps, "scan_speed");
  positive(p.scan_sigmas, "scan_sigmas");
  positive(p.lost_bearing_sigma_rad, "lost_bearing_sigma");
  need(std::isfinite(p.pan_limit_rad) && p.pan_limit_rad > 0.0 && p.pan_limit_rad <= kPi,
       "pan_limit", "must be in (0, 180] degrees");
  need(std::isfinite(p.tilt_limit_rad) && p.tilt_limit_rad > 0.0 && p.tilt_limit_rad <= 0.5 * kPi,
       "tilt_limit", "must be in (0, 90] degrees");
  need(std::isfinite(p.decision_pause_seconds) && p.decision_pause_seconds >= 0.0, "decision_pause",
       "must be finite and >= 0");
  perception::ValidateUncertaintyWeights(p.weights);
  perception::ValidatePoseFilterParams(p.pose_filter);
  perception::ValidateBallFilterParams(p.ball_filter);
}

const std::vector<std::string>& HeadStateNames() {
  static const std::vector<std::string> names = {
      "goal_a_distance",  "goal_b_distance", "robot_uncertainty", "ball_distance",
      "ball_uncertainty", "priority_post1",  "priority_post2",    "priority_post3",
      "priority_post4",   "priority_ball"};
  return names;
}

const std::vector<std::string>& HeadActionNames() {
  static const std::vector<std::string> names = {"post1", "post2", "post3", "post4", "ball"};
  return names;
}

learn::ContinuousEncoding HeadStateEncoding(const HeadTaskParams& p) {
  using K = learn::SquashEncoder::Kind;
  learn::ContinuousEncoding e;
  e.dims.push_back({K::kSigmoid, p.tau, p.goal_distance_a, p.goal_distance_b});
  e.dims.push_back({K::kSigmoid, p.tau, p.goal_distance_a, p.goal_distance_b});
  e.dims.push_back({K::kGrowth, p.tau, p.robot_uncertainty_a, 0.0});
  e.dims.push_back({K::kGrowth, p.tau, p.ball_distance_a, 0.0});
  e.dims.push_back({K::kGrowth, p.tau, p.ball_uncertainty_a, 0.0});
  for (int i = 0; i < kHeadActions; ++i) e.dims.push_back({K::kGrowth, p.tau, p.priority_cp, 0.0});
  for (const auto& d : e.dims) d.Validate();
  return e;
}

namespace {

Vec2 ObjectPosition(const FieldSpec& field, int object, const Vec2& ball) {
  return object < kPostCount ? field.PostPosition(object) : ball;
}

}  // namespace

learn::ActionMask ReachableObjects(const FieldSpec& field, const Pose2& pose_estimate,
                                   bool pose_lost, const Vec2& ball_estimate, bool ball_known,
                                   double pan_limit_rad) {
  learn::ActionMask allowed(kHeadActions, false);
  int nearest = 0;
  double nearest_bearing = std::numeric_limits<double>::infinity();
  for (int o = 0; o < kHeadActions; ++o) {
    const bool unknown = pose_lost || (o == kPostCount && !ball_known);
    if (unknown) {
      // Nothing says it is out of reach: the scan covers the whole reachable view.
      allowed[o] = true;
      continue;
    }
    // Ground objects never need more than 90 deg of tilt, so the pan limit decides.
    const double bearing =
        std::abs(ToRangeBearing(pose_estimate, ObjectPosition(field, o, ball_estimate)).bearing);
    allowed[o] = bearing <= pan_limit_rad;
    if (bearing < nearest_bearing) {
      nearest_bearing = bearing;
      nearest = o;
    }
  }
  if (learn::CountAllowed(allowed) == 0) allowed[nearest] = true;
  return allowed;
}

double HeadReward(const perception::UncertaintyWeights& weights,
                  const perception::PoseVariances& pose, const perception::BallVariances& ball) {
  return perception::LocalisationReward(weights, pose, ball);
}

std::string HeadPhaseName(HeadPhase phase) {
  switch (phase) {
    case HeadPhase::kSoccer:
      return "soccer";
    case HeadPhase::kFixed:
      return "fixed";
    case HeadPhase::kTest:
      return "test";
  }
  return "?";
}

namespace {

Vec2 DrawInside(const FieldSpec& field, RandomStream& rng, double margin_m) {
  return {rng.Uniform(-0.5 * field.length_m + margin_m, 0.5 * field.length_m - margin_m),
          rng.Uniform(-0.5 * field.width_m + margin_m, 0.5 * field.width_m - margin_m)};
}

// The ball is placed where a standing robot can see it: within 120 deg of its heading (inside the
// default 135 deg pan limit) and 0.5..4 m away. A ball behind a robot that may not turn would make
// the ball term of eq. 2 zero whatever the agent does.
constexpr double kBallMaxBearing = 120.0 * kPi / 180.0;
constexpr double kBallMinRange = 0.5;
constexpr double kBallMaxRange = 4.0;

// Robot inside the lines, the ball placed as above, the opponent apart from both.
HeadEpisodeStart DrawFrom(const FieldSpec& field, RandomStream& rng) {
  HeadEpisodeStart start;
  for (int attempt = 0; attempt < 10000; ++attempt) {
    const Vec2 robot = DrawInside(field, rng, 0.3);
    const Vec2 ball = DrawInside(field, rng, 0.3);
    const Vec2 opponent = DrawInside(field, rng, 0.4);
    start.robot = {robot.x(), robot.y(), rng.Uniform(-kPi, kPi)};
    start.ball = ball;
    start.opponent = {opponent.x(), opponent.y(), rng.Uniform(-kPi, kPi)};
    const RangeBearing seen = ToRangeBearing(start.robot, ball);
    if (seen.range > kBallMinRange && seen.range < kBallMaxRange &&
        std::abs(seen.bearing) < kBallMaxBearing && (opponent - robot).norm() > 0.6 &&
        (opponent - ball).norm() > 0.6) {
      return start;
    }
  }
  HEADSTART_DEMAND(false, "no separated head-task start found; the field is too small");
}

}  // namespace

HeadEpisodeStart DrawHeadStart(const FieldSpec& field, HeadPhase phase, std::uint64_t run_seed,
                               std::int64_t seed_index, std::int64_t episode) {
  RandomStream rng(DeriveSeed(run_seed, "head-start-" + HeadPhaseName(phase),
                              static_cast<std::uint64_t>(seed_index),
                              static_cast<std::uint64_t>(episode)));
  HeadEpisodeStart start = DrawFrom(field, rng);
  start.phase = phase;
  start.start_lost = phase != HeadPhase::kSoccer;
  return start;
}

std::vector<HeadEpisodeStart> KidnappedPositions(const FieldSpec& field, std::uint64_t run_seed,
                                                 std::int64_t seed_index, int count) {
  std::vector<HeadEpisodeStart> positions;
  for (int i = 0; i < count; ++i) {
    // One stream per position: position i does not depend on how many are drawn.
    RandomStream rng(DeriveSeed(run_seed, "head-kidnap", static_cast<std::uint64_t>(seed_index),
                                static_cast<std::uint64_t>(i)));
    HeadEpisodeStart start = DrawFrom(field, rng);
    start.phase = HeadPhase::kTest;
    start.start_lost = true;
    positions.push_back(start);
  }
  return positions;
}

// ---------------------------------------------------------------------------------------------

namespace {

constexpr double kNeverSeenSeconds = 1.0e6;  // "time since seen" of an object not seen yet
constexpr double kMinRotationRad = 1.0e-3;   // c below this counts as "no rotation needed"
constexpr double kKickRange = 0.3;           // soccer play: the robot kicks when this close, m
constexpr double kKickSpeed = 0.8;           // m/s, the ball rolls 1-2 m

// The humanoid is robot 0, the opponent (when present) robot 1.
constexpr sim::RobotId kMe = 0;
constexpr sim::RobotId kOpponent = 1;

sim::WorldStart MakeWorldStart(const HeadEpisodeStart& start, bool opponent) {
  sim::WorldStart w;
  w.robots = {{sim::RobotKind::kHumanoid, start.robot, 0}};
  if (opponent) w.robots.push_back({sim::RobotKind::kRoboSapien, start.opponent, 1});
  w.ball_position = start.ball;
  return w;
}

}  // namespace

HeadEpisode::HeadEpisode(std::shared_ptr<const sim::WorldSpec> world, const HeadTaskParams& params,
                         const HeadEpisodeStart& start, std::uint64_t world_seed)
    : spec_(std::move(world)),
      params_(params),
      phase_(start.phase),
      pose_filter_(spec_->field, params.pose_filter, start.robot),
      ball_filter_(params.ball_filter) {
  ValidateHeadTaskParams(params_);
  encoding_ = HeadStateEncoding(params_);
  world_ = std::make_unique<sim::World>(spec_, MakeWorldStart(start, params_.opponent_present),
                                        world_seed);
  kick_rng_ = RandomStream(DeriveSeed(world_seed, "head-kick"));
  const double dt = world_->dt_s();
  const double rate = spec_->humanoid.camera.rate_hz > 0 ? spec_->humanoid.camera.rate_hz : 30.0;
  steps_per_frame_ = std::max(1, static_cast<int>(std::lround(1.0 / (rate * dt))));
  frame_seconds_ = steps_per_frame_ * dt;
  camera_height_m_ = world_->CameraPose(kMe).translation().z();
  last_seen_s_.fill(-kNeverSeenSeconds);
  if (start.start_lost) {
    pose_filter_.ResetWide();  // kidnapped or carried: the robot does not know where it is
  } else {
    // Soccer play starts from the kick-off knowledge: pose prior around the truth, ball seen.
    Eigen::Vector4d mean(start.ball.x(), start.ball.y(), 0.0, 0.0);
    const Eigen::Vector4d sigma(0.2, 0.2, 0.3, 0.3);
    ball_filter_.Reset(mean, Eigen::Matrix4d(sigma.cwiseAbs2().asDiagonal()));
  }
  Refresh();
}

HeadEpisode::~HeadEpisode() = default;

double HeadEpisode::reward() const {
  return HeadReward(params_.weights, pose_filter_.Variances(), ball_filter_.Variances());
}

HeadEpisode::LookTarget HeadEpisode::Predict(int object) const {
  LookTarget target;
  const double generic_tilt = 0.4 * spec_->humanoid.camera.vertical_fov_rad;
  if (pose_filter_.lost() || (object == kPostCount && !ball_filter_.initialised())) {
    target.known = false;
    target.tilt = generic_tilt;
    return target;
  }
  const perception::PoseEstimate pose = pose_filter_.Estimate();
  const FieldSpec& field = spec_->field;
  const Vec2 at = object < kPostCount ? field.PostPosition(object) : ball_filter_.position();
  const double dx = at.x() - pose.mean.x, dy = at.y() - pose.mean.y;
  const double r2 = std::max(dx * dx + dy * dy, 1e-4), range = std::sqrt(r2);
  // Bearing b = atan2(dy, dx) - phi: Jacobian with respect to the robot pose and the object.
  const Eigen::RowVector3d j_pose(dy / r2, -dx / r2, -1.0);
  double var = j_pose * pose.covariance * j_pose.transpose();
  if (object == kPostCount) {
    const Eigen::RowVector2d j_ball(-dy / r2, dx / r2);
    var += j_ball * ball_filter_.covariance().topLeftCorner<2, 2>() * j_ball.transpose();
  }
  target.bearing_sigma = std::sqrt(std::max(var, 0.0));
  target.pan = std::clamp(AngleDifference(std::atan2(dy, dx), pose.mean.phi),
                          -params_.pan_limit_rad, params_.pan_limit_rad);
  const double object_height =
      object < kPostCount ? 0.5 * field.goal_height_m : field.ball_radius_m;
  target.tilt = std::clamp(std::atan2(camera_height_m_ - object_height, range),
                           -params_.tilt_limit_rad, params_.tilt_limit_rad);
  return target;
}

void HeadEpisode::Frame() {
  const sim::RobotId me = kMe;
  if (phase_ == HeadPhase::kSoccer || params_.opponent_present) {
    // The rest of the robot's behaviour (ground truth, it is not what we measure): walk at the
    // ball and kick it to a random point when close, so the robot's position changes often.
    const Pose2 pose = world_->RobotPose(me);
    const Vec2 ball = world_->BallPosition();
    if (phase_ == HeadPhase::kSoccer) {
      if ((ball - pose.position()).norm() < kKickRange) {
        const FieldSpec& f = spec_->field;
        const Vec2 to(kick_rng_.Uniform(-0.4, 0.4) * f.length_m,
                      kick_rng_.Uniform(-0.4, 0.4) * f.width_m);
        const Vec2 dir =
            (to - ball).norm() > 1e-6 ? Vec2((to - ball).normalized()) : Vec2(1.0, 0.0);
        world_->PlaceBall(ball, kKickSpeed * dir);
      }
      world_->SetWalk(me, WalkToward(spec_->humanoid, pose, world_->BallPosition()));
    }
    if (params_.opponent_present) {
      world_->SetWalk(kOpponent, WalkToward(spec_->robosapien, world_->RobotPose(kOpponent), ball));
    }
  }
  for (int i = 0; i < steps_per_frame_; ++i) world_->Step();
  if (world_->stats().diverged) stats_.diverged = true;
  pose_filter_.Predict(world_->TakeOdometry(me), frame_seconds_);
  ball_filter_.Predict(frame_seconds_);
  last_frame_ = world_->Capture(me);
  seen_last_frame_.fill(false);
  const double now = world_->time_s();
  for (const Detection& d : last_frame_.detections) {
    const int id = static_cast<int>(d.object);
    if (perception::IsPost(d.object)) {
      const perception::SightingResult result = pose_filter_.Update(d);
      // The robot knows which post it saw when the camera tells the side or the filter associated
      // it.
      const int post = d.side_known ? id : result.post;
      if (post >= 0) {
        seen_last_frame_[post] = true;
        last_seen_s_[post] = now;
      }
    } else if (d.object == ObjectId::kBall) {
      ball_filter_.Update(d, pose_filter_.Estimate());
      seen_last_frame_[kPostCount] = true;
      last_seen_s_[kPostCount] = now;
    }
  }
  if (frame_hook_) frame_hook_();
}

bool HeadEpisode::FrameSees(int object) const {
  // Only an identified post ends a scan (side told by the camera or associated by the filter): a
  // lost robot that stopped at any post of the right colour would stare at one post and never
  // gather the landmarks it needs to relocalise.
  return seen_last_frame_[static_cast<std::size_t>(object)];
}

double HeadEpisode::HeadRotationTo(int object) const {
  const LookTarget target = Predict(object);
  if (!target.known) return params_.pan_limit_rad;  // a whole scan's worth of turning
  const sim::HeadState head = world_->head(kMe);
  return std::hypot(target.pan - head.pan_rad, target.tilt - head.tilt_rad);
}

bool HeadEpisode::InView(int object) const { return seen_last_frame_[object]; }

void HeadEpisode::Refresh() {
  const perception::PoseEstimate pose = pose_filter_.Estimate();
  const FieldSpec& field = spec_->field;
  raw_[0] = (pose.mean.position() - field.GoalCentre(0)).norm();
  raw_[1] = (pose.mean.position() - field.GoalCentre(1)).norm();
  raw_[2] = pose_filter_.Uncertainty(params_.weights);
  raw_[3] = (ball_filter_.position() - pose.mean.position()).norm();
  raw_[4] = ball_filter_.Uncertainty(params_.weights);
  const double now = world_->time_s();
  for (int o = 0; o < kHeadActions; ++o) {
    if (InView(o)) {
      raw_[5 + o] = 0.0;  // c = 0: the object is in view, priority 0
      continue;
    }
    const double t = std::min(now - last_seen_s_[o], kNeverSeenSeconds);
    raw_[5 + o] = t / std::max(HeadRotationTo(o), kMinRotationRad);
  }
  encoding_.Apply(raw_, state_);
  allowed_ = ReachableObjects(field, pose.mean, pose_filter_.lost(), ball_filter_.position(),
                              ball_filter_.initialised(), params_.pan_limit_rad);
}

double HeadEpisode::Act(int action) {
  HEADSTART_DEMAND(action >= 0 && action < kHeadActions, "head action out of range");
  HEADSTART_DEMAND(allowed_[static_cast<std::size_t>(action)], "head action not in Lambda(s)");
  ++stats_.chosen[static_cast<std::size_t>(action)];
  const LookTarget target = Predict(action);
  const double half_fov = 0.5 * spec_->humanoid.camera.horizontal_fov_rad;
  const double limit = params_.pan_limit_rad;
  // The region to scan: the whole reachable view when the prediction is useless, +-k sigma around
  // the prediction otherwise, and a fixation when that fits in the camera's view.
  double low = -limit, high = limit;
  const bool full = !target.known || target.bearing_sigma > params_.lost_bearing_sigma_rad;
  if (full) {
    ++stats_.full_scans;
  } else {
    const double half = params_.scan_sigmas * target.bearing_sigma;
    const double sweep = half > 0.5 * half_fov ? half : 0.0;
    low = std::max(-limit, target.pan - sweep);
    high = std::min(limit, target.pan + sweep);
  }
  const double tilt = target.tilt;
  const sim::HeadState head0 = world_->head(kMe);
  // Start at the end nearer to the head, sweep to the other end and back.
  double pan_command = std::abs(head0.pan_rad - low) <= std::abs(head0.pan_rad - high) ? low : high;
  double direction = pan_command == low ? 1.0 : -1.0;
  bool seen = false;

  // Travel: the servos turn at their full speed (the camera is blurred above its threshold).
  world_->SetHeadTarget(kMe, pan_command, tilt);
  const double travel_limit = 2.0;  // s; a +-135 deg turn takes about 1 s at 5 rad/s
  for (double t = 0.0; t < travel_limit && !stats_.diverged; t += frame_seconds_) {
    Frame();
    if (FrameSees(action)) {
      seen = true;
      break;
    }
    const sim::HeadState h = world_->head(kMe);
    if (std::abs(h.pan_rad - pan_command) < 1e-3 && std::abs(h.tilt_rad - tilt) < 1e-3) break;
  }
  // Scan: fixate or sweep until the object is seen or the scan time is over.
  const double step = params_.scan_speed_radps * frame_seconds_;
  for (double t = 0.0; !seen && t < params_.scan_seconds && !stats_.diverged; t += frame_seconds_) {
    if (high > low) {
      pan_command += direction * step;
      if (pan_command >= high) {
        pan_command = high;
        direction = -1.0;
      } else if (pan_command <= low) {
        pan_command = low;
        direction = 1.0;
      }
      world_->SetHeadTarget(kMe, pan_command, tilt);
    }
    Frame();
    seen = FrameSees(action);
  }
  if (seen) ++stats_.seen_target;
  for (double t = 0.0; t < params_.decision_pause_seconds && !stats_.diverged; t += frame_seconds_)
    Frame();
  Refresh();

  // Ground-truth errors after the action, for the episodes table.
  ++decisions_;
  const perception::PoseEstimate pose = pose_filter_.Estimate();
  const Pose2 truth = world_->RobotPose(kMe);
  const double n = static_cast<double>(decisions_);
  stats_.pose_error_m +=
      ((pose.mean.position() - truth.position()).norm() - stats_.pose_error_m) / n;
  stats_.heading_error_rad +=
      (std::abs(AngleDifference(pose.mean.phi, truth.phi)) - stats_.heading_error_rad) / n;
  stats_.ball_error_m +=
      ((ball_filter_.position() - world_->BallPosition()).norm() - stats_.ball_error_m) / n;
  const perception::PoseFilterCounters pc = pose_filter_.counters();
  stats_.filter_resets = pc.lost_resets + pc.ukf.resets + ball_filter_.counters().ukf.resets;
  stats_.handoffs = pc.handoffs;
  stats_.walked_m = world_->stats().robots[kMe].walked_m;
  stats_.sim_seconds = world_->time_s();
  stats_.physics_steps = world_->steps();
  return reward();
}

// ---------------------------------------------------------------------------------------------
// The read-only belief handed to model-based agents.

HeadBelief HeadEpisode::belief() const {
  HeadBelief b;
  b.field = &spec_->field;
  b.pose_filter = &pose_filter_;
  b.ball_filter = &ball_filter_;
  b.camera = &spec_->humanoid.camera;
  b.weights = params_.weights;
  b.pan_limit_rad = params_.pan_limit_rad;
  const double now = world_->time_s();
  const sim::JointModel* pan = spec_->humanoid.FindJoint("head_pan");
  const sim::JointModel* tilt = spec_->humanoid.FindJoint("head_tilt");
  const sim::HeadState head =
      world_->head(kMe);  // the servos' own angles, not ground truth of the world
  for (int o = 0; o < kHeadActions; ++o) {
    const auto i = static_cast<std::size_t>(o);
    b.unseen_s[i] = InView(o) ? 0.0 : std::min(now - last_seen_s_[i], kNeverSeenSeconds);
    b.head_turn_rad[i] = HeadRotationTo(o);
    const LookTarget target = Predict(o);
    // The servos move independently at their URDF speeds; an unknown target needs a scan's turn.
    const double pan_turn =
        target.known ? std::abs(target.pan - head.pan_rad) : params_.pan_limit_rad;
    const double tilt_turn = target.known ? std::abs(target.tilt - head.tilt_rad) : 0.0;
    b.travel_s[i] = std::max(pan_turn / pan->max_speed_radps, tilt_turn / tilt->max_speed_radps);
  }
  return b;
}

}  // namespace headstart::tasks

namespace headstart::tasks {

// ---------------------------------------------------------------------------------------------

HeadEnv::HeadEnv(std::shared_ptr<const sim::WorldSpec> world_spec, const HeadTaskParams& params,
                 const HeadSchedule& schedule)
    : world_spec_(std::move(world_spec)), params_(params), schedule_(schedule) {
  HEADSTART_DEMAND(world_spec_ != nullptr, "the head task needs a world spec");
  ValidateHeadTaskParams(params_);
  env_spec_.action_names = HeadActionNames();
  env_spec_.state_names = HeadStateNames();
  env_spec_.raw_names = HeadStateNames();
}

HeadEnv::~HeadEnv() = default;

void HeadEnv::CheckReset(const EpisodeKey& key) const {
  const HeadSchedule& s = schedule_;
  if (key.episode < 0 || key.episode >= s.total()) {
    throw InputError("episode = " + std::to_string(key.episode) + ": a head job has " +
                     std::to_string(s.total()) + " episodes (" + std::to_string(s.soccer_episodes) +
                     " soccer, " + std::to_string(s.fixed_episodes) + " fixed-start, " +
                     std::to_string(s.test_positions) + " test positions): allowed 0 .. " +
                     std::to_string(s.total() - 1));
  }
}

void HeadEnv::Reset(const EpisodeKey& key) {
  const HeadSchedule& s = schedule_;
  CheckReset(key);  // before anything changes: a refused reset leaves the running episode
  key_ = key;
  const FieldSpec& field = world_spec_->field;
  test_index_ = -1;
  if (key.episode < s.soccer_episodes) {
    start_ = DrawHeadStart(field, HeadPhase::kSoccer, key.run_seed, key.seed_index, key.episode);
    budget_ = s.soccer_decisions;
  } else if (key.episode < s.training_episodes()) {
    start_ = DrawHeadStart(field, HeadPhase::kFixed, key.run_seed, key.seed_index, key.episode);
    start_.start_lost = s.fixed_start_lost;
    budget_ = s.fixed_decisions;
  } else {
    test_index_ = key.episode - s.training_episodes();
    HEADSTART_DEMAND(test_index_ < s.test_positions, "head episode beyond the schedule");
    if (positions_index_ != key.seed_index || positions_seed_ != key.run_seed ||
        positions_.empty()) {
      positions_ = KidnappedPositions(field, key.run_seed, key.seed_index,
                                      static_cast<int>(s.test_positions));
      positions_seed_ = key.run_seed;
      positions_index_ = key.seed_index;
    }
    start_ = positions_[static_cast<std::size_t>(test_index_)];
    budget_ = s.test_decisions;
  }
  // World noise from (run seed, seed index, episode): paired agents of a seed share it.
  episode_ = std::make_unique<HeadEpisode>(
      world_spec_, params_, start_,
      DeriveSeed(key.run_seed, "head-world", static_cast<std::uint64_t>(key.seed_index),
                 static_cast<std::uint64_t>(key.episode)));
  WatchPhysicsSteps(episode_->world_to_watch(), observer_, key, step_snapshot_);
  if (observer_ != nullptr && observer_->WantsFrames()) {
    if (!frame_snapshot_) frame_snapshot_ = std::make_unique<Snapshot>();
    episode_->SetFrameHook([this] {
      Snapshot& snapshot = *frame_snapshot_;
      snapshot.key = key_;
      snapshot.decision = static_cast<std::int64_t>(rewards_.size());
      snapshot.decision_point = false;
      FillSnapshot(snapshot);
      observer_->OnSnapshot(snapshot);
    });
  }
  rewards_.clear();
  allowed_sum_ = 0;
  outcome_ = StepOutcome{};
  outcome_.rewards.assign(1, 0.0);
  Refresh();
}

const Observation& HeadEnv::Observe(int agent) const {
  HEADSTART_DEMAND(agent == 0, "the head task controls one robot");
  return observation_;
}

void HeadEnv::Refresh() {
  observation_.robot = 0;
  observation_.state = episode_->state();
  const auto& raw = episode_->raw_state();
  observation_.raw = Eigen::Map<const VecX>(raw.data(), static_cast<Eigen::Index>(raw.size()));
  observation_.allowed = episode_->allowed();
  outcome_.terminal = episode_->stats().diverged;
  outcome_.diverged = episode_->stats().diverged;
  outcome_.truncated = !outcome_.terminal && static_cast<std::int64_t>(rewards_.size()) >= budget_;
}

const StepOutcome& HeadEnv::Step(std::span<const Action> actions) {
  HEADSTART_DEMAND(actions.size() == 1, "the head task takes one action");
  HEADSTART_DEMAND(!done(), "head task: the episode is over");
  allowed_sum_ += learn::CountAllowed(episode_->allowed());
  const double reward = episode_->Act(actions[0].index);
  rewards_.push_back(reward);
  outcome_.rewards[0] = reward;
  Refresh();
  return outcome_;
}

void HeadEnv::FillSnapshot(Snapshot& snapshot) const {
  FillWorldSnapshot(episode_->world(), snapshot);
  RobotSnapshot& robot = snapshot.robots[0];
  robot.detections = episode_->last_frame().detections;
  robot.occluded = episode_->last_frame().occluded;
  FillPoseBelief(episode_->pose_filter(), robot);
  FillBallBelief(episode_->ball_filter(), robot);
  if (start_.start_lost) {  // moved to its start without being told: the pose filter reset wide
    robot.kidnaps = 1;
    robot.kidnap = test_index_ >= 0 ? "kidnapped to test position " + std::to_string(test_index_)
                                    : "carried to a fixed-position start";
  }
}

EpisodeRecord HeadEnv::Finish(const Columns& agent_columns) {
  EpisodeRecord record;
  record.episode = key_.episode;
  record.phase = test_index_ < 0 ? "train" : "test";
  for (const double reward : rewards_) {
    record.return_value += reward;
    record.final_reward = reward;
    ++record.decisions;
  }
  const HeadEpisodeStats& st = episode_->stats();
  const HeadEpisodeStart& start = start_;
  record.mean_reward =
      record.decisions ? record.return_value / static_cast<double>(record.decisions) : 0.0;
  record.sim_seconds = st.sim_seconds;
  record.Measure("soccer_play_count", start.phase == HeadPhase::kSoccer ? 1.0 : 0.0);
  record.Measure("start_x_m", start.robot.x);
  record.Measure("start_y_m", start.robot.y);
  record.Measure("start_phi_rad", start.robot.phi);
  record.Measure("ball_start_x_m", start.ball.x());
  record.Measure("ball_start_y_m", start.ball.y());
  record.Measure("pose_error_m", st.pose_error_m);
  record.Measure("heading_error_rad", st.heading_error_rad);
  record.Measure("ball_error_m", st.ball_error_m);
  record.Measure("filter_resets_count", st.filter_resets);
  record.Measure("relocalisations_count", st.handoffs);
  for (int a = 0; a < kHeadActions; ++a) {
    record.Measure("chose_" + HeadActionNames()[static_cast<std::size_t>(a)] + "_count",
                   st.chosen[static_cast<std::size_t>(a)]);
  }
  record.Measure("seen_target_count", st.seen_target);
  record.Measure("full_scans_count", st.full_scans);
  record.Measure("mean_allowed_count",
                 record.decisions ? allowed_sum_ / static_cast<double>(record.decisions) : 0.0);
  for (const auto& [name, value] : agent_columns) record.Measure(name, value);
  record.Measure("walked_m", st.walked_m);
  record.Measure("physics_steps_count", static_cast<double>(st.physics_steps));
  record.Measure("diverged_count", st.diverged ? 1.0 : 0.0);
  // Where the ball ended (soccer play kicks it), after every earlier column so none of them moves.
  const Vec2 ball = episode_->world().BallPosition();
  record.Measure("ball_final_x_m", ball.x());
  record.Measure("ball_final_y_m", ball.y());
  return record;
}

}  // namespace headstart::tasks
