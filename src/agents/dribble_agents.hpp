#pragma once
// Agents of the dribble task (docs/methods.md, method 2):
//   FsmExpert         the hand-coded behaviour (get behind the ball facing the goal, then walk to
//                     the goal); learns Qhat (Q^FSM, or off-policy Q: FsmValues) and chat from
//                     its own transitions.
//   QLearner          epsilon-greedy tabular Q-learning: from scratch (the RL expert and the
//                     scratch baseline) or from Q-values initialised to an expert's Qhat (q-init).
//   ImitativeLearner  its own Q and c(s), acting on lambda Q + (1 - lambda) Qhat with
//                     lambda = c / (1 + c + beta chat) from an immutable expert snapshot.
// Every agent's learned state is its TabularQ (values and visits); schedules are indexed by the
// episode the job sets with SetEpisode, so a restored table continues exactly.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "learn/imitation.hpp"
#include "learn/schedule.hpp"
#include "learn/tabular_q.hpp"
#include "tasks/dribble.hpp"
#include "tasks/dribble_skills.hpp"

namespace headstart::agents {

/// The dribble agents of a job (config dribble.agents): experts fsm and rl, learners scratch, qinit
/// and imitative.
enum class DribbleAgentKind { kFsm, kRl, kScratch, kQInit, kImitative };
/// "fsm", "rl", "scratch", "qinit", "imitative"; Parse throws InputError naming the allowed ones.
DribbleAgentKind ParseDribbleAgentKind(const std::string& name);
std::string DribbleAgentName(DribbleAgentKind kind);
const std::vector<std::string>& DribbleAgentNames();
/// Experts learn on their own and hand their table to learners.
inline bool IsExpert(DribbleAgentKind kind) {
  return kind == DribbleAgentKind::kFsm || kind == DribbleAgentKind::kRl;
}

/// Who plays an episode of a tabular agent: its own policy, the greedy policy of its table (what
/// it hands a learner as Qhat), or uniform random actions (the baseline an expert is measured
/// against).
enum class DribblePlay { kOwn, kTableGreedy, kUniform };

/// What the FSM expert's table holds (config dribble.fsm_values): on_policy, Q^FSM(s, a), the
/// value of taking a and then following the FSM (the target bootstraps on the FSM's own choice in
/// s', so exploration only widens coverage); off_policy, Q*(s, a) learned by Q-learning from the
/// FSM's exploratory play (the target bootstraps on max Q(s', .)).
enum class FsmValues { kOnPolicy, kOffPolicy };
/// "on_policy" | "off_policy"; throws InputError naming the allowed ones.
FsmValues ParseFsmValues(const std::string& name);

/// Learning parameters; the schedules are evaluated at the episode index.
struct DribbleLearningParams {
  double gamma = 0.95;
  learn::StepRule step_rule = learn::StepRule::kConstant;
  learn::Schedule alpha = learn::Schedule::Constant(0.2);
  learn::Schedule epsilon = learn::Schedule::Linear(0.3, 0.05, 200);
};

/// The shared part: a TabularQ learned by Q-learning, an episode index and a greedy switch. As an
/// Agent of tasks::DribbleEnv it reads the observation's state index (and, for hand-coded
/// behaviours, its raw values) and adds expert_weight_mean (mean 1 - lambda of its decisions, 0
/// for non-imitative agents) to the episode's columns.
class TabularDribbleAgent : public tasks::Agent {
 public:
  TabularDribbleAgent(learn::TabularQ table, DribbleLearningParams params);

  /// Picks an action index for a state; the observation is there for hand-coded behaviours.
  virtual int Decide(int state, const tasks::DribbleObservation& observation,
                     RandomStream& random) = 0;
  /// One Q-learning step (the target's max over every action).
  void Learn(const tasks::DribbleTransition& transition);
  /// 1 - lambda of the last decision for imitative agents, 0 for the others.
  virtual double LastExpertWeight() const { return 0.0; }

