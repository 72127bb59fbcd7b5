#pragma once
// The duel: two robots (either kind) on one field with one ball, each attacking the other's goal.
// Robot 0 (team 0) attacks goal B (x > 0), robot 1 (team 1) goal A. Each robot is a dribbler of
// the imitative-RL method (tasks/dribble.hpp) with its own camera, beliefs and decisions:
//   State: the dribble encoding from the robot's own view (ball, the goal it attacks) plus the
//          opponent's bearing and distance bins (not-seen bins included), from its own camera: a
//          sighting of the nearest robot is kept (dead reckoning) for opponent_memory_s.
//   Actions: the dribble action set (primitives or macro-actions), the same for both robots.
//   Reward (per robot): goal_reward for its goal, concede_reward for the other's, out_reward when
//          the ball leaves the field, plus the dribble shaping toward the goal it attacks.
//   Termination: a goal, the ball out, a diverged physics step, or the time limit (truncation).
// Records are from robot 0's side: goals and win_count are its goals, loss_count the opponent's.

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "tasks/dribble.hpp"
#include "tasks/env.hpp"

namespace headstart::tasks {

/// Everything that defines the duel. Angles in radians, distances in metres.
struct DuelSpec {
  DribbleSpec dribble;  // each robot's MDP (encoding, actions, perception, rates); its robot and
                        // starts are not used: robots come from `robots`, starts from DrawDuelStart
  std::array<sim::RobotKind, 2> robots{sim::RobotKind::kRoboSapien, sim::RobotKind::kRoboSapien};
  double episode_seconds = 40.0;
  double concede_reward = -1.0;
  double opponent_memory_s = 2.0;  // how long a sighting of the opponent stays in the memory
  double possession_m = 0.35;      // ball centre within this of a robot's centre, and nearer than
                                   // the other robot's: that robot has the ball
  std::vector<double> opponent_bearing_edges_rad{-kPi, -0.523599, 0.523599, kPi};
  std::vector<double> opponent_distance_edges_m{0.0, 0.6, 20.0};
};

/// One robot's belief in a duel: the dribble observation of the goal it attacks plus the opponent
/// (NaN when not seen within the memory).
struct DuelObservation {
  DribbleObservation own;
  double opponent_range_m = std::numeric_limits<double>::quiet_NaN();
  double opponent_bearing_rad = std::numeric_limits<double>::quiet_NaN();
};

/// The duel's tabular state: the dribble dimensions (most significant first), then
/// opponent_bearing and opponent_distance, each with a not-seen bin. So a duel state is
/// dribble_state * opponent_states() + opponent bins, and a dribble table spreads over the
/// opponent bins by repeating each row. Throws InputError for invalid edges (naming the key).
class DuelEncoding {
 public:
  explicit DuelEncoding(const DuelSpec& spec);

  int states() const { return encoding_.states(); }
  /// States of the two opponent dimensions together.
  int opponent_states() const { return opponent_states_; }
  /// The duel state of a dribble state and an index into the opponent bins (0..opponent_states).
  int StateOf(int dribble_state, int opponent_index) const {
    return dribble_state * opponent_states_ + opponent_index;
  }
  int Encode(const DuelObservation& observation) const;
  const learn::TabularEncoding& tabular() const { return encoding_; }
  const std::vector<std::string>& names() const { return names_; }
  std::string Text() const;

