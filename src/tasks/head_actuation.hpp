#pragma once
// The head-actuation MDP (docs/methods.md, method 1) on the humanoid world, and HeadEnv, the task
// behind the step interface (tasks/env.hpp). An action is an object to
// look at (posts 1..4, the ball); taking it turns the head to where the filters predict the object
// and scans that region for a fixed time or until the object is seen. The state is 10-D, squashed
// into [0, tau]; the reward is eq. 2 of the filter variances after the action.
//
// Inputs: a shared WorldSpec, HeadTaskParams, an episode start. Outputs: the state vector, the
// allowed mask Lambda(s), the reward, and per-episode measurements. Every random draw comes from
// the world seed passed in (camera and odometry noise); the task itself draws nothing.

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/field.hpp"
#include "core/geometry.hpp"
#include "core/random.hpp"
#include "learn/action_selection.hpp"
#include "learn/state_encoding.hpp"
#include "perception/ball_filter.hpp"
#include "perception/localisation_reward.hpp"
#include "perception/pose_filter.hpp"
#include "sim/world.hpp"
#include "tasks/env.hpp"
#include "tasks/episode.hpp"

namespace headstart::tasks {

inline constexpr int kHeadStateDims = 10;
inline constexpr int kHeadActions = kLookTargetCount;  // post 1..4, ball

/// Parameters of the MDP: squashing of the state entries, the scan, filters and reward weights.
/// Defaults are documented in head_actuation.cpp and in the config help (head.*).
struct HeadTaskParams {
  double tau = 10.0;                 // state domain [0, tau]
  double goal_distance_a = 1.0;      // sigmoid slope, 1/m
  double goal_distance_b = 3.0;      // sigmoid centre, m
  double robot_uncertainty_a = 0.5;  // growth rate of c_r(s_x^2+s_y^2)+c_phi s_phi^2
  double ball_distance_a = 0.4;      // growth rate, 1/m
  double ball_uncertainty_a = 0.5;   // growth rate of c_b(s_bx^2+s_by^2)
  double priority_cp = 0.5;          // c_p of tau(1 - exp(-c_p t / c)), rad/s
  double scan_seconds = 3.5;         // longest scan after the head reached the region, s
  double scan_speed_radps = 1.5;     // sweep speed (below the camera's blur threshold)
  double scan_sigmas = 2.0;          // scan half-width in predicted bearing sigmas
  double lost_bearing_sigma_rad =
      1.0;  // above this bearing sigma the whole reachable view is scanned
  double pan_limit_rad = DegToRad(135.0);  // Lambda(s): the KidSize rule's head limits
  double tilt_limit_rad = DegToRad(90.0);
  double decision_pause_seconds =
      0.0;                        // extra time between decisions (the robot does other things)
  bool opponent_present = false;  // build the RoboSapien too (it walks at the ball)
  perception::UncertaintyWeights weights;
  perception::PoseFilterParams pose_filter;
  perception::BallFilterParams ball_filter;
};

/// Throws InputError naming the parameter (as head.<name>) when a value is out of range.
void ValidateHeadTaskParams(const HeadTaskParams& params);

/// Names of the state dimensions, in order (also the encoding text's names).
const std::vector<std::string>& HeadStateNames();
/// Names of the actions ("post1".."post4", "ball").
const std::vector<std::string>& HeadActionNames();

/// The squashing of the 10 raw state entries. The priorities are growth encoders of t / c with
/// a = c_p: tau(1 - exp(-c_p t / c)), raw 0 (priority 0) when the object is in view.
learn::ContinuousEncoding HeadStateEncoding(const HeadTaskParams& params);

/// Lambda(s): objects whose predicted body-frame bearing lies within the pan limit, from the pose
/// estimate (ground objects never need more than the 90 deg tilt limit). A lost robot (or an
/// unknown ball) may reach everything it does not know about. Never empty: if nothing is reachable,
/// the object with the smallest |bearing| is allowed.
learn::ActionMask ReachableObjects(const FieldSpec& field, const Pose2& pose_estimate,
                                   bool pose_lost, const Vec2& ball_estimate, bool ball_known,
                                   double pan_limit_rad);

/// Eq. 2 of the filters' variances (perception::LocalisationReward).
double HeadReward(const perception::UncertaintyWeights& weights,
                  const perception::PoseVariances& pose, const perception::BallVariances& ball);

enum class HeadPhase { kSoccer, kFixed, kTest };
std::string HeadPhaseName(HeadPhase phase);  // soccer | fixed | test

/// Where an episode starts and what the robot believes there.
struct HeadEpisodeStart {
  HeadPhase phase = HeadPhase::kSoccer;
  Pose2 robot;          // true pose
  Vec2 ball{0.0, 0.0};  // true ball position (at rest)
  Pose2 opponent{1.0, 1.0, kPi};
  bool start_lost = false;  // kidnapped: the pose filter starts lost and the ball unseen
};

/// A soccer-play or fixed-position start from (run seed, seed index, episode) only, so all agents
/// of a seed see the same starts. Soccer starts are localised (prior around the true pose, ball
/// known); fixed-position starts are carried there (lost, ball unseen), as the robot was
/// repositioned.
HeadEpisodeStart DrawHeadStart(const FieldSpec& field, HeadPhase phase, std::uint64_t run_seed,
                               std::int64_t seed_index, std::int64_t episode);

/// The kidnapped-robot test's positions (robot pose and ball), from (run seed, seed index) only:
/// every agent of a seed gets the same `count` positions.
std::vector<HeadEpisodeStart> KidnappedPositions(const FieldSpec& field, std::uint64_t run_seed,
                                                 std::int64_t seed_index, int count);

/// Figures of one episode for the episodes table.
struct HeadEpisodeStats {
  double pose_error_m = 0.0;  // mean over decisions of |estimate - truth| after the action
  double heading_error_rad = 0.0;
  double ball_error_m = 0.0;
  int filter_resets = 0;  // pose filter lost-resets + UKF numerical resets + ball reinits
  int handoffs = 0;       // grid-to-UKF hand-offs (relocalisations)
  std::array<int, kHeadActions> chosen{};  // actions chosen per object
  int seen_target = 0;                     // actions that ended by seeing their object
  int full_scans = 0;                      // actions that scanned the whole reachable view
  double walked_m = 0.0;
  bool diverged = false;
  double sim_seconds = 0.0;
  std::int64_t physics_steps = 0;
};

/// What a model-based head agent (the farm-side baselines) reads before a decision: the robot's
/// filters through their public interface, its camera model and what the task tracks about the
/// head; never the world or its ground truth. Valid while the episode it came from lives.
struct HeadBelief {
  const FieldSpec* field = nullptr;
  const perception::PoseFilter* pose_filter = nullptr;
  const perception::BallFilter* ball_filter = nullptr;
  const sim::CameraModel* camera = nullptr;
  perception::UncertaintyWeights weights;
  double pan_limit_rad = DegToRad(135.0);
  std::array<double, kHeadActions> unseen_s{};  // since each object was last identified, s
  std::array<double, kHeadActions>
      head_turn_rad{};  // pan/tilt distance to look at it (c of the priority)
  std::array<double, kHeadActions> travel_s{};  // time the head servos need for that turn
};

/// One episode in a fresh world: state, Lambda, reward, and the look-at action.
class HeadEpisode {
 public:
  /// Builds the world and the filters. world_seed drives camera and odometry noise. Throws
  /// InputError on invalid params.
  HeadEpisode(std::shared_ptr<const sim::WorldSpec> world, const HeadTaskParams& params,
              const HeadEpisodeStart& start, std::uint64_t world_seed);
  ~HeadEpisode();
  HeadEpisode(const HeadEpisode&) = delete;
  HeadEpisode& operator=(const HeadEpisode&) = delete;

