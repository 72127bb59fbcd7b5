#pragma once
// The dribble MDP of the imitative-RL method (docs/methods.md, method 2): one robot (the RoboSapien
// or the humanoid) dribbles the ball into the empty goal B (x > 0).
//   Inputs: a shared WorldSpec, a DribbleSpec; agents (agents/dribble_agents.hpp) drive it
//           through the Env interface (tasks/env.hpp).
//   State: bins of ball bearing, ball distance, goal bearing (and optionally goal distance), from
//          the robot's vision (ego-centric memory, with not-seen bins) or its localisation
//          estimate.
//   Actions: primitives (walk_slow, walk_fast, turn_left, turn_right, stop; the humanoid may add
//            side steps) or macro-actions (behind_ball, to_goal, turn_left, turn_right).
//   Reward: goal_reward for a goal in goal B, out_reward when the ball leaves the field (or enters
//           goal A), plus optional potential-based ball-to-goal distance shaping.
//   Termination: a goal, the ball out, a diverged physics step, or the time limit (a truncation:
//                the last update bootstraps).

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/geometry.hpp"
#include "core/random.hpp"
#include "learn/state_encoding.hpp"
#include "sim/world.hpp"
#include "tasks/env.hpp"
#include "tasks/episode.hpp"

namespace headstart::tasks {

enum class DribbleStateSource { kVision, kLocalisation };
enum class DribbleActionSet { kPrimitive, kMacro };
/// Start distributions: easy (ball in front of goal B, robot behind it facing the goal), attacking
/// half (ball in the half of goal B, robot near it with any heading), field (anywhere), field
/// facing away (anywhere, goal B at least kFacingAwayMinBearingRad to the robot's side or behind
/// it: random play rarely scores from these).
enum class DribbleStarts { kEasy, kAttackingHalf, kField, kFieldFacingAway };
inline constexpr double kFacingAwayMinBearingRad = kPi / 3.0;  // 60 deg

DribbleStateSource ParseDribbleStateSource(const std::string& name);  // vision | localisation
DribbleActionSet ParseDribbleActionSet(const std::string& name);      // primitive | macro
/// easy | attacking_half | field | field_facing_away
DribbleStarts ParseDribbleStarts(const std::string& name);
sim::RobotKind ParseDribbleRobot(const std::string& name);  // robosapien | humanoid

/// Primitive commands; the first five are shared by both robots (same names for transfer).
enum class Primitive { kWalkSlow, kWalkFast, kTurnLeft, kTurnRight, kStop, kSideLeft, kSideRight };
/// Macro-actions: each runs a controller over primitives at macro_hz for one decision period.
enum class Macro { kBehindBall, kToGoal, kTurnLeft, kTurnRight };

/// Everything that defines the MDP. Angles in radians, distances in metres.
struct DribbleSpec {
  sim::RobotKind robot = sim::RobotKind::kRoboSapien;
  DribbleStateSource state_source = DribbleStateSource::kVision;
  DribbleActionSet action_set = DribbleActionSet::kPrimitive;
  bool humanoid_side_steps = false;  // the humanoid's own primitive set (adds side_left/right)
  DribbleStarts starts = DribbleStarts::kAttackingHalf;
  double decision_hz = 2.0;       // decisions per simulated second
  double macro_hz = 8.0;          // controller updates inside a macro-action
  double episode_seconds = 30.0;  // time limit
  double goal_reward = 1.0;
  double out_reward = 0.0;
  double shaping_weight = 0.0;  // per metre: F = w (d(s) - gamma d(s')), d = ball-to-goal distance
  double gamma = 0.95;          // discount used by the shaping potential (the learner's gamma)
  double memory_s = 6.0;        // vision: how long a ball sighting stays in the ego memory
  double goal_memory_s = 20.0;  // vision: the same for goal posts (static; dead reckoning drifts
                                // little, and the RoboSapien's camera loses posts within ~1.1 m)
  double ball_memory_s = 4.0;   // localisation: how long the last ball sighting is kept
  // The humanoid's narrow camera cannot see the ball at its feet and the goal at once: its head
  // alternates, one decision period each, between a ball tilt and a goal tilt (positive: down).
  double humanoid_ball_tilt_rad = 0.65;
  double humanoid_goal_tilt_rad = 0.15;
  std::vector<double> ball_bearing_edges_rad{-kPi, -0.785398, -0.261799, 0.261799, 0.785398, kPi};
  std::vector<double> ball_distance_edges_m{0.0, 0.35, 1.0, 20.0};
  std::vector<double> goal_bearing_edges_rad{-kPi, -0.698132, -0.174533, 0.174533, 0.698132, kPi};
  std::vector<double> goal_distance_edges_m{};  // empty: goal distance is not part of the state

