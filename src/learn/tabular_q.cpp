#include "learn/tabular_q.hpp"

#include <string>
#include <utility>

#include "core/error.hpp"

namespace headstart::learn {
namespace {

void CheckCounts(const std::vector<std::int64_t>& counts, std::size_t expected, const char* what) {
  if (counts.size() != expected) {
    throw InputError(std::string("tabular Q: ") + what + " has " + std::to_string(counts.size()) +
                     " entries, expected " + std::to_string(expected));
  }
  for (const std::int64_t count : counts) {
    if (count < 0) throw InputError(std::string("tabular Q: negative count in ") + what);
  }
}

void CheckIndex(int index, Eigen::Index count, const char* what) {
  if (index < 0 || index >= count) {
    throw InternalError(std::string("tabular Q: ") + what + " " + std::to_string(index) +
                        " out of range [0, " + std::to_string(count) + ")");
  }
}

}  // namespace

TabularQ::TabularQ(int states, int actions, double initial_value) {
  if (states < 1 || actions < 1) {
    throw InternalError("tabular Q: need at least one state and one action, got " +
                        std::to_string(states) + " x " + std::to_string(actions));
  }
  values_ = MatX::Constant(states, actions, initial_value);
  state_visits_.assign(static_cast<std::size_t>(states), 0);
  pair_visits_.assign(static_cast<std::size_t>(states) * static_cast<std::size_t>(actions), 0);
}

TabularQ::TabularQ(MatX values, std::vector<std::int64_t> state_visits,
                   std::vector<std::int64_t> pair_visits)
    : values_(std::move(values)),
      state_visits_(std::move(state_visits)),
      pair_visits_(std::move(pair_visits)) {
  if (values_.rows() < 1 || values_.cols() < 1) {
    throw InputError("tabular Q: need at least one state and one action");
  }
  const auto states = static_cast<std::size_t>(values_.rows());
  CheckCounts(state_visits_, states, "state_visits");
  CheckCounts(pair_visits_, states * static_cast<std::size_t>(values_.cols()), "pair_visits");
}

TabularQ TabularQ::InitialisedFrom(const MatX& values) {
  TabularQ table(static_cast<int>(values.rows()), static_cast<int>(values.cols()));
  table.values_ = values;
  return table;
}

void TabularQ::CheckState(int state) const { CheckIndex(state, values_.rows(), "state"); }
void TabularQ::CheckAction(int action) const { CheckIndex(action, values_.cols(), "action"); }

std::size_t TabularQ::PairIndex(int state, int action) const {
  return static_cast<std::size_t>(state) * static_cast<std::size_t>(values_.cols()) +
         static_cast<std::size_t>(action);
}

double TabularQ::Value(int state, int action) const {
  CheckState(state);
  CheckAction(action);
  return values_(state, action);
}

VecX TabularQ::Values(int state) const {
  CheckState(state);
  return values_.row(state).transpose();
}

double TabularQ::MaxValue(int state, const ActionMask& allowed) const {
  return values_(state, ArgMax(state, allowed));
}

int TabularQ::ArgMax(int state, const ActionMask& allowed) const {
  CheckState(state);
  CheckMask(allowed, values_.cols());
  int best = -1;
  for (int a = 0; a < values_.cols(); ++a) {
    if (allowed[static_cast<std::size_t>(a)] &&
        (best < 0 || values_(state, a) > values_(state, best))) {
      best = a;
    }
  }
  return best;
}

double TabularQ::Update(int state, int action, double reward, int next_state,
                        const ActionMask& next_allowed, bool terminal,
                        const QLearningParams& params) {
  CheckState(state);
  CheckAction(action);
  double target = reward;
  if (!terminal) target += params.gamma * MaxValue(next_state, next_allowed);
  ++state_visits_[static_cast<std::size_t>(state)];
  const std::int64_t count = ++pair_visits_[PairIndex(state, action)];
  const double alpha =
      params.step_rule == StepRule::kInverseCount ? 1.0 / static_cast<double>(count) : params.alpha;
  const double error = target - values_(state, action);
  values_(state, action) += alpha * error;
  return error;
}

std::int64_t TabularQ::StateVisits(int state) const {
  CheckState(state);
  return state_visits_[static_cast<std::size_t>(state)];
}

std::int64_t TabularQ::PairVisits(int state, int action) const {
  CheckState(state);
  CheckAction(action);
  return pair_visits_[PairIndex(state, action)];
}

void TabularQ::SetValues(const MatX& values) {
  if (values.rows() != values_.rows() || values.cols() != values_.cols()) {
    throw InternalError("tabular Q: values are " + std::to_string(values.rows()) + " x " +
                        std::to_string(values.cols()) + ", expected " +
                        std::to_string(values_.rows()) + " x " + std::to_string(values_.cols()));
  }
  values_ = values;
}

ExpertSnapshot::ExpertSnapshot(MatX values, std::vector<std::int64_t> state_visits)
    : values_(std::move(values)), state_visits_(std::move(state_visits)) {
  if (values_.rows() < 1 || values_.cols() < 1) {
    throw InputError("expert snapshot: need at least one state and one action");
  }
  CheckCounts(state_visits_, static_cast<std::size_t>(values_.rows()), "expert state_visits");
}

std::shared_ptr<const ExpertSnapshot> ExpertSnapshot::From(const TabularQ& expert) {
  return std::make_shared<const ExpertSnapshot>(expert.values(), expert.state_visits());
}

double ExpertSnapshot::Value(int state, int action) const {
  CheckIndex(state, values_.rows(), "expert state");
  CheckIndex(action, values_.cols(), "expert action");
  return values_(state, action);
}

std::int64_t ExpertSnapshot::StateVisits(int state) const {
  CheckIndex(state, values_.rows(), "expert state");
  return state_visits_[static_cast<std::size_t>(state)];
}

}  // namespace headstart::learn