  /// The squashed state in [0, tau]^10 and the raw values it was computed from.
  const VecX& state() const { return state_; }
  const std::array<double, kHeadStateDims>& raw_state() const { return raw_; }
  const learn::ActionMask& allowed() const { return allowed_; }
  /// Eq. 2 of the current filter variances.
  double reward() const;

  /// Looks at `action` (must be allowed): turns the head, scans, updates the filters, then
  /// recomputes state and Lambda. Returns the reward after the action.
  double Act(int action);

  const HeadEpisodeStats& stats() const { return stats_; }
  const perception::PoseFilter& pose_filter() const { return pose_filter_; }
  const perception::BallFilter& ball_filter() const { return ball_filter_; }
  const sim::World& world() const { return *world_; }
  /// The world, for hooking recorders to its steps (WatchPhysicsSteps in tasks/snapshot.hpp).
  sim::World& world_to_watch() { return *world_; }
  /// The belief a model-based agent decides from (see HeadBelief).
  HeadBelief belief() const;
  const CameraFrame& last_frame() const { return last_frame_; }
  /// Called after every camera frame (recorders); empty: nothing is called.
  void SetFrameHook(std::function<void()> hook) { frame_hook_ = std::move(hook); }

 private:
  struct LookTarget {
    double pan = 0.0, tilt = 0.0;  // head angles that centre the object
    double bearing_sigma = 0.0;    // predicted bearing uncertainty
    bool known = true;             // false: scan the whole reachable view
  };
  LookTarget Predict(int object) const;
  void Frame();                      // one camera period of physics, odometry, capture, filters
  bool FrameSees(int object) const;  // did the last frame see the object?
  void Refresh();                    // state, Lambda from the filters
  double HeadRotationTo(int object) const;
  bool InView(int object) const;