 private:
  DribbleEncoding dribble_;
  learn::TabularEncoding encoding_;
  std::vector<std::string> names_;
  int opponent_states_ = 1;
};

/// Raw values handed to agents: DribbleRaw (4 values) then opponent range and bearing, so that
/// the dribble agents (the FSM) read the first four as their own observation.
VecX DuelRaw(const DuelObservation& observation);

/// Throws InputError (naming the key) for values that cannot make a duel.
void ValidateDuelSpec(const DuelSpec& spec);

/// A kick-off: the ball near the centre spot, each robot 0.5-1.2 m from it in its own half, facing
/// roughly the goal it attacks. Drawn from (run seed, purpose, seed index, episode) only.
sim::WorldStart DrawDuelStart(const FieldSpec& field, const DuelSpec& spec, std::uint64_t run_seed,
                              std::int64_t seed_index, std::int64_t episode,
                              std::string_view purpose);

inline constexpr double kContactHz = 30.0;  // robot-robot contact samples per simulated second

inline constexpr const char* kDuelStart = "duel-start";               // learners' training
inline constexpr const char* kDuelExpertStart = "duel-expert-start";  // experts' training
inline constexpr const char* kDuelEvalStart = "duel-eval-start";      // every job's greedy tests

/// Episodes [0, training) train on the learners' (or experts') starts, later ones test on the
/// evaluation starts, numbered from 0, which every job of a seed shares.
struct DuelProtocol {
  std::int64_t training_episodes = 0;
  bool expert = false;
};

/// The duel as an Env with two controlled robots (ids 0 and 1; robots.extra stand on the field as
/// well). Observations: state_index is DuelEncoding, raw is DuelRaw. Step: one action per robot
/// for one decision period. Measurements (robot 0's side): win_count, loss_count, draw_count,
/// ball_out_count, timeout_count, diverged_count, <label>_possession_s per robot,
/// ball_progress_b_m and ball_progress_a_m (start minus end distance of the ball to each goal),
/// robot_contact_count (touches begun: Bullet contacts between the two bodies, sampled at
/// kContactHz) and robot_contact_s, <label>_opponent_seen_fraction per robot, then the agents'
/// columns.
class DuelEnv final : public Env {
 public:
  DuelEnv(std::shared_ptr<const sim::WorldSpec> world_spec, const DuelSpec& spec,
          DuelProtocol protocol);
  ~DuelEnv() override;

  const EnvSpec& spec() const override { return env_spec_; }
  void Reset(const EpisodeKey& key) override;
  int controlled() const override { return 2; }
  const Observation& Observe(int agent) const override;
  const StepOutcome& Step(std::span<const Action> actions) override;
  const StepOutcome& outcome() const override { return outcome_; }
  EpisodeRecord Finish(const Columns& agent_columns) override;
  const sim::World& world() const override;
  void FillSnapshot(Snapshot& snapshot) const override;

  const DuelEncoding& encoding() const { return encoding_; }
  bool training() const { return training_; }
  /// The robots' labels (sim::RobotLabels of the two), for per-robot columns.
  const std::array<std::string, 2>& labels() const { return labels_; }

 private:
  struct Side;
  void Sense(int robot);
  bool Ended() const;
  void Refresh();

  std::shared_ptr<const sim::WorldSpec> world_spec_;
  DuelSpec spec_;
  std::array<DribbleSpec, 2> robot_specs_;  // spec_.dribble with each robot's kind
  DuelEncoding encoding_;
  DuelProtocol protocol_;
  EnvSpec env_spec_;
  std::array<std::string, 2> labels_;
  EpisodeKey key_;
  bool training_ = true;
  std::unique_ptr<sim::World> world_;
  std::vector<std::unique_ptr<Side>> sides_;
  StepOutcome outcome_;
  std::int64_t decision_steps_ = 1, macro_steps_ = 1, max_steps_ = 1;
  std::int64_t decisions_ = 0;
  double return_ = 0.0, final_reward_ = 0.0;
  std::array<double, 2> start_goal_distance_m_{}, goal_distance_m_{};  // ball to goal A, goal B
  std::int64_t contact_sample_steps_ = 1, contact_samples_ = 0, contacts_ = 0;
  bool touching_ = false;
  bool frames_wanted_ = false;
  std::unique_ptr<Snapshot> frame_snapshot_;
  std::unique_ptr<Snapshot> step_snapshot_;
};

}  // namespace headstart::tasks
