#pragma once
// The config keys of the farm-side head baselines (head.rules_*, head.infogain_*), declared once
// with the defaults of agents::RulesParams and agents::InfogainParams, and read back into them.

#include "agents/head_agents.hpp"
#include "io/config.hpp"

namespace headstart::farm {

void AddHeadBaselineKeys(io::ConfigSchema& schema);
void ReadHeadBaselineParams(const io::Config& config, agents::HeadAgentParams& params);

}  // namespace headstart::farm
