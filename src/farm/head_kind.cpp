// Placeholder until the head task lands: declares no keys and expands no jobs.

#include "farm/task_kinds.hpp"

namespace headstart::farm {

TaskKind HeadTaskKind() {
  TaskKind kind;
  kind.name = "head";
  kind.add_keys = [](io::ConfigSchema&) {};
  kind.expand = [](ExperimentSpec&) {};
  kind.make_job = nullptr;
  kind.add_summaries = nullptr;
  return kind;
}

}  // namespace headstart::farm
