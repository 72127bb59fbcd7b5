#include "tasks/scripted_play.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "core/error.hpp"
#include "core/random.hpp"
#include "perception/ball_filter.hpp"
#include "perception/grid_localiser.hpp"
#include "perception/pose_filter.hpp"
#include "tasks/filter_tuning.hpp"
#include "tasks/snapshot.hpp"
#include "tasks/snapshot_fill.hpp"

namespace headstart::tasks {

ScriptedBehaviour ParseScriptedBehaviour(const std::string& name) {
  if (name == "chase") return ScriptedBehaviour::kChase;
  if (name == "wander") return ScriptedBehaviour::kWander;
  throw InputError("scripted behaviour '" + name + "' is unknown: allowed chase, wander");
}

const std::vector<std::string>& ScriptedBehaviourNames() {
  static const std::vector<std::string> names = {"chase", "wander"};
  return names;
}

std::string ScriptedBehaviourName(ScriptedBehaviour behaviour) {
  return behaviour == ScriptedBehaviour::kChase ? "chase" : "wander";
}

Vec2 DrawFieldPoint(const FieldSpec& field, RandomStream& rng, double margin_m) {
  return {rng.Uniform(-0.5 * field.length_m + margin_m, 0.5 * field.length_m - margin_m),
          rng.Uniform(-0.5 * field.width_m + margin_m, 0.5 * field.width_m - margin_m)};
}

sim::WorldStart DrawWorldStart(const FieldSpec& field, std::uint64_t run_seed,
                               std::int64_t seed_index, std::int64_t episode) {
  RandomStream rng(DeriveSeed(run_seed, "episode-start", static_cast<std::uint64_t>(seed_index),
                              static_cast<std::uint64_t>(episode)));
  sim::WorldStart start;
  // Rejection keeps bodies apart at the start; 0.6 m clears a robot's footprint plus the ball.
  constexpr double kMinSeparation = 0.6;
  for (int attempt = 0; attempt < 1000; ++attempt) {
    const Vec2 humanoid = DrawFieldPoint(field, rng, 0.4);
    const Vec2 robosapien = DrawFieldPoint(field, rng, 0.4);
    const Vec2 ball = DrawFieldPoint(field, rng, 0.3);
    const double humanoid_phi = rng.Uniform(-kPi, kPi);
    const double robosapien_phi = rng.Uniform(-kPi, kPi);
    start.robots = {
        {sim::RobotKind::kHumanoid, {humanoid.x(), humanoid.y(), humanoid_phi}, 0},
        {sim::RobotKind::kRoboSapien, {robosapien.x(), robosapien.y(), robosapien_phi}, 1}};
    start.ball_position = ball;
    if ((humanoid - robosapien).norm() > kMinSeparation &&
        (humanoid - ball).norm() > kMinSeparation && (robosapien - ball).norm() > kMinSeparation) {
      return start;
    }
  }
  HEADSTART_DEMAND(false, "no separated start found; the field is too small");
}

sim::WalkCommand WalkToward(const sim::RobotModel& robot, const Pose2& pose, const Vec2& target) {
  const RangeBearing rb = ToRangeBearing(pose, target);
  sim::WalkCommand command;
  // Turn on the spot until roughly facing the target, then walk: both robots can do this.
  if (std::abs(rb.bearing) > 0.35) {
    command.turn_radps = std::copysign(robot.locomotion.turn_rate_radps, rb.bearing);
  } else if (rb.range > 0.15) {
    command.forward_mps =
        rb.range > 0.8 ? robot.locomotion.fast_speed_mps : robot.locomotion.slow_speed_mps;
  }
  return command;
}

namespace {

// Running means of one episode's localisation figures, per robot.
struct LocalisationTally {
  double frames = 0, reward = 0, final_reward = 0, pose_uncertainty = 0, ball_uncertainty = 0;
  double pose_error = 0, heading_error = 0, ball_error = 0, ball_frames = 0, detections = 0;
  double grid_error = 0, grid_entropy = 0, grid_frames = 0;
};

double Mean(double sum, double count) { return count > 0 ? sum / count : std::nan(""); }

}  // namespace

// One robot's beliefs: a humanoid keeps a pose filter and a ball filter, a RoboSapien the grid
// localiser of the imitative paper's robot.
struct ScriptedPlayEnv::Robot {
  sim::RobotId id = 0;
  std::string label;
  std::optional<perception::PoseFilter> pose_filter;
  std::optional<perception::BallFilter> ball_filter;
  std::optional<perception::GridLocaliser> grid;
  CameraFrame frame;  // the last camera frame
  double reward = 0.0;
  LocalisationTally tally;
};

ScriptedPlayEnv::ScriptedPlayEnv(std::shared_ptr<const sim::WorldSpec> world_spec,
                                 const ScriptedPlaySpec& spec)
    : world_spec_(std::move(world_spec)), spec_(spec) {
  HEADSTART_DEMAND(world_spec_ != nullptr, "scripted play needs a world spec");
  env_spec_.action_value_names = {"target_x_m", "target_y_m"};
  env_spec_.raw_names = {"x_m", "y_m", "phi_rad", "ball_x_m", "ball_y_m"};  // ground truth
}

ScriptedPlayEnv::~ScriptedPlayEnv() = default;

void ScriptedPlayEnv::Reset(const EpisodeKey& key) {
  key_ = key;
  const FieldSpec& field = world_spec_->field;
  const sim::WorldStart start = DrawWorldStart(field, key.run_seed, key.seed_index, key.episode);
  world_ = std::make_unique<sim::World>(
      world_spec_, start,
      DeriveSeed(key.run_seed, "world", static_cast<std::uint64_t>(key.seed_index),
                 static_cast<std::uint64_t>(key.episode)));
  WatchPhysicsSteps(*world_, observer_, key, step_snapshot_);
  const std::vector<sim::RobotPlacement> placements = sim::WorldRobots(*world_spec_, start);
  robots_.clear();
  robots_.resize(placements.size());
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    Robot& r = robots_[i];
    r.id = static_cast<sim::RobotId>(i);
    r.label = world_->label(r.id);
    // Robots start where the referee put them, so their filters start at the true pose.
    const Pose2& pose = placements[i].pose;
    if (placements[i].kind == sim::RobotKind::kHumanoid) {
      r.pose_filter.emplace(field, PoseFilterParamsFor(world_spec_->humanoid), pose);
      r.ball_filter.emplace(BallFilterParamsFor(*world_spec_));
    } else {
      r.grid.emplace(field);
      r.grid->Reset(pose, 0.2, 0.2);
    }
  }
  // The first humanoid's localisation is the episode's reward (columns without a robot label).
  main_ = world_->Find(sim::RobotKind::kHumanoid);
  HEADSTART_DEMAND(main_ != sim::kNoRobot, "scripted play needs a humanoid");
  observations_.resize(robots_.size());
  outcome_ = StepOutcome{};
  outcome_.rewards.assign(robots_.size(), 0.0);
  decisions_ = 0;
  next_decision_s_ = 0.0;
  frames_wanted_ = observer_ != nullptr && observer_->WantsFrames();
  if (frames_wanted_ && !frame_snapshot_) frame_snapshot_ = std::make_unique<Snapshot>();
  Refresh();
}

