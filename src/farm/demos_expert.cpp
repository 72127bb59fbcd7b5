#include "farm/demos_expert.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "farm/experiment.hpp"

namespace headstart::farm {
namespace {

std::string JoinCommas(const std::vector<std::string>& items) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? "," : "") + items[i];
  return out;
}

}  // namespace

std::vector<learn::Transition> DemoTransitions(const io::DemoFile& demos) {
  std::vector<learn::Transition> transitions;
  for (const io::DemoEpisode& e : demos.episodes) {
    const std::size_t n = e.decisions();
    for (std::size_t i = 0; i < n; ++i) {
      learn::Transition t;
      t.state = static_cast<int>(e.state[i]);
      t.action = static_cast<int>(e.action[i]);
      t.reward = e.reward[i];
      t.terminal = i + 1 == n && e.terminal[i] != 0;
      t.next_state = static_cast<int>(i + 1 < n ? e.state[i + 1] : e.final_state);
      transitions.push_back(t);
    }
  }
  return transitions;
}

DemosExpert DemosExpertFromConfig(const io::Config& c, const tasks::DribbleEncoding& encoding,
                                  const std::vector<std::string>& actions) {
  const std::string path = ResolveInputFile(c, "dribble.expert_file");
  const std::string where = c.Origin("dribble.expert_file") + ": dribble.expert_file = " + path;
  if (path.empty()) {
    throw InputError(c.Origin("dribble.expert_file") +
                     ": dribble.expert = demos needs dribble.expert_file (a demos.h5)");
  }
  io::DemoFile demos;
  try {
    demos = io::ReadDemoFile(path);
  } catch (const InputError& e) {
    // The reader's message starts with the path, which `where` names already.
    std::string what = e.what();
    if (what.rfind(path + ": ", 0) == 0) what.erase(0, path.size() + 2);
    throw InputError(where + ": " + what);
  }
  const io::DemoHeader& h = demos.header;
  if (h.encoding != encoding.Text()) {
    throw InputError(where +
                     ": attribute encoding differs from this learner's state encoding "
                     "(dribble.*_edges and dribble.goal_distance_edges must match):\n" +
                     h.encoding + "\nvs\n" + encoding.Text());
  }
  if (h.actions != actions) {
    throw InputError(where + ": attribute actions (" + JoinCommas(h.actions) +
                     ") differs from this learner's (" + JoinCommas(actions) +
                     "); dribble.actions and dribble.humanoid_side_steps must match");
  }
  if (h.states != encoding.states()) {
    throw InputError(where + ": attribute states is " + std::to_string(h.states) +
                     ", this learner's encoding has " + std::to_string(encoding.states()));
  }
  if (demos.episodes.empty()) throw InputError(where + ": the file holds no episode");
  learn::OfflineQParams params;
  params.gamma = c.GetDouble("dribble.gamma");
  params.tolerance = kDemosTolerance;
  params.unvisited_value = 0.0;  // as the other experts' tables, which start at 0
  const std::vector<learn::Transition> transitions = DemoTransitions(demos);
  learn::OfflineQResult q;
  try {
    q = learn::OfflineQLearning(encoding.states(), static_cast<int>(actions.size()), transitions,
                                params);
  } catch (const InputError& e) {
    // Values diverge with gamma near 1 or with rewards too large to sum: name both.
    double largest = 0.0;
    for (const learn::Transition& t : transitions) largest = std::max(largest, std::abs(t.reward));
    std::ostringstream rewards;
    rewards << largest;
    throw InputError(where + ": " + e.what() +
                     " (dribble.gamma; the demonstrations' largest |reward| is " + rewards.str() +
                     ")");
  }
  DemosExpert expert;
  expert.snapshot =
      std::make_shared<const learn::ExpertSnapshot>(std::move(q.values), std::move(q.state_visits));
  std::int64_t goals = 0;
  for (const io::DemoEpisode& e : demos.episodes) goals += e.goals > 0;
  expert.episodes = static_cast<std::int64_t>(demos.episodes.size());
  expert.goal_rate = static_cast<double>(goals) / static_cast<double>(expert.episodes);
  expert.sweeps = q.sweeps;
  expert.source = path;
  return expert;
}

}  // namespace headstart::farm
