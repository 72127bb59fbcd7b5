#include "learn/offline_q.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "core/error.hpp"

namespace headstart::learn {
namespace {

// The empirical model of one demonstrated (s, a).
struct PairModel {
  int state = 0;
  int action = 0;
  double mean_reward = 0.0;
  std::vector<std::pair<int, double>> successors;  // (s', Phat(s'|s,a)), by s'
};

}  // namespace

OfflineQResult OfflineQLearning(int states, int actions, std::span<const Transition> transitions,
                                const OfflineQParams& params) {
  if (states < 1 || actions < 1) {
    throw InputError("offline Q-learning: needs at least one state and one action");
  }
  if (!(params.gamma >= 0.0 && params.gamma <= 1.0)) {
    throw InputError("offline Q-learning: gamma must be in [0, 1]");
  }
  if (!(params.tolerance > 0.0) || !std::isfinite(params.unvisited_value)) {
    throw InputError("offline Q-learning: tolerance must be positive and unvisited_value finite");
  }
  OfflineQResult result;
  result.state_visits.assign(static_cast<std::size_t>(states), 0);
  result.pair_visits.assign(static_cast<std::size_t>(states) * static_cast<std::size_t>(actions),
                            0);
  // Sums per pair, in state-major order so the sweeps add in a fixed order.
  std::map<std::pair<int, int>, std::pair<double, std::map<int, std::int64_t>>> sums;
  for (std::size_t i = 0; i < transitions.size(); ++i) {
    const Transition& t = transitions[i];
    const auto bad = [&](const std::string& what) {
      throw InputError("offline Q-learning: transition " + std::to_string(i) + ": " + what);
    };
    if (t.state < 0 || t.state >= states) bad("state " + std::to_string(t.state) + " out of range");
    if (t.action < 0 || t.action >= actions)
      bad("action " + std::to_string(t.action) + " out of range");
    if (!t.terminal && (t.next_state < 0 || t.next_state >= states))
      bad("next state " + std::to_string(t.next_state) + " out of range");
    if (!std::isfinite(t.reward)) bad("reward is not finite");
    ++result.state_visits[static_cast<std::size_t>(t.state)];
    ++result.pair_visits[static_cast<std::size_t>(t.state) * static_cast<std::size_t>(actions) +
                         static_cast<std::size_t>(t.action)];
    auto& [reward_sum, next] = sums[{t.state, t.action}];
    reward_sum += t.reward;
    if (!t.terminal) ++next[t.next_state];
  }
  std::vector<PairModel> model;
  for (const auto& [pair, sum] : sums) {
    PairModel m;
    m.state = pair.first;
    m.action = pair.second;
    const auto n = static_cast<double>(result.pair_visits[static_cast<std::size_t>(pair.first) *
                                                              static_cast<std::size_t>(actions) +
                                                          static_cast<std::size_t>(pair.second)]);
    m.mean_reward = sum.first / n;
    for (const auto& [next, count] : sum.second)
      m.successors.emplace_back(next, static_cast<double>(count) / n);
    model.push_back(std::move(m));
  }

  MatX q = MatX::Constant(states, actions, params.unvisited_value);
  VecX v(states);
  for (;;) {
    // V_k over demonstrated actions only.
    v.setConstant(params.unvisited_value);
    std::vector<bool> seen(static_cast<std::size_t>(states), false);
    for (const PairModel& m : model) {
      const double value = q(m.state, m.action);
      if (!seen[static_cast<std::size_t>(m.state)] || value > v(m.state)) v(m.state) = value;
      seen[static_cast<std::size_t>(m.state)] = true;
    }
    double largest = 0.0;
    for (const PairModel& m : model) {
      double backup = m.mean_reward;
      for (const auto& [next, p] : m.successors) backup += params.gamma * p * v(next);
      largest = std::max(largest, std::abs(backup - q(m.state, m.action)));
      q(m.state, m.action) = backup;  // reads only v, so the sweep stays synchronous
    }
    ++result.sweeps;
    result.largest_change = largest;
    if (!std::isfinite(largest)) {
      throw InputError(
          "offline Q-learning: the values diverged (gamma = " + std::to_string(params.gamma) + ")");
    }
    if (largest < params.tolerance) break;
    if (result.sweeps >= params.max_sweeps) {
      throw InputError("offline Q-learning: no convergence within " +
                       std::to_string(params.max_sweeps) + " sweeps (largest change " +
                       std::to_string(largest) + "; gamma = " + std::to_string(params.gamma) +
                       " with a cycle in the transitions never settles)");
    }
  }
  result.values = std::move(q);
  return result;
}

}  // namespace headstart::learn