  // The step interface (tasks/env.hpp).
  void BeginEpisode(const tasks::EpisodeKey& key) override;
  tasks::Action Act(const tasks::Observation& observation, RandomStream& random) override;
  void Learn(const tasks::Transition& transition) override;
  void EndEpisode(tasks::Columns& columns) override;
  void Describe(tasks::AgentExtras& extras) const override;

  /// Episode index for the schedules (set before each episode).
  void SetEpisode(std::int64_t episode) { episode_ = episode; }
  /// Greedy: no exploration (evaluation episodes; the job then also does not learn).
  void SetGreedy(bool greedy) { greedy_ = greedy; }
  /// Who acts in the following episodes (kOwn unless an evaluation pass says otherwise).
  void SetPlay(DribblePlay play) { play_ = play; }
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
  DribblePlay play_ = DribblePlay::kOwn;

  /// One step whose target maximises over `next_allowed` only (all_ for Q-learning).
  void LearnTowards(const tasks::DribbleTransition& transition,
                    const learn::ActionMask& next_allowed);

 private:
  /// Hand-coded behaviours reset their mode here (before every episode).
  virtual void ResetMode() {}
  double expert_weight_sum_ = 0.0;  // the current episode's
  std::int64_t decisions_ = 0;
  int last_state_ = -1;
};

/// The hand-coded expert. With probability `explore` (when not greedy) it takes a uniform action
/// instead, so that its Qhat also rates the actions it would not take.
class FsmExpert final : public TabularDribbleAgent {
 public:
  FsmExpert(const tasks::DribbleSpec& spec, int states, DribbleLearningParams params,
            double explore, FsmValues values, tasks::DribbleSkillParams skills = {});
  int Decide(int state, const tasks::DribbleObservation& observation,
             RandomStream& random) override;
  /// The behaviour's own choice, without exploration (advances the dribbling mode).
  int Choose(const tasks::DribbleObservation& observation);
  /// What Choose would return for the observation, without advancing the mode.
  int ChoiceAt(const tasks::DribbleObservation& observation) const;
  /// On-policy values bootstrap on ChoiceAt(the next observation); off-policy on max Q.
  void Learn(const tasks::Transition& transition) override;
  using TabularDribbleAgent::Learn;

 private:
  bool NextMode(const tasks::DribbleObservation& observation) const;
  int ActionIn(bool dribbling, const tasks::DribbleObservation& observation) const;

  tasks::DribbleActionSet action_set_;
  double explore_;
  FsmValues values_;
  tasks::DribbleSkillParams skills_;
  bool dribbling_ = false;
  learn::ActionMask next_only_;  // Learn's one-action mask, kept to reuse its storage
  void ResetMode() override { dribbling_ = false; }
};

/// Epsilon-greedy Q-learning on its own table.
class QLearner final : public TabularDribbleAgent {
 public:
  /// From scratch: a table of zeros.
  QLearner(int states, int actions, DribbleLearningParams params);
  /// Q-value initialisation: Q starts as the expert's Qhat, counters at zero.
  QLearner(const learn::ExpertSnapshot& expert, DribbleLearningParams params);
  int Decide(int state, const tasks::DribbleObservation& observation,
             RandomStream& random) override;
};

/// The imitative learner; the expert snapshot is shared with other learners and never changed.
class ImitativeLearner final : public TabularDribbleAgent {
 public:
  /// Throws InputError for a null expert or beta outside [0, 1].
  ImitativeLearner(std::shared_ptr<const learn::ExpertSnapshot> expert, double beta,
                   DribbleLearningParams params);
  int Decide(int state, const tasks::DribbleObservation& observation,
             RandomStream& random) override;
  double LastExpertWeight() const override { return last_expert_weight_; }
  const learn::ImitativePolicy& policy() const { return policy_; }

 private:
  learn::ImitativePolicy policy_;
  double last_expert_weight_ = 0.0;
};

}  // namespace headstart::agents
