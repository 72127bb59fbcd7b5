#pragma once
// The one step interface of every task, in the spirit of MuJoCo's mj_step and EnvPool's Env:
//
//   env.Reset(key)                      a fresh world and fresh beliefs from (run seed, seed index,
//                                       episode) alone
//   while (!env.done()) {
//     env.Observe(i)                    per controlled robot: the task's state encoding, raw
//                                       features and the allowed actions
//     env.Step(actions)                 one Action per controlled robot: rewards, terminal and
//                                       truncated
//   }
//   env.Finish(agent_columns)           the episode's typed record (one row of the episodes table)
//
// Tasks implement Env (head actuation, dribbling, scripted play). Agents implement Agent and stay
// outside the task: learners and hand-coded behaviours (the dribble FSM, scripted chase/wander)
// alike. RunEpisode (tasks/episode_loop.hpp) is the one loop that drives them; the farm, a Python
// binding (Gymnasium reset/step), a replay re-simulation, a teleop driver or a two-robot duel drive
// the same calls. An optional EpisodeObserver (tasks/snapshot.hpp) sees every decision and, if it
// asks, every camera frame; with none attached nothing is copied.
//
// Determinism: an Env draws only from streams derived from the EpisodeKey (starts, world noise);
// an agent's exploration draws from the RandomStream its caller hands to Act.

#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/geometry.hpp"
#include "core/random.hpp"
#include "learn/action_selection.hpp"
#include "sim/world.hpp"
#include "tasks/episode.hpp"

namespace headstart::tasks {

class EpisodeObserver;
struct Snapshot;

/// Which episode. Every random draw of a task derives from these three (and the task's purpose).
struct EpisodeKey {
  std::uint64_t run_seed = 1;
  std::int64_t seed_index = 0;
  std::int64_t episode = 0;  // the job's episode index (0-based)
};

/// What a task's agents see and choose from; constant over a job.
struct EnvSpec {
  std::vector<std::string> action_names;  // discrete actions in index order (empty: continuous)
  std::vector<std::string> action_value_names;  // continuous actions: meaning of Action::values
  std::vector<std::string> state_names;  // Observation::state, one name per entry (continuous)
  int states = 0;                        // tabular tasks: Observation::state_index < states
  std::vector<std::string> raw_names;    // Observation::raw, one name per entry (units in names)
};

/// One controlled robot's view at a decision.
struct Observation {
  sim::RobotId robot = 0;  // the robot in the world this observation belongs to
  VecX state;              // continuous tasks: the encoded state (e.g. squashed into [0, tau])
  int state_index = -1;    // tabular tasks: the encoded state; -1 elsewhere
  VecX raw;                // the raw values the state is encoded from (hand-coded agents read them)
  learn::ActionMask allowed;  // discrete tasks: Lambda(s), the allowed actions (all if no mask)
};

inline constexpr int kMaxActionValues = 4;

/// One robot's action in one decision.
struct Action {
  int index = -1;                                 // discrete tasks: index into action_names
  std::array<double, kMaxActionValues> values{};  // continuous tasks: action_value_names entries
};

/// What the last Step (or Reset) left.
struct StepOutcome {
  std::vector<double> rewards;  // one per controlled robot
  bool terminal = false;        // the episode ended inside the MDP (goal, ball out, divergence)
  bool truncated = false;       // the episode was cut (time limit, decision budget): bootstrap
  // The physics went non-finite during the step (also terminal): the step's reward and next
  // observation are not the MDP's, so RunEpisode learns nothing from it.
  bool diverged = false;
};

/// Named per-episode figures (EpisodeRecord::measurements), e.g. an agent's mean novelty.
using Columns = std::vector<std::pair<std::string, double>>;

class Env {
 public:
  virtual ~Env() = default;
  virtual const EnvSpec& spec() const = 0;
  /// Starts the episode `key` in a fresh world. Throws InputError for parameters that cannot
  /// make an episode.
  virtual void Reset(const EpisodeKey& key) = 0;
  /// Throws the InputError Reset(key) would for a key this env has no episode for (a head job's
  /// schedule ends), changing nothing; tasks whose episodes never run out accept every key.
  virtual void CheckReset(const EpisodeKey& /*key*/) const {}
  /// Robots the agents control this episode, in the order of Observe and of Step's actions.
  virtual int controlled() const = 0;
  virtual const Observation& Observe(int agent) const = 0;
  /// Applies one action per controlled robot (actions.size() == controlled()) and advances the
  /// world to the next decision or the episode's end.
  virtual const StepOutcome& Step(std::span<const Action> actions) = 0;
  virtual const StepOutcome& outcome() const = 0;
  bool done() const { return outcome().terminal || outcome().truncated; }
  /// The episode's record; the agents' own columns go where the task's table has them.
  virtual EpisodeRecord Finish(const Columns& agent_columns) = 0;
  /// The episode's world (ground truth, for observers and tests); valid after Reset.
  virtual const sim::World& world() const = 0;
  /// Fills the world's state and the task's beliefs (filters, grid) into `snapshot`.
  virtual void FillSnapshot(Snapshot& snapshot) const = 0;
  /// Attaches an observer for the following episodes (nullptr detaches). Not owned.
  void SetObserver(EpisodeObserver* observer) { observer_ = observer; }
  EpisodeObserver* observer() const { return observer_; }

 protected:
  EpisodeObserver* observer_ = nullptr;
};

/// One learning step of one agent.
struct Transition {
  const Observation& before;
  const Action& action;
  double reward = 0.0;
  const Observation& after;
  bool terminal = false;   // no bootstrap from `after`
  bool truncated = false;  // the episode was cut after this step (bootstrap from `after`)
};

/// What the recorder may ask an agent about its last decision; NaN or empty when not known.
struct AgentExtras {
  std::vector<double> q_values;  // per action
  double novelty = std::numeric_limits<double>::quiet_NaN();
  double motivation = std::numeric_limits<double>::quiet_NaN();
  double expert_weight = std::numeric_limits<double>::quiet_NaN();  // 1 - lambda (imitation)
};

/// Drives one controlled robot (one Agent may drive several: Act is called per robot, in order).
class Agent {
 public:
  virtual ~Agent() = default;
  /// Before the first decision of every episode (hand-coded behaviours reset their mode).
  virtual void BeginEpisode(const EpisodeKey& /*key*/) {}
  virtual Action Act(const Observation& observation, RandomStream& random) = 0;
  /// Called after every step when the episode learns.
  virtual void Learn(const Transition& /*transition*/) {}
  /// Adds this agent's per-episode columns (e.g. mean novelty) after the episode's last step.
  virtual void EndEpisode(Columns& /*columns*/) {}
  /// Fills what it knows about its last decision; called only while an observer listens.
  virtual void Describe(AgentExtras& /*extras*/) const {}
};

}  // namespace headstart::tasks