  bool operator==(const DribbleSpec&) const = default;
};

/// What the robot believes, relative to its body: NaN ranges and bearings when not known.
struct DribbleObservation {
  double ball_range_m = std::numeric_limits<double>::quiet_NaN();
  double ball_bearing_rad = std::numeric_limits<double>::quiet_NaN();
  double goal_range_m = std::numeric_limits<double>::quiet_NaN();
  double goal_bearing_rad = std::numeric_limits<double>::quiet_NaN();

  bool ball_known() const { return ball_range_m == ball_range_m; }
  bool goal_known() const { return goal_range_m == goal_range_m; }
  Vec2 ball() const;  // body-frame point; only meaningful when known
  Vec2 goal() const;
};

/// The bin encoders of a spec's state dimensions (ball_bearing, ball_distance, goal_bearing
/// [, goal_distance]), each with a not-seen bin; other tasks (the duel) append dimensions to them.
/// Throws InputError naming the dribble.*_edges key for invalid edges.
std::vector<learn::BinEncoder> DribbleBinEncoders(const DribbleSpec& spec);

/// The tabular state of a DribbleSpec: dimensions ball_bearing, ball_distance, goal_bearing
/// [, goal_distance], each with a not-seen bin. Throws InputError for invalid edges.
class DribbleEncoding {
 public:
  explicit DribbleEncoding(const DribbleSpec& spec);

  int states() const { return encoding_.states(); }
  int Encode(const DribbleObservation& observation) const;
  /// A representative observation of a state (bin centres, NaN for not-seen bins).
  DribbleObservation Representative(int state) const;
  const learn::TabularEncoding& tabular() const { return encoding_; }
  const std::vector<std::string>& names() const { return names_; }
  /// learn::EncodingText with the dimension names (stored with the Q-table).
  std::string Text() const;
  /// The values the state's dimensions bin, in dimension order.
  std::vector<double> Raw(const DribbleObservation& observation) const;

 private:
  learn::TabularEncoding encoding_;
  std::vector<std::string> names_;
  bool goal_distance_ = false;
};

/// Action names of a spec, in index order; primitive names are the same for both robots.
std::vector<std::string> DribbleActionNames(const DribbleSpec& spec);
std::string PrimitiveName(Primitive primitive);
std::string MacroName(Macro macro);

/// The walk command of a primitive for a robot (the humanoid's "slow" is half its one forward
/// limit).
sim::WalkCommand PrimitiveCommand(const sim::RobotModel& robot, Primitive primitive);
/// The primitive a macro-action applies now, given the robot's current observation.
Primitive MacroStep(Macro macro, const DribbleObservation& observation);
/// Physics steps per period of a rate (at least one): physics_hz / hz rounded. A rate that is not
/// a whole number of steps would run at another one: StepRateProblem tells which rates are allowed.
std::int64_t PhysicsStepsPer(double hz, double physics_hz);
/// Empty when a rate of `hz` is a whole number of physics steps at `physics_hz` (hz at most
/// physics_hz and physics_hz / hz whole within 1e-9 relative). Otherwise the sentence
/// "<rate> exceeds <physics> (...)" or "<rate> is not a whole number of physics steps at <physics>
/// (...)" saying what it would run at and the nearest allowed rates within [min_hz, max_hz];
/// `rate` and `physics` name the values (e.g. "dribble.decision_hz = 7", "physics.hz = 100").
std::string StepRateProblem(double hz, double physics_hz, const std::string& rate,
                            const std::string& physics, double min_hz = 0.0,
                            double max_hz = std::numeric_limits<double>::infinity());
/// Empty when a decision of decision_steps physics steps is a whole number of macro controller
/// updates of macro_steps each; otherwise "<macro> does not divide ..." naming what a decision's
/// last update would be and the nearest macro rates that divide it within [min_hz, max_hz].
std::string MacroRateProblem(std::int64_t decision_steps, std::int64_t macro_steps,
                             double physics_hz, const std::string& macro,
                             const std::string& decision, const std::string& physics,
                             double min_hz = 0.0,
                             double max_hz = std::numeric_limits<double>::infinity());
/// Throws InputError naming dribble.decision_hz (and dribble.macro_hz with macro-actions, the only
/// ones that read it) when one is not a whole number of physics steps at physics_hz, or a decision
/// is not a whole number of macro updates.
void ValidateDribbleRates(const DribbleSpec& spec, double physics_hz);
/// The humanoid's head tilt for decision `decision`: ball and goal tilt alternate.
inline double HumanoidHeadTilt(const DribbleSpec& spec, std::int64_t decision) {
  return decision % 2 == 0 ? spec.humanoid_ball_tilt_rad : spec.humanoid_goal_tilt_rad;
}

/// Throws InputError (naming the dribble.* key) for values that cannot make an episode.
void ValidateDribbleSpec(const DribbleSpec& spec);

/// Start of one episode, drawn from (run seed, purpose, seed index, episode) only, so paired
/// learners of one seed face the same starts. Only the spec's robot is present.
sim::WorldStart DrawDribbleStart(const FieldSpec& field, const DribbleSpec& spec,
                                 std::uint64_t run_seed, std::int64_t seed_index,
                                 std::int64_t episode, std::string_view purpose = "dribble-start");

/// One learning step, in state indices.
struct DribbleTransition {
  int state = 0;
  int action = 0;
  double reward = 0.0;
  int next_state = 0;
  bool terminal = false;  // a goal or the ball out; a time-limit truncation is not terminal
};

/// The raw observation an Env hands to dribble agents (Observation::raw) and back.
VecX DribbleRaw(
    const DribbleObservation& observation);  // ball range, ball bearing, goal range, goal bearing
/// Reads the first four raw values (a duel's observation appends the opponent's after them).
DribbleObservation DribbleObservationFromRaw(const VecX& raw);

/// Which starts a job's episodes use: a learner (and an expert's evaluation) uses the learners'
/// starts; an expert trains on starts of its own first. An expert's tests come in passes of
/// `test_episodes` episodes, each pass over the same learners' starts 0..test_episodes-1 (and the
/// same world noise), named by `test_phases`: the job decides who plays in each (the expert's own
/// behaviour, its table's greedy policy, uniform play), so their goal rates are paired.
struct DribbleProtocol {
  std::int64_t training_episodes = 0;  // episodes [0, training) train, the rest are tests
  bool expert = false;                 // training episodes use kDribbleExpertStart starts
  std::int64_t test_episodes = 0;      // episodes per test pass; 0: one pass without end
  std::vector<std::string> test_phases = {"test"};  // the episode records' phase per pass
};
/// The test pass of episode `episode` (-1 for a training episode; the last pass for an episode
/// past it).
int DribbleTestPass(const DribbleProtocol& protocol, std::int64_t episode);
inline constexpr const char* kDribbleLearnerStart = "dribble-start";  // learners, expert tests
inline constexpr const char* kDribbleExpertStart = "dribble-expert-start";  // experts' training

class DribblePerception;

/// The dribble task as an Env with one controlled robot (id 0; the spec's extra robots stand on
/// the field). Reset(key): episode e < training_episodes trains on start e (of the expert's starts
/// for an expert), a later one tests on the learners' start e - training_episodes; the world's
/// noise comes from the start's purpose + "-world". Observations: state_index is the encoded state,
/// raw is DribbleRaw. Step(one action): the primitive or macro-action for one decision period.
/// Rewards and termination as described at the top of this file. The record's goals is 1 for a
/// goal in goal B; measurements: ball_out_count, own_goal_count, timeout_count, diverged_count,
/// final_ball_goal_m, ball_known_fraction, then the agent's columns (expert_weight_mean), then
/// where the ball ended (ball_final_x_m, ball_final_y_m).
class DribbleEnv final : public Env {
 public:
  DribbleEnv(std::shared_ptr<const sim::WorldSpec> world_spec, const DribbleSpec& spec,
             DribbleProtocol protocol);
  ~DribbleEnv() override;