const Observation& ScriptedPlayEnv::Observe(int agent) const {
  HEADSTART_DEMAND(agent >= 0 && agent < controlled(),
                   "scripted play: no agent " + std::to_string(agent));
  return observations_[static_cast<std::size_t>(agent)];
}

const sim::World& ScriptedPlayEnv::world() const {
  HEADSTART_DEMAND(world_ != nullptr, "scripted play: Reset first");
  return *world_;
}

void ScriptedPlayEnv::Refresh() {
  const Vec2 ball = world_->BallPosition();
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    Observation& o = observations_[i];
    o.robot = robots_[i].id;
    const Pose2 pose = world_->RobotPose(o.robot);
    o.raw.resize(5);
    o.raw << pose.x, pose.y, pose.phi, ball.x(), ball.y();
  }
  const sim::WorldStats& stats = world_->stats();
  outcome_.terminal = stats.diverged;
  outcome_.diverged = stats.diverged;
  outcome_.truncated = !outcome_.terminal && !(world_->time_s() < spec_.episode_seconds);
}

const StepOutcome& ScriptedPlayEnv::Step(std::span<const Action> actions) {
  HEADSTART_DEMAND(actions.size() == robots_.size(), "scripted play: one action per robot");
  HEADSTART_DEMAND(!done(), "scripted play: the episode is over");
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    const sim::RobotId id = robots_[i].id;
    const Vec2 target(actions[i].values[0], actions[i].values[1]);
    world_->SetWalk(id, WalkToward(world_->model(id), world_->RobotPose(id), target));
  }
  // A humanoid's head follows where its filter believes the ball is (the true ball until the
  // first sighting): pan to the bearing, tilt down to the distance.
  for (Robot& r : robots_) {
    if (!r.pose_filter) continue;
    const Pose2 believed = r.pose_filter->pose();
    const Vec2 ball_guess =
        r.ball_filter->initialised() ? r.ball_filter->position() : world_->BallPosition();
    const RangeBearing ball = ToRangeBearing(believed, ball_guess);
    // Positive tilt pitches the head down (kidsize.urdf); the camera is about 0.4 m up.
    world_->SetHeadTarget(r.id, ball.bearing, std::atan2(0.4, std::max(ball.range, 0.1)));
  }
  next_decision_s_ += 1.0 / spec_.decision_hz;
  ++decisions_;
  do {
    Frame();
  } while (world_->time_s() < spec_.episode_seconds && !world_->stats().diverged &&
           world_->time_s() < next_decision_s_);
  for (std::size_t i = 0; i < robots_.size(); ++i) outcome_.rewards[i] = robots_[i].reward;
  Refresh();
  return outcome_;
}

