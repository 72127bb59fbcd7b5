#include "agents/dribble_agents.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/error.hpp"

namespace headstart::agents {

const std::vector<std::string>& DribbleAgentNames() {
  static const std::vector<std::string> names = {"fsm", "rl", "scratch", "qinit", "imitative"};
  return names;
}

DribbleAgentKind ParseDribbleAgentKind(const std::string& name) {
  const std::vector<std::string>& names = DribbleAgentNames();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<DribbleAgentKind>(i);
  }
  throw InputError("dribble agent '" + name +
                   "' is unknown: allowed fsm, rl, scratch, qinit, imitative");
}

std::string DribbleAgentName(DribbleAgentKind kind) {
  return DribbleAgentNames()[static_cast<std::size_t>(kind)];
}

FsmValues ParseFsmValues(const std::string& name) {
  if (name == "on_policy") return FsmValues::kOnPolicy;
  if (name == "off_policy") return FsmValues::kOffPolicy;
  throw InputError("dribble.fsm_values = '" + name + "': allowed on_policy, off_policy");
}

TabularDribbleAgent::TabularDribbleAgent(learn::TabularQ table, DribbleLearningParams params)
    : table_(std::move(table)),
      params_(std::move(params)),
      all_(learn::AllowAll(table_.actions())) {
  params_.alpha.Validate();
  params_.epsilon.Validate();
}

double TabularDribbleAgent::Epsilon() const {
  return greedy_ ? 0.0 : params_.epsilon.Value(episode_);
}

void TabularDribbleAgent::Learn(const tasks::DribbleTransition& t) { LearnTowards(t, all_); }

void TabularDribbleAgent::LearnTowards(const tasks::DribbleTransition& t,
                                       const learn::ActionMask& next_allowed) {
  learn::QLearningParams q;
  q.alpha = params_.alpha.Value(episode_);
  q.gamma = params_.gamma;
  q.step_rule = params_.step_rule;
  table_.Update(t.state, t.action, t.reward, t.next_state, next_allowed, t.terminal, q);
}

void TabularDribbleAgent::BeginEpisode(const tasks::EpisodeKey& /*key*/) {
  expert_weight_sum_ = 0.0;
  decisions_ = 0;
  ResetMode();
}

tasks::Action TabularDribbleAgent::Act(const tasks::Observation& observation,
                                       RandomStream& random) {
  tasks::Action action;
  const tasks::DribbleObservation o = tasks::DribbleObservationFromRaw(observation.raw);
  switch (play_) {
    case DribblePlay::kOwn:
      action.index = Decide(observation.state_index, o, random);
      break;
    case DribblePlay::kTableGreedy:
      action.index = table_.ArgMax(observation.state_index, all_);
      break;
    case DribblePlay::kUniform:
      action.index = learn::SelectUniform(all_, random);
      break;
  }
  expert_weight_sum_ += LastExpertWeight();
  ++decisions_;
  last_state_ = observation.state_index;
  return action;
}

void TabularDribbleAgent::Learn(const tasks::Transition& t) {
  Learn(tasks::DribbleTransition{t.before.state_index, t.action.index, t.reward,
                                 t.after.state_index, t.terminal});
}

void TabularDribbleAgent::EndEpisode(tasks::Columns& columns) {
  columns.emplace_back(
      "expert_weight_mean",
      expert_weight_sum_ / static_cast<double>(std::max<std::int64_t>(1, decisions_)));
}

void TabularDribbleAgent::Describe(tasks::AgentExtras& extras) const {
  if (last_state_ >= 0) {
    const VecX q = table_.Values(last_state_);
    extras.q_values.assign(q.data(), q.data() + q.size());
  }
  extras.expert_weight = LastExpertWeight();
}

void TabularDribbleAgent::SetTable(learn::TabularQ table) {
  if (table.states() != table_.states() || table.actions() != table_.actions()) {
    throw InputError("dribble agent: saved table is " + std::to_string(table.states()) + " x " +
                     std::to_string(table.actions()) + ", this job's is " +
                     std::to_string(table_.states()) + " x " + std::to_string(table_.actions()));
  }
  table_ = std::move(table);
}

