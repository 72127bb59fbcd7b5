// Placeholder until the dribble task lands: declares no keys and expands no jobs.

#include "farm/task_kinds.hpp"

namespace headstart::farm {

TaskKind DribbleTaskKind() {
  TaskKind kind;
  kind.name = "dribble";
  kind.add_keys = [](io::ConfigSchema&) {};
  kind.expand = [](ExperimentSpec&) {};
  kind.make_job = nullptr;
  kind.add_summaries = nullptr;
  return kind;
}

}  // namespace headstart::farm
