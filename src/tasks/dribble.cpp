#include "tasks/dribble.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "core/error.hpp"
#include "learn/encoding_text.hpp"
#include "tasks/dribble_perception.hpp"
#include "tasks/dribble_skills.hpp"
#include "tasks/snapshot.hpp"
#include "tasks/snapshot_fill.hpp"

namespace headstart::tasks {

DribbleStateSource ParseDribbleStateSource(const std::string& name) {
  if (name == "vision") return DribbleStateSource::kVision;
  if (name == "localisation") return DribbleStateSource::kLocalisation;
  throw InputError("dribble.state_source = '" + name + "': allowed vision, localisation");
}

DribbleActionSet ParseDribbleActionSet(const std::string& name) {
  if (name == "primitive") return DribbleActionSet::kPrimitive;
  if (name == "macro") return DribbleActionSet::kMacro;
  throw InputError("dribble.actions = '" + name + "': allowed primitive, macro");
}

DribbleStarts ParseDribbleStarts(const std::string& name) {
  if (name == "easy") return DribbleStarts::kEasy;
  if (name == "attacking_half") return DribbleStarts::kAttackingHalf;
  if (name == "field") return DribbleStarts::kField;
  if (name == "field_facing_away") return DribbleStarts::kFieldFacingAway;
  throw InputError("dribble.starts = '" + name +
                   "': allowed easy, attacking_half, field, field_facing_away");
}

sim::RobotKind ParseDribbleRobot(const std::string& name) {
  if (name == "robosapien") return sim::RobotKind::kRoboSapien;
  if (name == "humanoid") return sim::RobotKind::kHumanoid;
  throw InputError("dribble.robot = '" + name + "': allowed robosapien, humanoid");
}

Vec2 DribbleObservation::ball() const {
  return {ball_range_m * std::cos(ball_bearing_rad), ball_range_m * std::sin(ball_bearing_rad)};
}
Vec2 DribbleObservation::goal() const {
  return {goal_range_m * std::cos(goal_bearing_rad), goal_range_m * std::sin(goal_bearing_rad)};
}

namespace {

learn::BinEncoder Bins(const std::vector<double>& edges, const std::string& key) {
  learn::BinEncoder encoder{edges, true};
  try {
    encoder.Validate();
  } catch (const InputError& e) {
    throw InputError(key + ": " + e.what() + " (give at least two ascending edges)");
  }
  return encoder;
}

}  // namespace

std::vector<learn::BinEncoder> DribbleBinEncoders(const DribbleSpec& spec) {
  std::vector<learn::BinEncoder> dims = {
      Bins(spec.ball_bearing_edges_rad, "dribble.ball_bearing_edges"),
      Bins(spec.ball_distance_edges_m, "dribble.ball_distance_edges"),
      Bins(spec.goal_bearing_edges_rad, "dribble.goal_bearing_edges")};
  if (!spec.goal_distance_edges_m.empty()) {
    dims.push_back(Bins(spec.goal_distance_edges_m, "dribble.goal_distance_edges"));
  }
  return dims;
}

DribbleEncoding::DribbleEncoding(const DribbleSpec& spec)
    : encoding_(DribbleBinEncoders(spec)), goal_distance_(!spec.goal_distance_edges_m.empty()) {
  names_ = {"ball_bearing", "ball_distance", "goal_bearing"};
  if (goal_distance_) names_.push_back("goal_distance");
}

std::vector<double> DribbleEncoding::Raw(const DribbleObservation& o) const {
  std::vector<double> raw = {o.ball_bearing_rad, o.ball_range_m, o.goal_bearing_rad};
  if (goal_distance_) raw.push_back(o.goal_range_m);
  return raw;
}

int DribbleEncoding::Encode(const DribbleObservation& observation) const {
  const std::vector<double> raw = Raw(observation);
  return encoding_.Encode(raw);
}

DribbleObservation DribbleEncoding::Representative(int state) const {
  const std::vector<double> r = encoding_.Representatives(state);
  DribbleObservation o;
  o.ball_bearing_rad = r[0];
  o.ball_range_m = r[1];
  o.goal_bearing_rad = r[2];
  if (goal_distance_)
    o.goal_range_m = r[3];
  else if (!std::isnan(r[2]))
    o.goal_range_m = 1.0;  // not in the state: any known distance
  return o;
}

std::string DribbleEncoding::Text() const { return learn::EncodingText(encoding_, names_); }

std::string PrimitiveName(Primitive p) {
  switch (p) {
    case Primitive::kWalkSlow:
      return "walk_slow";
    case Primitive::kWalkFast:
      return "walk_fast";
    case Primitive::kTurnLeft:
      return "turn_left";
    case Primitive::kTurnRight:
      return "turn_right";
    case Primitive::kStop:
      return "stop";
    case Primitive::kSideLeft:
      return "side_left";
    case Primitive::kSideRight:
      return "side_right";
  }
  return "?";
}

std::string MacroName(Macro m) {
  switch (m) {
    case Macro::kBehindBall:
      return "behind_ball";
    case Macro::kToGoal:
      return "to_goal";
    case Macro::kTurnLeft:
      return "turn_left";
    case Macro::kTurnRight:
      return "turn_right";
  }
  return "?";
}

namespace {

int PrimitiveCount(const DribbleSpec& spec) {
  return spec.robot == sim::RobotKind::kHumanoid && spec.humanoid_side_steps ? 7 : 5;
}

}  // namespace

std::vector<std::string> DribbleActionNames(const DribbleSpec& spec) {
  std::vector<std::string> names;
  if (spec.action_set == DribbleActionSet::kMacro) {
    for (int m = 0; m < 4; ++m) names.push_back(MacroName(static_cast<Macro>(m)));
  } else {
    for (int p = 0; p < PrimitiveCount(spec); ++p)
      names.push_back(PrimitiveName(static_cast<Primitive>(p)));
  }
  return names;
}

void ValidateDribbleSpec(const DribbleSpec& spec) {
  const auto positive = [](double value, const char* key) {
    if (!(value > 0.0) || !std::isfinite(value)) {
      throw InputError(std::string(key) + " = " + std::to_string(value) +
                       ": must be positive and finite");
    }
  };
  positive(spec.decision_hz, "dribble.decision_hz");
  positive(spec.macro_hz, "dribble.macro_hz");
  positive(spec.episode_seconds, "dribble.episode_seconds");
  positive(spec.memory_s, "dribble.memory");
  if (!(spec.gamma >= 0.0 && spec.gamma <= 1.0)) {
    throw InputError("dribble.gamma = " + std::to_string(spec.gamma) + ": must be in [0, 1]");
  }
  if (spec.humanoid_side_steps && spec.robot != sim::RobotKind::kHumanoid) {
    throw InputError(
        "dribble.humanoid_side_steps = true needs dribble.robot = humanoid (the RoboSapien cannot "
        "side-step)");
  }
  DribbleEncoding check(spec);  // throws for bad edges, naming the key
  (void)check;
}

namespace {

bool Inside(const FieldSpec& field, const Vec2& p, double margin) {
  return std::abs(p.x()) <= 0.5 * field.length_m - margin &&
         std::abs(p.y()) <= 0.5 * field.width_m - margin;
}

}  // namespace

sim::WorldStart DrawDribbleStart(const FieldSpec& field, const DribbleSpec& spec,
                                 std::uint64_t run_seed, std::int64_t seed_index,
                                 std::int64_t episode, std::string_view purpose) {
  RandomStream rng(DeriveSeed(run_seed, purpose, static_cast<std::uint64_t>(seed_index),
                              static_cast<std::uint64_t>(episode)));
  sim::WorldStart start;
  const double half_l = 0.5 * field.length_m, half_w = 0.5 * field.width_m;
  const Vec2 goal = field.GoalCentre(1);
  for (int attempt = 0; attempt < 1000; ++attempt) {
    Vec2 ball;
    Pose2 robot;
    if (spec.starts == DribbleStarts::kEasy) {
      // Ball 0.6-1.2 m in front of goal B, robot right behind it facing the goal.
      ball = {rng.Uniform(half_l - 1.2, half_l - 0.6), rng.Uniform(-0.3, 0.3) * field.goal_width_m};
      const Vec2 away = (ball - goal).normalized();
      const Vec2 at = ball + rng.Uniform(0.25, 0.35) * away;
      robot = {at.x(), at.y(), std::atan2(-away.y(), -away.x()) + rng.Uniform(-0.15, 0.15)};
    } else {
      const bool half = spec.starts == DribbleStarts::kAttackingHalf;
      ball = {half ? rng.Uniform(0.3, half_l - 0.6) : rng.Uniform(-half_l + 0.5, half_l - 0.6),
              rng.Uniform(-half_w + 0.5, half_w - 0.5)};
      const double distance = half ? rng.Uniform(0.5, 1.2) : rng.Uniform(0.5, 2.0);
      const double direction = rng.Uniform(-kPi, kPi);
      const Vec2 at = ball + distance * Vec2(std::cos(direction), std::sin(direction));
      robot = {at.x(), at.y(), rng.Uniform(-kPi, kPi)};
      if (spec.starts == DribbleStarts::kFieldFacingAway) {
        // Heading drawn so that goal B's bearing is beyond +-kFacingAwayMinBearingRad.
        const Vec2 to_goal = goal - at;
        const double away = kPi - kFacingAwayMinBearingRad;
        robot.phi =
            WrapAngle(std::atan2(to_goal.y(), to_goal.x()) + kPi + rng.Uniform(-away, away));
      }
    }
    if (!Inside(field, robot.position(), 0.3) || !Inside(field, ball, 0.3)) continue;
    start.ball_position = ball;
    start.robots = {{spec.robot, robot, 0}};
    return start;
  }
  HEADSTART_DEMAND(false, "no dribble start found; the field is too small");
}

sim::WalkCommand PrimitiveCommand(const sim::RobotModel& robot, Primitive p) {
  const sim::LocomotionModel& m = robot.locomotion;
  sim::WalkCommand c;
  const bool humanoid = robot.kind == sim::RobotKind::kHumanoid;
  switch (p) {
    // The humanoid has one forward limit: "slow" is half of it.
    case Primitive::kWalkSlow:
      c.forward_mps = humanoid ? 0.5 * m.fast_speed_mps : m.slow_speed_mps;
      break;
    case Primitive::kWalkFast:
      c.forward_mps = m.fast_speed_mps;
      break;
    case Primitive::kTurnLeft:
      c.turn_radps = m.turn_rate_radps;
      break;
    case Primitive::kTurnRight:
      c.turn_radps = -m.turn_rate_radps;
      break;
    case Primitive::kStop:
      break;
    case Primitive::kSideLeft:
      c.left_mps = m.max_left_mps;
      break;
    case Primitive::kSideRight:
      c.left_mps = -m.max_left_mps;
      break;
  }
  return c;
}

Primitive MacroStep(Macro macro, const DribbleObservation& o) {
  switch (macro) {
    case Macro::kBehindBall:
      return BehindBallStep(o);
    case Macro::kToGoal:
      return ToGoalStep(o);
    case Macro::kTurnLeft:
      return Primitive::kTurnLeft;
    case Macro::kTurnRight:
      return Primitive::kTurnRight;
  }
  return Primitive::kStop;
}

std::int64_t PhysicsStepsPer(double hz, double physics_hz) {
  return std::max<std::int64_t>(1, std::llround(physics_hz / hz));
}

namespace {

// A rate as the messages write it: 12 significant digits, enough to be typed back within the
// 1e-9 tolerance of a whole number of steps.
std::string HzText(double hz) {
  std::ostringstream text;
  text.precision(12);
  text << hz << " Hz";
  return text.str();
}

std::string StepsText(std::int64_t steps) {
  return std::to_string(steps) + (steps == 1 ? " step" : " steps");
}

// An allowed rate of `steps` physics steps a period, as "12 Hz (20 steps)".
std::string AllowedRateText(double physics_hz, std::int64_t steps) {
  return HzText(physics_hz / static_cast<double>(steps)) + " (" + StepsText(steps) + ")";
}

// ", the nearest A and B" (or nothing) after a rate message.
std::string NearestText(const std::vector<std::string>& nearest) {
  std::string text;
  for (std::size_t i = 0; i < nearest.size(); ++i)
    text += (i == 0 ? ", the nearest " : " and ") + nearest[i];
  return text;
}

}  // namespace

std::string StepRateProblem(double hz, double physics_hz, const std::string& rate,
                            const std::string& physics, double min_hz, double max_hz) {
  const double steps = physics_hz / hz;
  const double whole = std::round(steps);
  if (whole >= 1.0 && std::abs(steps - whole) <= 1e-9 * steps) return "";
  const double runs_at = physics_hz / static_cast<double>(PhysicsStepsPer(hz, physics_hz));
  std::ostringstream text;
  text.precision(6);
  if (steps < 1.0) {
    text << rate << " exceeds " << physics << " (a period is at least one physics step";
  } else {
    text << rate << " is not a whole number of physics steps at " << physics << " (" << steps
         << " steps per period";
  }
  text << "; it would run at " << HzText(runs_at)
       << "): allowed physics.hz / n for a whole number n >= 1 of physics steps per period";
  std::vector<std::string> nearest;
  for (const double n : {std::floor(steps), std::ceil(steps)}) {
    const double allowed = physics_hz / n;
    if (n < 1.0 || allowed < min_hz || allowed > max_hz) continue;
    nearest.push_back(AllowedRateText(physics_hz, static_cast<std::int64_t>(n)));
  }
  text << NearestText(nearest);
  return text.str();
}

std::string MacroRateProblem(std::int64_t decision_steps, std::int64_t macro_steps,
                             double physics_hz, const std::string& macro,
                             const std::string& decision, const std::string& physics, double min_hz,
                             double max_hz) {
  if (decision_steps % macro_steps == 0) return "";
  std::ostringstream text;
  text << macro << " does not divide the decisions of " << decision << " at " << physics << " ("
       << StepsText(decision_steps) << " a decision, " << StepsText(macro_steps)
       << " a controller update";
  if (macro_steps > decision_steps) {
    text << ": it would update once a decision, at " << HzText(physics_hz / decision_steps);
  } else {
    text << ": a decision's last update would be " << StepsText(decision_steps % macro_steps);
  }
  text << "): allowed physics.hz / n for a whole number n of physics steps dividing a decision";
  // The divisors of a decision nearest the rate asked for: the first more steps (a slower
  // rate, named first) and the first as many or fewer.
  const auto allowed = [&](std::int64_t n) {
    const double hz = physics_hz / static_cast<double>(n);
    return decision_steps % n == 0 && hz >= min_hz && hz <= max_hz;
  };
  std::vector<std::string> nearest;
  for (std::int64_t n = macro_steps + 1; n <= decision_steps; ++n) {
    if (!allowed(n)) continue;
    nearest.push_back(AllowedRateText(physics_hz, n));
    break;
  }
  for (std::int64_t n = std::min(macro_steps, decision_steps); n >= 1; --n) {
    if (!allowed(n)) continue;
    nearest.push_back(AllowedRateText(physics_hz, n));
    break;
  }
  text << NearestText(nearest);
  return text.str();
}

void ValidateDribbleRates(const DribbleSpec& spec, double physics_hz) {
  std::ostringstream physics;
  physics << "physics.hz = " << physics_hz;
  const auto check = [&](double hz, const char* key) {
    std::ostringstream rate;
    rate << key << " = " << hz;
    const std::string problem = StepRateProblem(hz, physics_hz, rate.str(), physics.str());
    if (!problem.empty()) throw InputError(problem);
  };
  check(spec.decision_hz, "dribble.decision_hz");
  if (spec.action_set != DribbleActionSet::kMacro) return;
  check(spec.macro_hz, "dribble.macro_hz");
  std::ostringstream macro, decision;
  macro << "dribble.macro_hz = " << spec.macro_hz;
  decision << "dribble.decision_hz = " << spec.decision_hz;
  const std::string problem = MacroRateProblem(
      PhysicsStepsPer(spec.decision_hz, physics_hz), PhysicsStepsPer(spec.macro_hz, physics_hz),
      physics_hz, macro.str(), decision.str(), physics.str());
  if (!problem.empty()) throw InputError(problem);
}

VecX DribbleRaw(const DribbleObservation& o) {
  VecX raw(4);
  raw << o.ball_range_m, o.ball_bearing_rad, o.goal_range_m, o.goal_bearing_rad;
  return raw;
}

DribbleObservation DribbleObservationFromRaw(const VecX& raw) {
  HEADSTART_DEMAND(raw.size() >= 4, "a dribble observation has 4 raw values");
  DribbleObservation o;
  o.ball_range_m = raw[0];
  o.ball_bearing_rad = raw[1];
  o.goal_range_m = raw[2];
  o.goal_bearing_rad = raw[3];
  return o;
}

namespace {
constexpr sim::RobotId kDribbler = 0;  // the spec's extra robots (robots.extra) follow it
}  // namespace

int DribbleTestPass(const DribbleProtocol& protocol, std::int64_t episode) {
  if (episode < protocol.training_episodes) return -1;
  if (protocol.test_episodes <= 0) return 0;
  const std::int64_t pass = (episode - protocol.training_episodes) / protocol.test_episodes;
  // A farm job never asks past its last pass; an open-ended env (Python) stays in it, its starts
  // cycling.
  return static_cast<int>(
      std::min<std::int64_t>(pass, static_cast<std::int64_t>(protocol.test_phases.size()) - 1));
}

DribbleEnv::DribbleEnv(std::shared_ptr<const sim::WorldSpec> world_spec, const DribbleSpec& spec,
                       DribbleProtocol protocol)
    : world_spec_(std::move(world_spec)),
      spec_(spec),
      encoding_(spec),
      protocol_(std::move(protocol)) {
  HEADSTART_DEMAND(world_spec_ != nullptr, "dribbling needs a world spec");
  HEADSTART_DEMAND(!protocol_.test_phases.empty(), "dribbling: no test phase named");
  ValidateDribbleSpec(spec_);
  env_spec_.action_names = DribbleActionNames(spec_);
  env_spec_.state_names = encoding_.names();
  env_spec_.states = encoding_.states();
  env_spec_.raw_names = {"ball_range_m", "ball_bearing_rad", "goal_range_m", "goal_bearing_rad"};
  const double physics_hz = world_spec_->physics.physics_hz;
  ValidateDribbleRates(spec_, physics_hz);
  frame_steps_ = PhysicsStepsPer(world_spec_->model(spec_.robot).camera.rate_hz, physics_hz);
  decision_steps_ = PhysicsStepsPer(spec_.decision_hz, physics_hz);
  macro_steps_ = PhysicsStepsPer(spec_.macro_hz, physics_hz);
  max_steps_ = static_cast<std::int64_t>(std::ceil(spec_.episode_seconds * physics_hz - 1e-9));
}

DribbleEnv::~DribbleEnv() = default;

const sim::World& DribbleEnv::world() const {
  HEADSTART_DEMAND(world_ != nullptr, "dribbling: Reset first");
  return *world_;
}

const Observation& DribbleEnv::Observe(int agent) const {
  HEADSTART_DEMAND(agent == 0, "dribbling controls one robot");
  return observation_;
}

void DribbleEnv::Reset(const EpisodeKey& key) {
  key_ = key;
  training_ = key.episode < protocol_.training_episodes;
  // Experts train on their own starts, then are evaluated greedily on the learners' starts.
  const int pass = DribbleTestPass(protocol_, key.episode);
  std::int64_t start_index = key.episode;
  phase_ = "train";
  if (!training_) {
    start_index = key.episode - protocol_.training_episodes;
    if (protocol_.test_episodes > 0) start_index %= protocol_.test_episodes;
    phase_ = protocol_.test_phases[static_cast<std::size_t>(pass)];
  }
  const std::string purpose =
      protocol_.expert && training_ ? kDribbleExpertStart : kDribbleLearnerStart;
  const FieldSpec& field = world_spec_->field;
  const sim::WorldStart start =
      DrawDribbleStart(field, spec_, key.run_seed, key.seed_index, start_index, purpose);
  world_ = std::make_unique<sim::World>(
      world_spec_, start,
      DeriveSeed(key.run_seed, purpose + "-world", static_cast<std::uint64_t>(key.seed_index),
                 static_cast<std::uint64_t>(start_index)));
  WatchPhysicsSteps(*world_, observer_, key, step_snapshot_);
  if (spec_.robot == sim::RobotKind::kHumanoid)
    world_->SetHeadTarget(kDribbler, 0.0, spec_.humanoid_ball_tilt_rad);
  start_pose_ = start.robots.front().pose;
  perception_ = std::make_unique<DribblePerception>(spec_, field, start_pose_);
  frames_wanted_ = observer_ != nullptr && observer_->WantsFrames();
  if (frames_wanted_ && !frame_snapshot_) frame_snapshot_ = std::make_unique<Snapshot>();
  steps_since_frame_ = 0;
  decisions_ = 0;
  return_ = final_reward_ = 0.0;
  ball_known_ = 0;
  outcome_ = StepOutcome{};
  outcome_.rewards.assign(1, 0.0);
  Sense();
  Refresh();
  distance_ = (world_->BallPosition() - field.GoalCentre(1)).norm();
}

void DribbleEnv::Sense() {
  const Odometry odometry = world_->TakeOdometry(kDribbler);
  frame_ = world_->Capture(kDribbler);
  perception_->Update(odometry, static_cast<double>(steps_since_frame_) * world_->dt_s(), frame_);
  steps_since_frame_ = 0;
  if (frames_wanted_) {
    Snapshot& snapshot = *frame_snapshot_;
    snapshot.key = key_;
    snapshot.decision = decisions_;
    snapshot.decision_point = false;
    FillSnapshot(snapshot);
    observer_->OnSnapshot(snapshot);
  }
}

bool DribbleEnv::Ended() const {
  const sim::WorldStats& s = world_->stats();
  return s.goals_b > 0 || s.goals_a > 0 || s.ball_out || s.diverged;
}

void DribbleEnv::Refresh() {
  belief_ = perception_->Observe(world_->time_s());
  observation_.robot = kDribbler;
  observation_.state_index = encoding_.Encode(belief_);
  observation_.raw = DribbleRaw(belief_);
  outcome_.terminal = Ended();
  outcome_.diverged = world_->stats().diverged;
  outcome_.truncated = !outcome_.terminal && world_->steps() >= max_steps_;
}

const StepOutcome& DribbleEnv::Step(std::span<const Action> actions) {
  HEADSTART_DEMAND(actions.size() == 1, "dribbling takes one action");
  HEADSTART_DEMAND(!done(), "dribbling: the episode is over");
  const int action = actions[0].index;
  HEADSTART_DEMAND(action >= 0 && action < static_cast<int>(env_spec_.action_names.size()),
                   "dribble action out of range");
  sim::World& world = *world_;
  const sim::RobotModel& model = world_spec_->model(spec_.robot);
  ball_known_ += belief_.ball_known() ? 1 : 0;
  const bool macro = spec_.action_set == DribbleActionSet::kMacro;
  if (spec_.robot == sim::RobotKind::kHumanoid) {
    world.SetHeadTarget(kDribbler, 0.0, HumanoidHeadTilt(spec_, decisions_));
  }
  for (std::int64_t k = 0; k < decision_steps_ && world.steps() < max_steps_; ++k) {
    if (k % macro_steps_ == 0) {
      const Primitive p =
          macro ? MacroStep(static_cast<Macro>(action), perception_->Observe(world.time_s()))
                : static_cast<Primitive>(action);
      world.SetWalk(kDribbler, PrimitiveCommand(model, p));
    }
    world.Step();
    ++steps_since_frame_;
    if (Ended()) break;
    if (steps_since_frame_ >= frame_steps_) Sense();
  }
  Refresh();
  const bool terminal = outcome_.terminal;
  const sim::WorldStats& s = world.stats();
  double reward = 0.0;
  if (s.goals_b > 0)
    reward = spec_.goal_reward;
  else if (terminal)
    reward = spec_.out_reward;
  // Potential-based shaping, Phi = -w d and Phi(terminal) = 0: it leaves the optimal policy as is.
  const double next_distance = (world.BallPosition() - world_spec_->field.GoalCentre(1)).norm();
  reward += spec_.shaping_weight * (distance_ - (terminal ? 0.0 : spec_.gamma * next_distance));
  distance_ = next_distance;
  outcome_.rewards[0] = reward;
  return_ += reward;
  final_reward_ = reward;
  ++decisions_;
  return outcome_;
}

void DribbleEnv::FillSnapshot(Snapshot& snapshot) const {
  FillWorldSnapshot(*world_, snapshot);
  RobotSnapshot& robot = snapshot.robots[kDribbler];
  robot.detections = frame_.detections;
  robot.occluded = frame_.occluded;
  if (const perception::PoseFilter* filter = perception_->pose_filter())
    FillPoseBelief(*filter, robot);
  if (const perception::GridLocaliser* grid = perception_->grid()) FillGridBelief(*grid, robot);
  // The memory of sightings the observation is computed from (no covariance: it is no filter).
  const DribblePerception::Remembered m = perception_->Remember(world_->time_s());
  const bool vision = spec_.state_source == DribbleStateSource::kVision;
  robot.has_memory = true;
  if (vision) {
    // Vision's frame is the odometry frame: drawn on the field from the robot's true start pose.
    const Vec2 at = start_pose_.ToParent(m.pose.position());
    robot.memory_pose = {at.x(), at.y(), WrapAngle(start_pose_.phi + m.pose.phi)};
    if (m.ball_known) robot.memory_ball = start_pose_.ToParent(m.ball);
    if (m.goal_known) robot.memory_goal = start_pose_.ToParent(m.goal);
  } else {
    // The pose is the filter's estimate, goal B the map's: only the ball is remembered (field
    // frame).
    if (m.ball_known) robot.memory_ball = m.ball;
  }
}

EpisodeRecord DribbleEnv::Finish(const Columns& agent_columns) {
  const sim::WorldStats& s = world_->stats();
  EpisodeRecord record;
  record.episode = key_.episode;
  record.phase = phase_;
  record.decisions = decisions_;
  record.return_value = return_;
  record.final_reward = final_reward_;
  const double decisions = static_cast<double>(std::max<std::int64_t>(1, decisions_));
  record.mean_reward = record.return_value / decisions;
  record.goals = s.goals_b > 0 ? 1 : 0;
  record.sim_seconds = world_->time_s();
  record.Measure("ball_out_count", s.ball_out ? 1.0 : 0.0);
  record.Measure("own_goal_count", s.goals_a > 0 ? 1.0 : 0.0);
  record.Measure("timeout_count", outcome_.terminal ? 0.0 : 1.0);
  record.Measure("diverged_count", s.diverged ? 1.0 : 0.0);
  record.Measure("final_ball_goal_m", distance_);
  record.Measure("ball_known_fraction", ball_known_ / decisions);
  for (const auto& [name, value] : agent_columns) record.Measure(name, value);
  // Where the ball ended, after every earlier column so that none of them moves.
  const Vec2 ball = world_->BallPosition();
  record.Measure("ball_final_x_m", ball.x());
  record.Measure("ball_final_y_m", ball.y());
  return record;
}

}  // namespace headstart::tasks