void ScriptedPlayEnv::Frame() {
  const double camera_period = 1.0 / world_spec_->humanoid.camera.rate_hz;
  sim::World& world = *world_;
  world.Advance(camera_period);
  for (Robot& r : robots_) {
    LocalisationTally& tally = r.tally;
    const Pose2 truth = world.RobotPose(r.id);
    if (r.pose_filter) {
      // Odometry, then the frame, into the UKFs.
      perception::PoseFilter& pose_filter = *r.pose_filter;
      perception::BallFilter& ball_filter = *r.ball_filter;
      pose_filter.Predict(world.TakeOdometry(r.id), camera_period);
      ball_filter.Predict(camera_period);
      r.frame = world.Capture(r.id);
      pose_filter.Update(r.frame);
      ball_filter.Update(r.frame, pose_filter.Estimate());
      tally.detections += static_cast<double>(r.frame.detections.size());
      const perception::PoseVariances pose_var = pose_filter.Variances();
      const perception::BallVariances ball_var = ball_filter.Variances();
      const double reward = perception::LocalisationReward(spec_.weights, pose_var, ball_var);
      const Pose2 believed = pose_filter.pose();
      r.reward = reward;
      tally.frames += 1;
      tally.reward += reward;
      tally.final_reward = reward;
      tally.pose_uncertainty += perception::RobotUncertainty(spec_.weights, pose_var);
      tally.ball_uncertainty += perception::BallUncertainty(spec_.weights, ball_var);
      tally.pose_error += (truth.position() - believed.position()).norm();
      tally.heading_error += std::abs(AngleDifference(truth.phi, believed.phi));
      if (ball_filter.initialised()) {
        tally.ball_error += (world.BallPosition() - ball_filter.position()).norm();
        tally.ball_frames += 1;
      }
    } else {
      r.grid->Predict(world.TakeOdometry(r.id));
      r.frame = world.Capture(r.id);
      r.grid->Update(r.frame);
      tally.grid_error += (truth.position() - r.grid->Estimate().mean.position()).norm();
      tally.grid_entropy += r.grid->Entropy();
      tally.grid_frames += 1;
    }
  }
  if (frames_wanted_) {
    Snapshot& snapshot = *frame_snapshot_;
    snapshot.key = key_;
    snapshot.decision = decisions_;
    snapshot.decision_point = false;
    FillSnapshot(snapshot);
    observer_->OnSnapshot(snapshot);
  }
}

