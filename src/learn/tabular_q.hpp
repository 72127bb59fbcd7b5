#pragma once
// Tabular Q-learning with visit counters, and the immutable expert snapshot (Qhat, chat) that
// imitative learners read. Tables and counters are plain data for checkpoints and results.

#include <cstdint>
#include <memory>
#include <vector>

#include "core/geometry.hpp"
#include "learn/action_selection.hpp"

namespace headstart::learn {

/// Step size of a tabular update.
enum class StepRule {
  kConstant,      // alpha as given
  kInverseCount,  // 1 / n(s, a), n counted including this update (a running average)
};

struct QLearningParams {
  double alpha = 0.1;
  double gamma = 0.9;
  StepRule step_rule = StepRule::kConstant;
};

class TabularQ {
 public:
  /// A table [state, action] filled with initial_value and zero counters. Throws InputError for
  /// states or actions < 1.
  TabularQ(int states, int actions, double initial_value = 0.0);
  /// Restores saved data: values [state, action], state_visits (one per state) and pair_visits
  /// (row-major [state * actions + action]). Throws InputError on shape mismatch or a negative
  /// count.
  TabularQ(MatX values, std::vector<std::int64_t> state_visits,
           std::vector<std::int64_t> pair_visits);
  /// Q-value initialisation: a copy of `values` with zero counters (the paper's baseline).
  static TabularQ InitialisedFrom(const MatX& values);

  int states() const { return static_cast<int>(values_.rows()); }
  int actions() const { return static_cast<int>(values_.cols()); }

  double Value(int state, int action) const;
  /// The row Q(s, .) as a vector.
  VecX Values(int state) const;
  double MaxValue(int state, const ActionMask& allowed) const;
  /// Greedy allowed action, ties broken by the lowest index.
  int ArgMax(int state, const ActionMask& allowed) const;

  /// Counts the visit (c(s) and n(s, a) += 1), then
  /// Q(s,a) += alpha [r + gamma max_{a' in next_allowed} Q(s',a') - Q(s,a)]; terminal transitions
  /// use target r and do not read next_state or next_allowed. Returns the TD error. Throws
  /// InputError on a bad index or mask.
  double Update(int state, int action, double reward, int next_state,
                const ActionMask& next_allowed, bool terminal, const QLearningParams& params);

  /// c(s): how often the learner updated from state s.
  std::int64_t StateVisits(int state) const;
  /// n(s, a).
  std::int64_t PairVisits(int state, int action) const;

  const MatX& values() const { return values_; }
  const std::vector<std::int64_t>& state_visits() const { return state_visits_; }
  const std::vector<std::int64_t>& pair_visits() const { return pair_visits_; }
  /// Replaces the values (counters untouched); throws InputError on a shape mismatch.
  void SetValues(const MatX& values);

 private:
  void CheckState(int state) const;
  void CheckAction(int action) const;
  std::size_t PairIndex(int state, int action) const;

  MatX values_;
  std::vector<std::int64_t> state_visits_;
  std::vector<std::int64_t> pair_visits_;
};

/// An expert's frozen knowledge: Qhat [state, action] and chat(s). Built once and handed to
/// learners as std::shared_ptr<const ExpertSnapshot>; it has no mutating member.
class ExpertSnapshot {
 public:
  /// Throws InputError when state_visits does not have one non-negative count per row of values.
  ExpertSnapshot(MatX values, std::vector<std::int64_t> state_visits);

  /// Freezes a learner's table and state counters into a shareable snapshot.
  static std::shared_ptr<const ExpertSnapshot> From(const TabularQ& expert);

  int states() const { return static_cast<int>(values_.rows()); }
  int actions() const { return static_cast<int>(values_.cols()); }
  /// Qhat(s, a) and chat(s); throw InputError on an index out of range.
  double Value(int state, int action) const;
  std::int64_t StateVisits(int state) const;
  const MatX& values() const { return values_; }
  const std::vector<std::int64_t>& state_visits() const { return state_visits_; }

 private:
  const MatX values_;
  const std::vector<std::int64_t> state_visits_;
};

}  // namespace headstart::learn
