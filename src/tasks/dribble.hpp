#pragma once
// The dribble MDP of the imitative-RL method (docs/methods.md, method 2): one robot (the RoboSapien or
// the humanoid) dribbles the ball into the empty goal B (x > 0).
//   Inputs: a shared WorldSpec, a DribbleSpec, a DribbleAgent that picks actions and learns.
//   State: bins of ball bearing, ball distance, goal bearing (and optionally goal distance), from
//          the robot's vision (ego-centric memory, with not-seen bins) or its localisation estimate.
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

#include "core/random.hpp"
#include "learn/state_encoding.hpp"
#include "sim/world.hpp"
#include "tasks/episode.hpp"

namespace headstart::tasks {

enum class DribbleStateSource { kVision, kLocalisation };
enum class DribbleActionSet { kPrimitive, kMacro };
/// Start distributions: easy (ball in front of goal B, robot behind it facing the goal), attacking
/// half (ball in the half of goal B, robot near it with any heading), field (anywhere).
enum class DribbleStarts { kEasy, kAttackingHalf, kField };

DribbleStateSource ParseDribbleStateSource(const std::string& name);  // vision | localisation
DribbleActionSet ParseDribbleActionSet(const std::string& name);      // primitive | macro
DribbleStarts ParseDribbleStarts(const std::string& name);            // easy | attacking_half | field
sim::RobotKind ParseDribbleRobot(const std::string& name);            // robosapien | humanoid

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
  double decision_hz = 2.0;          // decisions per simulated second
  double macro_hz = 8.0;             // controller updates inside a macro-action
  double episode_seconds = 30.0;     // time limit
  double goal_reward = 1.0;
  double out_reward = 0.0;
  double shaping_weight = 0.0;       // per metre: F = w (d(s) - gamma d(s')), d = ball-to-goal distance
  double gamma = 0.95;               // discount used by the shaping potential (the learner's gamma)
  double memory_s = 6.0;             // vision: how long a ball sighting stays in the ego memory
  double goal_memory_s = 20.0;       // vision: the same for goal posts (static; dead reckoning drifts
                                     // little, and the RoboSapien's camera loses posts within ~1.1 m)
  double ball_memory_s = 4.0;        // localisation: how long the last ball sighting is kept
  // The humanoid's narrow camera cannot see the ball at its feet and the goal at once: its head
  // alternates, one decision period each, between a ball tilt and a goal tilt (positive: down).
  double humanoid_ball_tilt_rad = 0.65;
  double humanoid_goal_tilt_rad = 0.15;
  std::vector<double> ball_bearing_edges_rad{-kPi, -0.785398, -0.261799, 0.261799, 0.785398, kPi};
  std::vector<double> ball_distance_edges_m{0.0, 0.35, 1.0, 20.0};
  std::vector<double> goal_bearing_edges_rad{-kPi, -0.698132, -0.174533, 0.174533, 0.698132, kPi};
  std::vector<double> goal_distance_edges_m{};  // empty: goal distance is not part of the state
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

 private:
  std::vector<double> Raw(const DribbleObservation& observation) const;
  learn::TabularEncoding encoding_;
  std::vector<std::string> names_;
  bool goal_distance_ = false;
};

/// Action names of a spec, in index order; primitive names are the same for both robots.
std::vector<std::string> DribbleActionNames(const DribbleSpec& spec);
std::string PrimitiveName(Primitive primitive);
std::string MacroName(Macro macro);

/// Throws InputError (naming the dribble.* key) for values that cannot make an episode.
void ValidateDribbleSpec(const DribbleSpec& spec);

/// Start of one episode, drawn from (run seed, purpose, seed index, episode) only, so paired
/// learners of one seed face the same starts. Only the spec's robot is present.
sim::WorldStart DrawDribbleStart(const FieldSpec& field, const DribbleSpec& spec, std::uint64_t run_seed,
                                 std::int64_t seed_index, std::int64_t episode,
                                 std::string_view purpose = "dribble-start");

/// One learning step, in state indices.
struct DribbleTransition {
  int state = 0;
  int action = 0;
  double reward = 0.0;
  int next_state = 0;
  bool terminal = false;  // a goal or the ball out; a time-limit truncation is not terminal
};

/// What drives the robot: picks an action index for a state (the observation is there for
/// hand-coded behaviours) and learns from transitions.
class DribbleAgent {
 public:
  virtual ~DribbleAgent() = default;
  /// Called before the first decision of every episode (hand-coded behaviours reset their mode).
  virtual void BeginEpisode() {}
  virtual int Act(int state, const DribbleObservation& observation, RandomStream& random) = 0;
  virtual void Learn(const DribbleTransition& transition) = 0;
  /// 1 - lambda of the last decision for imitative agents, 0 for the others.
  virtual double LastExpertWeight() const { return 0.0; }
};

/// Seeds and start stream of one episode.
struct DribbleEpisodeSeeds {
  std::uint64_t run_seed = 1;
  std::int64_t seed_index = 0;
  std::int64_t episode = 0;        // start index and world-noise index
  std::string start_purpose = "dribble-start";
  std::uint64_t agent_seed = 0;    // the agent's exploration stream for this episode
};

/// Runs one episode in a fresh world; the agent learns when `learn` is true. The record's goals is
/// 1 for a goal in goal B; measurements: ball_out_count, own_goal_count, timeout_count,
/// final_ball_goal_m, ball_known_fraction, expert_weight_mean, diverged_count.
EpisodeRecord RunDribbleEpisode(const std::shared_ptr<const sim::WorldSpec>& world_spec,
                                const DribbleSpec& spec, const DribbleEncoding& encoding,
                                DribbleAgent& agent, const DribbleEpisodeSeeds& seeds, bool learn);

}  // namespace headstart::tasks