FsmExpert::FsmExpert(const tasks::DribbleSpec& spec, int states, DribbleLearningParams params,
                     double explore, FsmValues values, tasks::DribbleSkillParams skills)
    : TabularDribbleAgent(
          learn::TabularQ(states, static_cast<int>(tasks::DribbleActionNames(spec).size())),
          std::move(params)),
      action_set_(spec.action_set),
      explore_(explore),
      values_(values),
      skills_(skills) {
  if (!(explore >= 0.0 && explore <= 1.0)) {
    throw InputError("dribble.fsm_explore = " + std::to_string(explore) + ": must be in [0, 1]");
  }
}

bool FsmExpert::NextMode(const tasks::DribbleObservation& o) const {
  // Hysteresis: keep dribbling while the ball stays close and roughly ahead.
  bool dribbling = dribbling_ || tasks::BehindBallFacingGoal(o, skills_);
  if (dribbling && (!o.ball_known() || o.ball_range_m > 1.6 * skills_.near_ball_m ||
                    std::abs(o.ball_bearing_rad) > 2.0 * skills_.aligned_rad)) {
    dribbling = false;
  }
  return dribbling;
}

int FsmExpert::ActionIn(bool dribbling, const tasks::DribbleObservation& o) const {
  if (action_set_ == tasks::DribbleActionSet::kMacro) {
    return static_cast<int>(dribbling ? tasks::Macro::kToGoal : tasks::Macro::kBehindBall);
  }
  return static_cast<int>(dribbling ? tasks::ToGoalStep(o, skills_)
                                    : tasks::BehindBallStep(o, skills_));
}

int FsmExpert::ChoiceAt(const tasks::DribbleObservation& o) const {
  return ActionIn(NextMode(o), o);
}

int FsmExpert::Choose(const tasks::DribbleObservation& o) {
  dribbling_ = NextMode(o);
  return ActionIn(dribbling_, o);
}

void FsmExpert::Learn(const tasks::Transition& t) {
  if (values_ == FsmValues::kOffPolicy) {
    TabularDribbleAgent::Learn(t);
    return;
  }
  // Q^FSM: the only next action the target considers is the one the FSM takes there (a
  // one-action mask turns the max into Q(s', FSM(s'))). Exploration in s' does not enter it. A
  // terminal transition reads no mask.
  const tasks::DribbleTransition step{t.before.state_index, t.action.index, t.reward,
                                      t.after.state_index, t.terminal};
  if (t.terminal) {
    LearnTowards(step, all_);
    return;
  }
  const auto choice =
      static_cast<std::size_t>(ChoiceAt(tasks::DribbleObservationFromRaw(t.after.raw)));
  next_only_.assign(all_.size(), false);  // reused: no allocation per decision
  next_only_[choice] = true;
  LearnTowards(step, next_only_);
}

int FsmExpert::Decide(int /*state*/, const tasks::DribbleObservation& observation,
                      RandomStream& random) {
  const int chosen = Choose(observation);
  if (!greedy_ && random.Bernoulli(explore_)) return learn::SelectUniform(all_, random);
  return chosen;
}

QLearner::QLearner(int states, int actions, DribbleLearningParams params)
    : TabularDribbleAgent(learn::TabularQ(states, actions), std::move(params)) {}

QLearner::QLearner(const learn::ExpertSnapshot& expert, DribbleLearningParams params)
    : TabularDribbleAgent(learn::TabularQ::InitialisedFrom(expert.values()), std::move(params)) {}

int QLearner::Decide(int state, const tasks::DribbleObservation&, RandomStream& random) {
  return learn::SelectEpsilonGreedy(table_.Values(state), all_, Epsilon(), random);
}

ImitativeLearner::ImitativeLearner(std::shared_ptr<const learn::ExpertSnapshot> expert, double beta,
                                   DribbleLearningParams params)
    : TabularDribbleAgent(
          learn::TabularQ(expert ? expert->states() : 1, expert ? expert->actions() : 1),
          std::move(params)),
      policy_(std::move(expert), beta) {}

int ImitativeLearner::Decide(int state, const tasks::DribbleObservation&, RandomStream& random) {
  last_expert_weight_ = 1.0 - policy_.Lambda(table_, state);
  return policy_.Select(table_, state, all_, Epsilon(), random);
}

}  // namespace headstart::agents
