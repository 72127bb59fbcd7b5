#pragma once
// Offline Q-learning over recorded transitions (demonstrations): Q-values and visit counts for an
// expert that never acted in the farm, from the transitions alone.
//
// Update rule: one sweep applies, to every (s, a) that occurs in the transitions, the Bellman
// backup of the empirical model those transitions define,
//   Q_{k+1}(s,a) = Rbar(s,a) + gamma sum_{s'} Phat(s' | s,a) V_k(s'),
//   Rbar(s,a) = mean reward of the n(s,a) transitions from (s,a),
//   Phat(s' | s,a) = (number of them that continue to s') / n(s,a) (terminal ones continue to
//                    nowhere: they add their reward and no bootstrap),
//   V_k(s') = max over the actions demonstrated in s' of Q_k(s',a'), or unvisited_value when no
//             action was demonstrated in s' (a state seen only as the last one of a truncation),
// synchronously (every backup of a sweep reads Q_k). This is tabular Q-learning swept over the
// transitions with step size 1/n(s,a) until it stops moving, and with deterministic transitions it
// is value iteration on the demonstrated MDP. The max runs over demonstrated actions only: an
// offline learner cannot bootstrap from actions it never saw (Fujimoto et al., 2019, "batch-
// constrained" Q-learning). Pairs that never occur keep unvisited_value. Sweeps stop when the
// largest change of any Q(s,a) in a sweep is below `tolerance`; for gamma < 1 the backup is a
// gamma-contraction, so the result is then within tolerance gamma / (1 - gamma) of its fixed point.

#include <cstdint>
#include <span>
#include <vector>

#include "core/geometry.hpp"

namespace headstart::learn {

struct Transition {
  int state = 0;
  int action = 0;
  double reward = 0.0;
  int next_state = 0;     // read only when !terminal
  bool terminal = false;  // no bootstrap (a goal, the ball out)
};

struct OfflineQParams {
  double gamma = 0.9;
  double tolerance = 1e-9;            // stop when the largest change of a sweep is below this
  std::int64_t max_sweeps = 1000000;  // InputError beyond (gamma = 1 with a cycle never settles)
  double unvisited_value = 0.0;       // Q of pairs never demonstrated, V of states without any
};

struct OfflineQResult {
  MatX values;                             // Q [state, action]
  std::vector<std::int64_t> state_visits;  // c(s): transitions from s
  std::vector<std::int64_t> pair_visits;   // n(s, a), row-major [state * actions + action]
  std::int64_t sweeps = 0;
  double largest_change = 0.0;  // of the last sweep
};

/// Throws InputError for states or actions < 1, a transition index out of range, a non-finite
/// reward, gamma outside [0, 1], tolerance not positive, or no convergence within max_sweeps.
OfflineQResult OfflineQLearning(int states, int actions, std::span<const Transition> transitions,
                                const OfflineQParams& params);

}  // namespace headstart::learn
