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

}  // namespace headstart::farm
