#pragma once
// The head-actuation agents (docs/methods.md, method 1): Uniform (uniform over Lambda(s), the
// baseline), RL (reward R, softmax or epsilon-greedy exploration while training), Motivated (reward
// M, the Wundt curve of the novelty of a learned transition model) and Combined (R + M - 0.5). The
// learners keep one decoupled Fourier approximator per action for Q and, when motivated, one per
// action and state entry for T'. All act greedily outside training and keep learning. Two
// farm-side baselines that do not learn, Rules and Infogain (head_baselines.hpp), decide from the
// filters (a tasks::HeadBelief) instead of the squashed state.
//
// Inputs: the squashed state in [0, tau]^m, the allowed mask, the localisation reward R after an
// action, and a RandomStream per call. Outputs: the action, and the learned weights.

#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "agents/head_baselines.hpp"
#include "core/geometry.hpp"
#include "core/random.hpp"
#include "learn/action_selection.hpp"
#include "learn/fourier_basis.hpp"
#include "learn/linear_q.hpp"
#include "learn/novelty.hpp"
#include "learn/wundt.hpp"
#include "tasks/env.hpp"

namespace headstart::agents {

enum class HeadAgentKind { kUniform, kRl, kMotivated, kCombined, kRules, kInfogain };
/// "uniform", "rl", "motivated", "combined", "rules", "infogain"; Parse throws InputError naming
/// the allowed ones.
HeadAgentKind ParseHeadAgentKind(const std::string& name);
std::string HeadAgentName(HeadAgentKind kind);
const std::vector<std::string>& HeadAgentNames();

struct HeadAgentParams {
  HeadAgentKind kind = HeadAgentKind::kRl;
  int state_dims = 10;
  int actions = 5;
  double tau = 10.0;
  int order = 30;  // Fourier order k
  learn::FourierSet basis = learn::FourierSet::kDecoupled;
  double alpha = 0.01;          // Q step size (scaled per feature by 1/||c||)
  double gamma = 0.5;           // discount
  double novelty_alpha = 0.01;  // T' step size
  // Exploration of the RL agent while training (the paper: softmax; epsilon-greedy also tried).
  learn::SelectionRule rl_training = {learn::SelectionRule::Kind::kSoftmax,
                                      learn::Schedule::Constant(0.05)};
  learn::WundtParams wundt;        // the paper's values unless calibrated
  double combined_bias = -0.5;     // Combined reward R + M + bias
  bool calibrate = false;          // set N1, N2 (and rho) from a warm-up's novelty
  int calibration_decisions = 50;  // warm-up decisions (uniform actions, T' learns, Q does not)
  learn::WundtCalibration calibration;
  RulesParams rules;        // the rules baseline's thresholds
  InfogainParams infogain;  // the information-gain baseline's decision length
};

/// Throws InputError naming the parameter (as head.<name>) when a value is out of range.
void ValidateHeadAgentParams(const HeadAgentParams& params);

/// What one learning step saw.
struct HeadLearnStep {
  double reward = 0.0;  // the reward the agent learned from (R, M or R + M - 0.5)
  double novelty = std::numeric_limits<double>::quiet_NaN();     // NaN without a novelty model
  double motivation = std::numeric_limits<double>::quiet_NaN();  // NaN before calibration / none
};

/// A head agent is an Agent of the head task (tasks::HeadEnv): Act chooses (greedy unless
/// training, see SetTraining), Learn learns, EndEpisode adds mean_novelty and mean_motivation.
class HeadAgent final : public tasks::Agent {
 public:
  /// Throws InputError like ValidateHeadAgentParams.
  explicit HeadAgent(const HeadAgentParams& params);

  /// Chooses among the allowed actions. Greedy (ties broken uniformly) unless training the RL
  /// agent, uniform for Uniform and during the calibration warm-up.
  int Choose(const VecX& state, const learn::ActionMask& allowed, bool training,
             RandomStream& random);
  /// The same, with the filters' belief that Rules and Infogain decide from (the learners ignore
  /// it). The overload without a belief is an internal error for those two.
  int Choose(const VecX& state, const tasks::HeadBelief& belief, const learn::ActionMask& allowed,
             bool training, RandomStream& random);

  /// Learns from one transition with environmental reward R (eq. 2) and returns what it used.
  HeadLearnStep Learn(const VecX& state, int action, double localisation_reward,
                      const VecX& next_state, const learn::ActionMask& next_allowed);

  // The step interface (tasks/env.hpp).
  void SetTraining(bool training) { training_ = training; }
  /// Where Act reads the filters' belief from (Rules and Infogain need one; the learners ignore
  /// it).
  void SetBeliefSource(std::function<tasks::HeadBelief()> source) {
    belief_source_ = std::move(source);
  }
  void BeginEpisode(const tasks::EpisodeKey& key) override;
  tasks::Action Act(const tasks::Observation& observation, RandomStream& random) override;
  void Learn(const tasks::Transition& transition) override;
  void EndEpisode(tasks::Columns& columns) override;
  void Describe(tasks::AgentExtras& extras) const override;

  HeadAgentKind kind() const { return params_.kind; }
  const HeadAgentParams& params() const { return params_; }
  bool learns() const { return params_.kind != HeadAgentKind::kUniform && !reads_filters(); }
  /// Rules and Infogain: farm-side baselines that decide from the filters (not exportable).
  bool reads_filters() const {
    return params_.kind == HeadAgentKind::kRules || params_.kind == HeadAgentKind::kInfogain;
  }
  bool motivated() const {
    return params_.kind == HeadAgentKind::kMotivated || params_.kind == HeadAgentKind::kCombined;
  }
  /// True while the calibration warm-up runs (motivated agents with calibrate only).
  bool warming_up() const;
  /// The Wundt parameters in use (the calibrated ones once the warm-up is over).
  const learn::WundtParams& wundt() const { return wundt_; }
  bool calibrated() const { return calibrated_; }
  /// Novelty values the warm-up collected for calibration.
  const std::vector<double>& calibration_sample() const { return sample_; }
  std::int64_t decisions() const { return decisions_; }

  const learn::FourierBasis& basis() const { return basis_; }
  /// Q weights [action, feature]; empty for Uniform.
  MatX q_weights() const;
  /// T' weights [action * dims + i, feature]; empty without a novelty model.
  MatX novelty_weights() const;

  /// The learned state as named matrices, and back (throws InputError when shapes do not fit).
  void Save(std::vector<std::pair<std::string, MatX>>& matrices) const;
  void Load(const std::vector<std::pair<std::string, MatX>>& matrices);

 private:
  void Calibrate();

  HeadAgentParams params_;
  learn::FourierBasis basis_;
  std::optional<learn::LinearQ> q_;
  std::optional<learn::NoveltyModel> novelty_;
  learn::WundtParams wundt_;
  bool calibrated_ = false;
  std::vector<double> sample_;
  std::int64_t decisions_ = 0;  // learning steps taken (also the training step count)
  VecX phi_, next_phi_, values_;
  // The current episode (step interface).
  bool training_ = true;
  std::function<tasks::HeadBelief()> belief_source_;
  double novelty_sum_ = 0.0, motivation_sum_ = 0.0;
  std::vector<double> episode_novelties_;  // this episode's, for its quantile columns
  int novelty_count_ = 0, motivation_count_ = 0;
  HeadLearnStep last_;
  VecX last_state_;
};

}  // namespace headstart::agents