  std::shared_ptr<const sim::WorldSpec> spec_;
  HeadTaskParams params_;
  HeadPhase phase_;
  std::unique_ptr<sim::World> world_;
  perception::PoseFilter pose_filter_;
  perception::BallFilter ball_filter_;
  learn::ContinuousEncoding encoding_;
  int steps_per_frame_ = 8;
  double frame_seconds_ = 0.0;
  double camera_height_m_ = 0.45;
  std::array<double, kHeadActions> last_seen_s_{};
  std::array<bool, kHeadActions> seen_last_frame_{};
  RandomStream kick_rng_;  // soccer play's kicks, from the world seed
  CameraFrame last_frame_;
  VecX state_;
  std::array<double, kHeadStateDims> raw_{};
  learn::ActionMask allowed_;
  HeadEpisodeStats stats_;
  int decisions_ = 0;
  std::function<void()> frame_hook_;
};

/// The method's training and test protocol: soccer-play episodes, then fixed-position episodes,
/// then the kidnapped-robot test positions (config head.*).
struct HeadSchedule {
  std::int64_t soccer_episodes = 5, soccer_decisions = 50;
  std::int64_t fixed_episodes = 25, fixed_decisions = 10;
  std::int64_t test_positions = 15, test_decisions = 20;
  // Fixed-position starts: true, the robot is carried there without being told (pose filter reset
  // wide, like a kidnapping); false, it starts localised (pose prior around the truth, ball seen).
  bool fixed_start_lost = true;
  std::int64_t total() const { return soccer_episodes + fixed_episodes + test_positions; }
  std::int64_t training_episodes() const { return soccer_episodes + fixed_episodes; }
  bool training(std::int64_t episode) const { return episode < training_episodes(); }
  std::int64_t training_decisions() const {
    return soccer_episodes * soccer_decisions + fixed_episodes * fixed_decisions;
  }
};

/// The head task as an Env with one controlled robot (the humanoid, id 0; the opponent, when
/// present, is id 1, then the spec's extra robots). Reset(key) picks the phase from the schedule:
/// soccer and fixed starts drawn from the key, or kidnapped test position episode - training;
/// the world's noise from (run seed, "head-world", seed index, episode). Observations: state is
/// the squashed 10-D state, raw its raw values, allowed Lambda(s). Step(one action): look at an
/// object (HeadEpisode::Act); the reward is eq. 2 after it. Terminal when the physics diverges,
/// truncated after the phase's decisions.
class HeadEnv final : public Env {
 public:
  HeadEnv(std::shared_ptr<const sim::WorldSpec> world_spec, const HeadTaskParams& params,
          const HeadSchedule& schedule);
  ~HeadEnv() override;

  const EnvSpec& spec() const override { return env_spec_; }
  void Reset(const EpisodeKey& key) override;
  void CheckReset(const EpisodeKey& key) const override;
  int controlled() const override { return 1; }
  const Observation& Observe(int agent) const override;
  const StepOutcome& Step(std::span<const Action> actions) override;
  const StepOutcome& outcome() const override { return outcome_; }
  /// Agent columns (mean_novelty, mean_motivation) go after mean_allowed_count; where the ball
  /// ended (ball_final_x_m, ball_final_y_m) comes last.
  EpisodeRecord Finish(const Columns& agent_columns) override;
  const sim::World& world() const override { return episode_->world(); }
  void FillSnapshot(Snapshot& snapshot) const override;

  /// The rewards of the current episode's decisions, in order (the Fig. 2 curves).
  const std::vector<double>& decision_rewards() const { return rewards_; }
  /// The test position of the current episode, -1 in training.
  std::int64_t test_index() const { return test_index_; }
  /// The belief a model-based agent decides from (valid until the next Reset).
  HeadBelief belief() const { return episode_->belief(); }

 private:
  void Refresh();

  std::shared_ptr<const sim::WorldSpec> world_spec_;
  HeadTaskParams params_;
  HeadSchedule schedule_;
  EnvSpec env_spec_;
  EpisodeKey key_;
  std::uint64_t positions_seed_ = 0;
  std::int64_t positions_index_ = -1;
  std::vector<HeadEpisodeStart> positions_;  // the kidnapped test of (run seed, seed index)
  HeadEpisodeStart start_;
  std::int64_t test_index_ = -1;
  std::int64_t budget_ = 0;
  std::unique_ptr<HeadEpisode> episode_;
  Observation observation_;
  StepOutcome outcome_;
  std::vector<double> rewards_;
  int allowed_sum_ = 0;
  std::unique_ptr<Snapshot> frame_snapshot_;
  std::unique_ptr<Snapshot> step_snapshot_;
};

}  // namespace headstart::tasks
