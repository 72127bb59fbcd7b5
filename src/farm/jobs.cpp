#include "farm/jobs.hpp"

#include "core/error.hpp"
#include "farm/task_kinds.hpp"

namespace headstart::farm {

std::unique_ptr<Job> MakeJob(const JobSpec& job, const ExperimentSpec& experiment,
                             const FinishedJobs& dependencies) {
  const TaskKind* kind = FindTaskKind(job.task);
  HEADSTART_DEMAND(kind && kind->make_job, "no job kind for task '" + job.task + "'");
  return kind->make_job(job, experiment, dependencies);
}

std::unique_ptr<tasks::Env> MakeJobEnv(const ExperimentSpec& experiment, const JobSpec& job) {
  const TaskKind* kind = FindTaskKind(job.task);
  HEADSTART_DEMAND(kind != nullptr, "no job kind for task '" + job.task + "'");
  if (!kind->make_env)
    throw InputError("task " + job.task + " has no environment to step from outside");
  return kind->make_env(job, experiment);
}

}  // namespace headstart::farm
