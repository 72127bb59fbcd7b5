#include "tasks/duel.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "learn/encoding_text.hpp"
#include "tasks/dribble_perception.hpp"
#include "tasks/snapshot.hpp"
#include "tasks/snapshot_fill.hpp"

namespace headstart::tasks {

namespace {

learn::BinEncoder OpponentBins(const std::vector<double>& edges, const std::string& key) {
  learn::BinEncoder encoder{edges, true};
  try {
    encoder.Validate();
  } catch (const InputError& e) {
    throw InputError(key + ": " + e.what() + " (give at least two ascending edges)");
  }
  return encoder;
}

std::vector<learn::BinEncoder> DuelBins(const DuelSpec& spec) {
  std::vector<learn::BinEncoder> dims = DribbleBinEncoders(spec.dribble);
  dims.push_back(OpponentBins(spec.opponent_bearing_edges_rad, "duel.opponent_bearing_edges"));
  dims.push_back(OpponentBins(spec.opponent_distance_edges_m, "duel.opponent_distance_edges"));
  return dims;
}

// Robot i attacks goal B (index 1) for robot 0, goal A (index 0) for robot 1.
int AttackedGoal(int robot) { return robot == 0 ? 1 : 0; }

}  // namespace

DuelEncoding::DuelEncoding(const DuelSpec& spec)
    : dribble_(spec.dribble), encoding_(DuelBins(spec)), names_(dribble_.names()) {
  names_.push_back("opponent_bearing");
  names_.push_back("opponent_distance");
  const auto& dims = encoding_.encoders();
  opponent_states_ = dims[dims.size() - 2].Bins() * dims[dims.size() - 1].Bins();
}

int DuelEncoding::Encode(const DuelObservation& o) const {
  std::vector<double> raw = dribble_.Raw(o.own);
  raw.push_back(o.opponent_bearing_rad);
  raw.push_back(o.opponent_range_m);
  return encoding_.Encode(raw);
}

std::string DuelEncoding::Text() const { return learn::EncodingText(encoding_, names_); }

VecX DuelRaw(const DuelObservation& o) {
  VecX raw(6);
  raw << DribbleRaw(o.own), o.opponent_range_m, o.opponent_bearing_rad;
  return raw;
}

void ValidateDuelSpec(const DuelSpec& spec) {
  DribbleSpec each = spec.dribble;
  each.humanoid_side_steps = false;
  ValidateDribbleSpec(each);
  if (spec.dribble.humanoid_side_steps) {
    throw InputError(
        "dribble.humanoid_side_steps = true: the duel's robots share one action set (set it to "
        "false)");
  }
  const auto positive = [](double value, const char* key) {
    if (!(value > 0.0) || !std::isfinite(value)) {
      throw InputError(std::string(key) + " = " + std::to_string(value) +
                       ": must be positive and finite");
    }
  };
  positive(spec.episode_seconds, "duel.episode_seconds");
  positive(spec.opponent_memory_s, "duel.opponent_memory");
  positive(spec.possession_m, "duel.possession_distance");
  DuelEncoding check(spec);  // throws for bad edges, naming the key
  (void)check;
}

sim::WorldStart DrawDuelStart(const FieldSpec& field, const DuelSpec& spec, std::uint64_t run_seed,
                              std::int64_t seed_index, std::int64_t episode,
                              std::string_view purpose) {
  RandomStream rng(DeriveSeed(run_seed, purpose, static_cast<std::uint64_t>(seed_index),
                              static_cast<std::uint64_t>(episode)));
  const double half_l = 0.5 * field.length_m, half_w = 0.5 * field.width_m;
  for (int attempt = 0; attempt < 1000; ++attempt) {
    const Vec2 ball{rng.Uniform(-0.3, 0.3), rng.Uniform(-0.3, 0.3) * half_w};
    sim::WorldStart start;
    start.ball_position = ball;
    start.robots.clear();
    bool inside = std::abs(ball.x()) <= half_l - 0.3 && std::abs(ball.y()) <= half_w - 0.3;
    for (int r = 0; r < 2; ++r) {
      // Robot 0 stands on the goal A side of the ball (its own half), robot 1 on the goal B side.
      const double side = r == 0 ? -1.0 : 1.0;
      const double distance = rng.Uniform(0.5, 1.2);
      const double direction = (r == 0 ? kPi : 0.0) + rng.Uniform(-0.8, 0.8);
      const Vec2 at = ball + distance * Vec2(std::cos(direction), std::sin(direction));
      const double facing = (r == 0 ? 0.0 : kPi) + rng.Uniform(-0.8, 0.8);
      inside = inside && side * at.x() > 0.1 && std::abs(at.x()) <= half_l - 0.3 &&
               std::abs(at.y()) <= half_w - 0.3;
      start.robots.push_back(
          {spec.robots[static_cast<std::size_t>(r)], {at.x(), at.y(), WrapAngle(facing)}, r});
    }
    if (inside) return start;
  }
  HEADSTART_DEMAND(false, "no duel start found; the field is too small");
}

struct DuelEnv::Side {
  sim::RobotId id = 0;
  std::unique_ptr<DribblePerception> perception;
  Vec2 opponent_point{0.0, 0.0};  // in the perception's frame (FramePose)
  double opponent_time_s = -1.0e9;
  CameraFrame frame;
  std::int64_t frame_steps = 1, steps_since_frame = 0;
  Observation observation;
  DuelObservation belief;
  double possession_s = 0.0;
  std::int64_t opponent_seen = 0;
};

DuelEnv::DuelEnv(std::shared_ptr<const sim::WorldSpec> world_spec, const DuelSpec& spec,
                 DuelProtocol protocol)
    : world_spec_(std::move(world_spec)), spec_(spec), encoding_(spec), protocol_(protocol) {
  HEADSTART_DEMAND(world_spec_ != nullptr, "a duel needs a world spec");
  ValidateDuelSpec(spec_);
  for (int r = 0; r < 2; ++r) {
    robot_specs_[static_cast<std::size_t>(r)] = spec_.dribble;
    robot_specs_[static_cast<std::size_t>(r)].robot = spec_.robots[static_cast<std::size_t>(r)];
  }
  env_spec_.action_names = DribbleActionNames(robot_specs_[0]);
  env_spec_.state_names = encoding_.names();
  env_spec_.states = encoding_.states();
  env_spec_.raw_names = {"ball_range_m",     "ball_bearing_rad", "goal_range_m",
                         "goal_bearing_rad", "opponent_range_m", "opponent_bearing_rad"};
  const std::vector<std::string> labels =
      sim::RobotLabels({{spec_.robots[0], {}, 0}, {spec_.robots[1], {}, 1}});
  labels_ = {labels[0], labels[1]};
  const double physics_hz = world_spec_->physics.physics_hz;
  ValidateDribbleRates(spec_.dribble, physics_hz);
  decision_steps_ = PhysicsStepsPer(spec_.dribble.decision_hz, physics_hz);
  macro_steps_ = PhysicsStepsPer(spec_.dribble.macro_hz, physics_hz);
  contact_sample_steps_ = PhysicsStepsPer(kContactHz, physics_hz);
  max_steps_ = static_cast<std::int64_t>(std::ceil(spec_.episode_seconds * physics_hz - 1e-9));
}

DuelEnv::~DuelEnv() = default;

const sim::World& DuelEnv::world() const {
  HEADSTART_DEMAND(world_ != nullptr, "duel: Reset first");
  return *world_;
}

const Observation& DuelEnv::Observe(int agent) const {
  HEADSTART_DEMAND(agent == 0 || agent == 1, "a duel controls two robots");
  return sides_[static_cast<std::size_t>(agent)]->observation;
}

void DuelEnv::Reset(const EpisodeKey& key) {
  key_ = key;
  training_ = key.episode < protocol_.training_episodes;
  const std::int64_t start_index =
      training_ ? key.episode : key.episode - protocol_.training_episodes;
  const std::string purpose = !training_         ? kDuelEvalStart
                              : protocol_.expert ? kDuelExpertStart
                                                 : kDuelStart;
  const FieldSpec& field = world_spec_->field;
  const sim::WorldStart start =
      DrawDuelStart(field, spec_, key.run_seed, key.seed_index, start_index, purpose);
  world_ = std::make_unique<sim::World>(
      world_spec_, start,
      DeriveSeed(key.run_seed, purpose + "-world", static_cast<std::uint64_t>(key.seed_index),
                 static_cast<std::uint64_t>(start_index)));
  WatchPhysicsSteps(*world_, observer_, key, step_snapshot_);
  frames_wanted_ = observer_ != nullptr && observer_->WantsFrames();
  if (frames_wanted_ && !frame_snapshot_) frame_snapshot_ = std::make_unique<Snapshot>();
  sides_.clear();
  for (int r = 0; r < 2; ++r) {
    auto side = std::make_unique<Side>();
    side->id = r;
    const DribbleSpec& robot_spec = robot_specs_[static_cast<std::size_t>(r)];
    side->perception = std::make_unique<DribblePerception>(
        robot_spec, field, start.robots[static_cast<std::size_t>(r)].pose, AttackedGoal(r));
    side->frame_steps = PhysicsStepsPer(world_spec_->model(robot_spec.robot).camera.rate_hz,
                                        world_spec_->physics.physics_hz);
    if (robot_spec.robot == sim::RobotKind::kHumanoid)
      world_->SetHeadTarget(r, 0.0, HumanoidHeadTilt(robot_spec, 0));
    sides_.push_back(std::move(side));
  }
  decisions_ = 0;
  return_ = final_reward_ = 0.0;
  contact_samples_ = contacts_ = 0;
  touching_ = false;
  outcome_ = StepOutcome{};
  outcome_.rewards.assign(2, 0.0);
  for (int r = 0; r < 2; ++r) Sense(r);
  Refresh();
  for (int g = 0; g < 2; ++g) {
    start_goal_distance_m_[static_cast<std::size_t>(g)] =
        (world_->BallPosition() - field.GoalCentre(g)).norm();
  }
  goal_distance_m_ = start_goal_distance_m_;
}

void DuelEnv::Sense(int robot) {
  Side& side = *sides_[static_cast<std::size_t>(robot)];
  const Odometry odometry = world_->TakeOdometry(side.id);
  side.frame = world_->Capture(side.id);
  side.perception->Update(odometry, static_cast<double>(side.steps_since_frame) * world_->dt_s(),
                          side.frame);
  side.steps_since_frame = 0;
  // The opponent: the nearest robot in this frame (robots.extra would be robots too).
  const Detection* nearest = nullptr;
  for (const Detection& d : side.frame.detections) {
    if (d.object == ObjectId::kRobot && (!nearest || d.range_m < nearest->range_m)) nearest = &d;
  }
  if (nearest) {
    const Vec2 local{nearest->range_m * std::cos(nearest->bearing_rad),
                     nearest->range_m * std::sin(nearest->bearing_rad)};
    side.opponent_point = side.perception->FramePose().ToParent(local);
    side.opponent_time_s = side.frame.time_s;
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

bool DuelEnv::Ended() const {
  const sim::WorldStats& s = world_->stats();
  return s.goals_b > 0 || s.goals_a > 0 || s.ball_out || s.diverged;
}

void DuelEnv::Refresh() {
  const double now = world_->time_s();
  for (auto& side_ptr : sides_) {
    Side& side = *side_ptr;
    side.belief.own = side.perception->Observe(now);
    side.belief.opponent_range_m = side.belief.opponent_bearing_rad =
        std::numeric_limits<double>::quiet_NaN();
    if (now - side.opponent_time_s <= spec_.opponent_memory_s) {
      const RangeBearing rb = ToRangeBearing(side.perception->FramePose(), side.opponent_point);
      side.belief.opponent_range_m = rb.range;
      side.belief.opponent_bearing_rad = rb.bearing;
    }
    side.observation.robot = side.id;
    side.observation.state_index = encoding_.Encode(side.belief);
    side.observation.raw = DuelRaw(side.belief);
  }
  outcome_.terminal = Ended();
  outcome_.diverged = world_->stats().diverged;
  outcome_.truncated = !outcome_.terminal && world_->steps() >= max_steps_;
}

const StepOutcome& DuelEnv::Step(std::span<const Action> actions) {
  HEADSTART_DEMAND(actions.size() == 2, "a duel takes two actions");
  HEADSTART_DEMAND(!done(), "duel: the episode is over");
  const int action_count = static_cast<int>(env_spec_.action_names.size());
  for (const Action& a : actions)
    HEADSTART_DEMAND(a.index >= 0 && a.index < action_count, "duel action out of range");
  sim::World& world = *world_;
  const bool macro = spec_.dribble.action_set == DribbleActionSet::kMacro;
  for (int r = 0; r < 2; ++r) {
    Side& side = *sides_[static_cast<std::size_t>(r)];
    side.opponent_seen += side.belief.opponent_range_m == side.belief.opponent_range_m ? 1 : 0;
    const DribbleSpec& robot_spec = robot_specs_[static_cast<std::size_t>(r)];
    if (robot_spec.robot == sim::RobotKind::kHumanoid)
      world.SetHeadTarget(r, 0.0, HumanoidHeadTilt(robot_spec, decisions_));
  }
  const double dt = world.dt_s();
  for (std::int64_t k = 0; k < decision_steps_ && world.steps() < max_steps_; ++k) {
    if (k % macro_steps_ == 0) {
      for (int r = 0; r < 2; ++r) {
        const Side& side = *sides_[static_cast<std::size_t>(r)];
        const int a = actions[static_cast<std::size_t>(r)].index;
        const Primitive p =
            macro ? MacroStep(static_cast<Macro>(a), side.perception->Observe(world.time_s()))
                  : static_cast<Primitive>(a);
        world.SetWalk(r, PrimitiveCommand(world.model(r), p));
      }
    }
    world.Step();
    // Touches between the two bodies (Bullet's narrow phase), sampled at kContactHz: a test every
    // physics step would cost a tenth of the duel's decision for a figure that needs no 240 Hz.
    if (world.steps() % contact_sample_steps_ == 0) {
      const bool touching = world.ContactPoints(0, 1) > 0;
      contacts_ += touching && !touching_ ? 1 : 0;
      contact_samples_ += touching ? 1 : 0;
      touching_ = touching;
    }
    const Vec2 ball = world.BallPosition();
    const double d0 = (world.RobotPose(0).position() - ball).norm();
    const double d1 = (world.RobotPose(1).position() - ball).norm();
    if (std::min(d0, d1) <= spec_.possession_m) sides_[d0 <= d1 ? 0 : 1]->possession_s += dt;
    for (auto& side : sides_) ++side->steps_since_frame;
    if (Ended()) break;
    for (int r = 0; r < 2; ++r) {
      if (sides_[static_cast<std::size_t>(r)]->steps_since_frame >=
          sides_[static_cast<std::size_t>(r)]->frame_steps)
        Sense(r);
    }
  }
  Refresh();
  const bool terminal = outcome_.terminal;
  const sim::WorldStats& s = world.stats();
  const FieldSpec& field = world_spec_->field;
  std::array<double, 2> next_distance{};
  for (int g = 0; g < 2; ++g)
    next_distance[static_cast<std::size_t>(g)] =
        (world.BallPosition() - field.GoalCentre(g)).norm();
  for (int r = 0; r < 2; ++r) {
    const int own_goal_scored = AttackedGoal(r) == 1 ? s.goals_b : s.goals_a;
    const int conceded = AttackedGoal(r) == 1 ? s.goals_a : s.goals_b;
    double reward = 0.0;
    if (own_goal_scored > 0)
      reward = spec_.dribble.goal_reward;
    else if (conceded > 0)
      reward = spec_.concede_reward;
    else if (terminal)
      reward = spec_.dribble.out_reward;
    // Potential-based shaping toward the goal this robot attacks (as in dribbling).
    const auto g = static_cast<std::size_t>(AttackedGoal(r));
    reward += spec_.dribble.shaping_weight *
              (goal_distance_m_[g] - (terminal ? 0.0 : spec_.dribble.gamma * next_distance[g]));
    outcome_.rewards[static_cast<std::size_t>(r)] = reward;
  }
  goal_distance_m_ = next_distance;
  return_ += outcome_.rewards[0];
  final_reward_ = outcome_.rewards[0];
  ++decisions_;
  return outcome_;
}

void DuelEnv::FillSnapshot(Snapshot& snapshot) const {
  FillWorldSnapshot(*world_, snapshot);
  for (const auto& side : sides_) {
    RobotSnapshot& robot = snapshot.robots[static_cast<std::size_t>(side->id)];
    robot.detections = side->frame.detections;
    robot.occluded = side->frame.occluded;
    if (const perception::PoseFilter* filter = side->perception->pose_filter())
      FillPoseBelief(*filter, robot);
    if (const perception::GridLocaliser* grid = side->perception->grid())
      FillGridBelief(*grid, robot);
  }
}

EpisodeRecord DuelEnv::Finish(const Columns& agent_columns) {
  const sim::WorldStats& s = world_->stats();
  EpisodeRecord record;
  record.episode = key_.episode;
  record.phase = training_ ? "train" : "test";
  record.decisions = decisions_;
  record.return_value = return_;
  record.final_reward = final_reward_;
  const double decisions = static_cast<double>(std::max<std::int64_t>(1, decisions_));
  record.mean_reward = record.return_value / decisions;
  const bool win = s.goals_b > 0, loss = s.goals_a > 0;
  record.goals = win ? 1 : 0;
  record.sim_seconds = world_->time_s();
  record.Measure("win_count", win ? 1.0 : 0.0);
  record.Measure("loss_count", loss ? 1.0 : 0.0);
  record.Measure("draw_count", win || loss ? 0.0 : 1.0);
  record.Measure("ball_out_count", s.ball_out ? 1.0 : 0.0);
  record.Measure("timeout_count", outcome_.terminal ? 0.0 : 1.0);
  record.Measure("diverged_count", s.diverged ? 1.0 : 0.0);
  for (int r = 0; r < 2; ++r)
    record.Measure(labels_[static_cast<std::size_t>(r)] + "_possession_s",
                   sides_[static_cast<std::size_t>(r)]->possession_s);
  record.Measure("ball_progress_b_m", start_goal_distance_m_[1] - goal_distance_m_[1]);
  record.Measure("ball_progress_a_m", start_goal_distance_m_[0] - goal_distance_m_[0]);
  record.Measure("robot_contact_count", static_cast<double>(contacts_));
  record.Measure("robot_contact_s",
                 static_cast<double>(contact_samples_ * contact_sample_steps_) * world_->dt_s());
  for (int r = 0; r < 2; ++r) {
    record.Measure(
        labels_[static_cast<std::size_t>(r)] + "_opponent_seen_fraction",
        static_cast<double>(sides_[static_cast<std::size_t>(r)]->opponent_seen) / decisions);
  }
  for (const auto& [name, value] : agent_columns) record.Measure(name, value);
  return record;
}

}  // namespace headstart::tasks
