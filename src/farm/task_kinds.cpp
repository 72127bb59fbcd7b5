#include "farm/task_kinds.hpp"

namespace headstart::farm {

void AddTaskSwitchKeys(io::ConfigSchema& schema, const std::string& task,
                       const std::string& enabled_help, const std::string& default_agents,
                       const std::string& agents_help) {
  const std::string why =
      "a task's enabled and agents keys say which jobs it has (list several agents in the agents "
      "key itself: one job each)";
  schema.Add(io::NotSwept(io::BoolKey(task + ".enabled", false, enabled_help), why));
  schema.Add(io::NotSwept(io::StringKey(task + ".agents", default_agents, agents_help), why));
}

const std::vector<TaskKind>& TaskKinds() {
  static const std::vector<TaskKind> kinds = {ScriptedTaskKind(), HeadTaskKind(), DribbleTaskKind(),
                                              DuelTaskKind()};
  return kinds;
}

const TaskKind* FindTaskKind(const std::string& name) {
  for (const TaskKind& kind : TaskKinds())
    if (kind.name == name) return &kind;
  return nullptr;
}

}  // namespace headstart::farm