void ScriptedPlayEnv::FillSnapshot(Snapshot& snapshot) const {
  FillWorldSnapshot(*world_, snapshot);
  for (const Robot& r : robots_) {
    RobotSnapshot& out = snapshot.robots[static_cast<std::size_t>(r.id)];
    out.detections = r.frame.detections;
    out.occluded = r.frame.occluded;
    if (r.pose_filter) FillPoseBelief(*r.pose_filter, out);
    if (r.ball_filter) FillBallBelief(*r.ball_filter, out);
    if (r.grid) FillGridBelief(*r.grid, out);
  }
}

EpisodeRecord ScriptedPlayEnv::Finish(const Columns& agent_columns) {
  const sim::World& world = *world_;
  const sim::WorldStats& stats = world.stats();
  const Robot& h = robots_[static_cast<std::size_t>(main_)];
  const LocalisationTally& tally = h.tally;
  EpisodeRecord record;
  record.episode = key_.episode;
  record.phase = "play";
  record.decisions = decisions_;
  record.sim_seconds = world.time_s();
  record.goals = stats.goals_a + stats.goals_b;
  record.return_value = tally.reward;
  record.mean_reward = Mean(tally.reward, tally.frames);
  record.final_reward = tally.final_reward;
  const perception::PoseFilterCounters pose_counters = h.pose_filter->counters();
  const perception::BallFilterCounters ball_counters = h.ball_filter->counters();
  // The first robot of each kind keeps its columns; every further robot adds its own at the end.
  const sim::RobotId sapien = world.Find(sim::RobotKind::kRoboSapien);
  const auto walked = [&](sim::RobotId id) {
    return stats.robots[static_cast<std::size_t>(id)].walked_m;
  };
  record.Measure(h.label + "_walked_m", walked(main_));
  if (sapien != sim::kNoRobot) record.Measure(world.label(sapien) + "_walked_m", walked(sapien));
  record.Measure("ball_travel_m", stats.ball_travel_m);
  record.Measure("localisation_reward", record.mean_reward);
  record.Measure("pose_uncertainty", Mean(tally.pose_uncertainty, tally.frames));
  record.Measure("ball_uncertainty", Mean(tally.ball_uncertainty, tally.frames));
  record.Measure("pose_error_m", Mean(tally.pose_error, tally.frames));
  record.Measure("heading_error_rad", Mean(tally.heading_error, tally.frames));
  record.Measure("ball_error_m", Mean(tally.ball_error, tally.ball_frames));
  record.Measure("detections_per_frame", Mean(tally.detections, tally.frames));
  record.Measure("filter_resets_count",
                 pose_counters.ukf.resets + pose_counters.lost_resets + ball_counters.ukf.resets);
  if (sapien != sim::kNoRobot) {
    const LocalisationTally& g = robots_[static_cast<std::size_t>(sapien)].tally;
    record.Measure(world.label(sapien) + "_grid_error_m", Mean(g.grid_error, g.grid_frames));
    record.Measure(world.label(sapien) + "_grid_entropy_nats", Mean(g.grid_entropy, g.grid_frames));
  }
  record.Measure("tip_overs_count", stats.tip_overs);
  record.Measure("diverged_count", stats.diverged ? 1.0 : 0.0);
  record.Measure("ball_out_count", stats.ball_out ? 1.0 : 0.0);
  for (const Robot& r : robots_) {
    if (r.id == main_ || r.id == sapien) continue;
    const LocalisationTally& t = r.tally;
    record.Measure(r.label + "_walked_m", walked(r.id));
    if (r.pose_filter) {
      record.Measure(r.label + "_pose_error_m", Mean(t.pose_error, t.frames));
      record.Measure(r.label + "_ball_error_m", Mean(t.ball_error, t.ball_frames));
    } else {
      record.Measure(r.label + "_grid_error_m", Mean(t.grid_error, t.grid_frames));
      record.Measure(r.label + "_grid_entropy_nats", Mean(t.grid_entropy, t.grid_frames));
    }
  }
  for (const auto& [name, value] : agent_columns) record.Measure(name, value);
  return record;
}

}  // namespace headstart::tasks
