#pragma once
// Agents of the dribble task (docs/methods.md, method 2):
//   FsmExpert         the hand-coded behaviour (get behind the ball facing the goal, then walk to
//                     the goal); learns Qhat and chat off-policy from its own transitions.
//   QLearner          epsilon-greedy tabular Q-learning: from scratch (the RL expert and the
//                     scratch baseline) or from Q-values initialised to an expert's Qhat (q-init).
//   ImitativeLearner  its own Q and c(s), acting on lambda Q + (1 - lambda) Qhat with
//                     lambda = c / (1 + c + beta chat) from an immutable expert snapshot.
// Every agent's learned state is its TabularQ (values and visits); schedules are indexed by the
// episode the job sets with SetEpisode, so a restored table continues exactly.

#include <cstdint>
#include <memory>

#include "learn/imitation.hpp"
#include "learn/schedule.hpp"
#include "learn/tabular_q.hpp"
#include "tasks/dribble.hpp"
#include "tasks/dribble_skills.hpp"

namespace headstart::agents {

/// Learning parameters; the schedules are evaluated at the episode index.
struct DribbleLearningParams {
  double gamma = 0.95;
  learn::StepRule step_rule = learn::StepRule::kConstant;
  learn::Schedule alpha = learn::Schedule::Constant(0.2);
  learn::Schedule epsilon = learn::Schedule::Linear(0.3, 0.05, 200);
};

/// The shared part: a TabularQ learned by Q-learning, an episode index and a greedy switch.
class TabularDribbleAgent : public tasks::DribbleAgent {
 public:
  TabularDribbleAgent(learn::TabularQ table, DribbleLearningParams params);

  void Learn(const tasks::DribbleTransition& transition) override;
  /// Episode index for the schedules (set before each episode).
  void SetEpisode(std::int64_t episode) { episode_ = episode; }
  /// Greedy: no exploration (evaluation episodes; the job then also does not learn).
  void SetGreedy(bool greedy) { greedy_ = greedy; }
  double Epsilon() const;

  const learn::TabularQ& table() const { return table_; }
  /// Replaces the table (checkpoint restore); throws InputError on a shape mismatch.
  void SetTable(learn::TabularQ table);

 protected:
  learn::TabularQ table_;
  DribbleLearningParams params_;
  learn::ActionMask all_;
  std::int64_t episode_ = 0;
  bool greedy_ = false;
};

/// The hand-coded expert. With probability `explore` (when not greedy) it takes a uniform action
/// instead, so that its off-policy Qhat also rates the actions it would not take.
class FsmExpert final : public TabularDribbleAgent {
 public:
  FsmExpert(const tasks::DribbleSpec& spec, int states, DribbleLearningParams params, double explore,
            tasks::DribbleSkillParams skills = {});
  void BeginEpisode() override { dribbling_ = false; }
  int Act(int state, const tasks::DribbleObservation& observation, RandomStream& random) override;
  /// The behaviour's own choice, without exploration (advances the dribbling mode).
  int Choose(const tasks::DribbleObservation& observation);

 private:
  tasks::DribbleActionSet action_set_;
  double explore_;
  tasks::DribbleSkillParams skills_;
  bool dribbling_ = false;
};

/// Epsilon-greedy Q-learning on its own table.
class QLearner final : public TabularDribbleAgent {
 public:
  /// From scratch: a table of zeros.
  QLearner(int states, int actions, DribbleLearningParams params);
  /// Q-value initialisation: Q starts as the expert's Qhat, counters at zero.
  QLearner(const learn::ExpertSnapshot& expert, DribbleLearningParams params);
  int Act(int state, const tasks::DribbleObservation& observation, RandomStream& random) override;
};

/// The imitative learner; the expert snapshot is shared with other learners and never changed.
class ImitativeLearner final : public TabularDribbleAgent {
 public:
  /// Throws InputError for a null expert or beta outside [0, 1].
  ImitativeLearner(std::shared_ptr<const learn::ExpertSnapshot> expert, double beta,
                   DribbleLearningParams params);
  int Act(int state, const tasks::DribbleObservation& observation, RandomStream& random) override;
  double LastExpertWeight() const override { return last_expert_weight_; }
  const learn::ImitativePolicy& policy() const { return policy_; }

 private:
  learn::ImitativePolicy policy_;
  double last_expert_weight_ = 0.0;
};

}  // namespace headstart::agents
