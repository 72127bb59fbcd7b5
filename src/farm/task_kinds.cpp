#include "farm/task_kinds.hpp"

namespace headstart::farm {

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
