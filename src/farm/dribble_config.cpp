#include "farm/dribble_config.hpp"

#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "farm/experiment.hpp"
#include "io/report.hpp"

namespace headstart::farm {

namespace {

std::vector<double> NumberList(const io::Config& c, const std::string& key, double scale) {
  std::vector<double> values;
  std::stringstream text(c.GetString(key));
  std::string item;
  while (std::getline(text, item, ',')) {
    if (item.find_first_not_of(" \t") == std::string::npos) continue;
    std::size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 ||
        item.find_first_not_of(" \t", item.find_first_not_of(" \t") + used) != std::string::npos) {
      throw InputError(c.Origin(key) + ": " + key + " lists '" + item +
                       "': give comma-separated numbers");
    }
    values.push_back(value * scale);
  }
  return values;
}

}  // namespace

// Bin edges checked in the key's own unit and named by its file:line (the task checks them again
// in radians, where a message would mean nothing to the config's author).
std::vector<double> EdgeList(const io::Config& c, const std::string& key, const char* unit,
                             double scale) {
  std::vector<double> edges = NumberList(c, key, 1.0);
  const auto fail = [&](const std::string& what) {
    throw InputError(
        c.Origin(key) + ": " + key + " = " + io::ShownValue(c.GetString(key)) + ": " + what +
        ": allowed at least two finite bin edges in strictly ascending order (" + unit + ")");
  };
  if (edges.size() < 2)
    fail(std::to_string(edges.size()) + " edge" + (edges.size() == 1 ? "" : "s"));
  for (std::size_t i = 0; i < edges.size(); ++i) {
    if (!std::isfinite(edges[i])) fail("edge " + std::to_string(i + 1) + " is not finite");
    if (i > 0 && !(edges[i] > edges[i - 1])) {
      std::ostringstream text;
      text << "edge " << i + 1 << " (" << edges[i] << ") is not above edge " << i << " ("
           << edges[i - 1] << ")";
      fail(text.str());
    }
  }
  for (double& edge : edges) edge *= scale;
  return edges;
}

tasks::DribbleSpec DribbleSpecFromConfig(const io::Config& c) {
  tasks::DribbleSpec s;
  s.robot = tasks::ParseDribbleRobot(c.GetString("dribble.robot"));
  s.state_source = tasks::ParseDribbleStateSource(c.GetString("dribble.state_source"));
  s.action_set = tasks::ParseDribbleActionSet(c.GetString("dribble.actions"));
  s.humanoid_side_steps = c.GetBool("dribble.humanoid_side_steps");
  s.starts = tasks::ParseDribbleStarts(c.GetString("dribble.starts"));
  s.decision_hz = c.GetDouble("dribble.decision_hz");
  s.macro_hz = c.GetDouble("dribble.macro_hz");
  s.episode_seconds = c.GetDouble("dribble.episode_seconds");
  s.goal_reward = c.GetDouble("dribble.goal_reward");
  s.out_reward = c.GetDouble("dribble.out_reward");
  s.shaping_weight = c.GetDouble("dribble.shaping");
  s.gamma = c.GetDouble("dribble.gamma");
  s.memory_s = c.GetDouble("dribble.memory");
  s.goal_memory_s = c.GetDouble("dribble.goal_memory");
  s.ball_memory_s = c.GetDouble("dribble.ball_memory");
  s.humanoid_ball_tilt_rad = DegToRad(c.GetDouble("dribble.humanoid_ball_tilt"));
  s.humanoid_goal_tilt_rad = DegToRad(c.GetDouble("dribble.humanoid_goal_tilt"));
  s.ball_bearing_edges_rad = EdgeList(c, "dribble.ball_bearing_edges", "deg", kPi / 180.0);
  s.ball_distance_edges_m = EdgeList(c, "dribble.ball_distance_edges", "m", 1.0);
  s.goal_bearing_edges_rad = EdgeList(c, "dribble.goal_bearing_edges", "deg", kPi / 180.0);
  if (c.GetString("dribble.goal_distance_edges").find_first_not_of(" \t") != std::string::npos) {
    s.goal_distance_edges_m = EdgeList(c, "dribble.goal_distance_edges", "m", 1.0);
  }
  tasks::ValidateDribbleSpec(s);
  // Each rate runs as a whole number of physics steps: checked here, with the values physics.hz
  // and the rate have in this config (a [sweep] or --set included) and where they came from, so
  // that the tasks never round a decision or macro rate to another one.
  const auto value = [&](const std::string& key) {
    return key + " = " + c.GetText(key) + " (" + c.Origin(key) + ")";
  };
  const double physics_hz = c.GetDouble("physics.hz");
  const auto check = [&](const std::string& key, double hz) {
    const io::KeySpec* spec = ExperimentSchema().Find(key);
    const std::string problem = tasks::StepRateProblem(
        hz, physics_hz, value(key), value("physics.hz"), spec && spec->min ? *spec->min : 0.0,
        spec && spec->max ? *spec->max : physics_hz);
    if (problem.empty()) return;
    // Led by where the value to change came from: the rate's, unless it is the default.
    const std::string& where = c.PlaceOf({key, "physics.hz"});
    throw InputError(where + ": " + problem);
  };
  check("dribble.decision_hz", s.decision_hz);
  if (s.action_set == tasks::DribbleActionSet::kMacro) {
    check("dribble.macro_hz", s.macro_hz);
    // A decision is a whole number of controller updates: no short last one.
    const io::KeySpec* spec = ExperimentSchema().Find("dribble.macro_hz");
    const std::string problem = tasks::MacroRateProblem(
        tasks::PhysicsStepsPer(s.decision_hz, physics_hz),
        tasks::PhysicsStepsPer(s.macro_hz, physics_hz), physics_hz, value("dribble.macro_hz"),
        value("dribble.decision_hz"), value("physics.hz"), spec && spec->min ? *spec->min : 0.0,
        spec && spec->max ? *spec->max : physics_hz);
    if (!problem.empty()) {
      throw InputError(c.PlaceOf({"dribble.macro_hz", "dribble.decision_hz", "physics.hz"}) + ": " +
                       problem);
    }
  }
  return s;
}

agents::DribbleLearningParams DribbleLearningFromConfig(const io::Config& c) {
  agents::DribbleLearningParams p;
  p.gamma = c.GetDouble("dribble.gamma");
  p.step_rule = c.GetString("dribble.alpha_rule") == "inverse_count"
                    ? learn::StepRule::kInverseCount
                    : learn::StepRule::kConstant;
  const std::int64_t decay = c.GetInt("dribble.decay_episodes");
  p.alpha = learn::Schedule::Linear(c.GetDouble("dribble.alpha"),
                                    c.GetDouble("dribble.alpha_final"), decay);
  p.epsilon = learn::Schedule::Linear(c.GetDouble("dribble.epsilon"),
                                      c.GetDouble("dribble.epsilon_final"), decay);
  return p;
}

}  // namespace headstart::farm
