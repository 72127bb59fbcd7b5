#pragma once
// The job factory: turns a JobSpec into the Job that runs it.

#include <map>
#include <memory>
#include <string>

#include "farm/experiment.hpp"
#include "farm/job.hpp"
#include "tasks/env.hpp"

namespace headstart::farm {

/// Results of finished jobs that a new job may read (its dependencies), by id.
using FinishedJobs = std::map<std::string, const JobResults*>;

/// Throws InputError when a job's parameters cannot be honoured.
std::unique_ptr<Job> MakeJob(const JobSpec& job, const ExperimentSpec& experiment,
                             const FinishedJobs& dependencies);

/// The job's world (its episodes' Env) built exactly as the job builds it, without its agent.
/// Throws InputError for a task that has none (scripted play) or parameters it cannot honour.
std::unique_ptr<tasks::Env> MakeJobEnv(const ExperimentSpec& experiment, const JobSpec& job);

}  // namespace headstart::farm
