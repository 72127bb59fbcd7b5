#pragma once
// The dribble section's keys read into a DribbleSpec and learning parameters: shared by the
// dribble task and the duel, whose robots are dribblers of the same MDP.

#include <string>
#include <vector>

#include "agents/dribble_agents.hpp"
#include "io/config.hpp"
#include "tasks/dribble.hpp"

namespace headstart::farm {

/// Bin edges of a comma-separated key, checked in the key's own unit (InputError naming the key,
/// its origin and what is allowed) and then multiplied by `scale`.
std::vector<double> EdgeList(const io::Config& config, const std::string& key, const char* unit,
                             double scale);

/// The dribble.* keys as a validated spec (InputError naming the key).
tasks::DribbleSpec DribbleSpecFromConfig(const io::Config& config);

/// dribble.gamma, alpha, epsilon and their schedules.
agents::DribbleLearningParams DribbleLearningFromConfig(const io::Config& config);

}  // namespace headstart::farm