  const EnvSpec& spec() const override { return env_spec_; }
  void Reset(const EpisodeKey& key) override;
  int controlled() const override { return 1; }
  const Observation& Observe(int agent) const override;
  const StepOutcome& Step(std::span<const Action> actions) override;
  const StepOutcome& outcome() const override { return outcome_; }
  EpisodeRecord Finish(const Columns& agent_columns) override;
  const sim::World& world() const override;
  void FillSnapshot(Snapshot& snapshot) const override;

  const DribbleEncoding& encoding() const { return encoding_; }
  const DribbleProtocol& protocol() const { return protocol_; }
  /// Training episode of the current episode (false: a greedy test).
  bool training() const { return training_; }

 private:
  void Sense();
  bool Ended() const;
  void Refresh();

  std::shared_ptr<const sim::WorldSpec> world_spec_;
  DribbleSpec spec_;
  DribbleEncoding encoding_;
  DribbleProtocol protocol_;
  EnvSpec env_spec_;
  EpisodeKey key_;
  bool training_ = true;
  std::string phase_ = "train";
  std::unique_ptr<sim::World> world_;
  std::unique_ptr<DribblePerception> perception_;
  Pose2 start_pose_;  // the robot's true start: where its odometry frame lies on the field
  Observation observation_;
  DribbleObservation belief_;
  StepOutcome outcome_;
  CameraFrame frame_;
  std::int64_t frame_steps_ = 1, decision_steps_ = 1, macro_steps_ = 1, max_steps_ = 1;
  std::int64_t steps_since_frame_ = 0;
  std::int64_t decisions_ = 0;
  double distance_ = 0.0;  // ball to goal B, for the shaping
  double return_ = 0.0, final_reward_ = 0.0;
  int ball_known_ = 0;
  bool frames_wanted_ = false;
  std::unique_ptr<Snapshot> frame_snapshot_;
  std::unique_ptr<Snapshot> step_snapshot_;  // only while an observer wants physics steps
};

}  // namespace headstart::tasks
