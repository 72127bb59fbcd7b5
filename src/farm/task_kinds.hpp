#pragma once
// The tasks the farm can run. Each kind declares its config keys, expands its jobs when enabled,
// makes a job from a JobSpec, and adds its summary tables: the farm's core knows no task by name.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "farm/experiment.hpp"
#include "farm/jobs.hpp"
#include "farm/summary.hpp"
#include "tasks/env.hpp"

namespace headstart::farm {

/// What the progress line shows of a task's learning: a name and each episode's value, averaged
/// over the task's recent episodes (NaN: the episode does not count, e.g. an expert's).
struct ProgressSignal {
  std::string name;
  std::function<double(const JobSpec&, const tasks::EpisodeRecord&)> value;
};

/// TASK.enabled (default false) and TASK.agents, the keys that say which jobs a task has: no
/// [sweep] axes (several agents are listed in TASK.agents itself, one job each).
void AddTaskSwitchKeys(io::ConfigSchema& schema, const std::string& task,
                       const std::string& enabled_help, const std::string& default_agents,
                       const std::string& agents_help);

struct TaskKind {
  std::string name;  // also the config section and the job id prefix
  std::function<void(io::ConfigSchema&)> add_keys;
  // Appends this task's jobs to the experiment when the config enables it.
  std::function<void(ExperimentSpec&)> expand;
  std::function<std::unique_ptr<Job>(const JobSpec&, const ExperimentSpec&, const FinishedJobs&)>
      make_job;
  // The job's world as the job builds it, for drivers outside the farm (the Python envs); empty
  // for a task that no outside driver steps.
  std::function<std::unique_ptr<tasks::Env>(const JobSpec&, const ExperimentSpec&)> make_env;
  // The file of expert values the job reads (its path as the config gives it, resolved with
  // ResolveInputFile), or "" when it reads none; empty for a task that never reads one.
  std::function<std::string(const JobSpec&)> expert_file;
  // The episodes the generic per-episode summary (TASK_episodes) averages, by their phase, and
  // the words its title says that with; empty: every episode.
  std::function<bool(const std::string& phase)> in_episode_summary;
  std::string episode_summary_text;
  // Appends summary tables beyond the generic per-episode one (may be empty).
  std::function<void(const ExperimentSpec&, const JobResultsView&, std::vector<SummaryTable>&)>
      add_summaries;
  // The job matrices and job attributes add_summaries reads besides the episode rows: what a
  // results file's summaries read back of each job (not its Q-tables nor its parameters).
  std::vector<std::string> summary_matrices;
  std::vector<std::string> summary_attributes;
  ProgressSignal progress_signal;  // empty: the task shows none
};

TaskKind ScriptedTaskKind();  // farm/scripted_kind.cpp
TaskKind HeadTaskKind();      // farm/head_kind.cpp
TaskKind DribbleTaskKind();   // farm/dribble_kind.cpp
TaskKind DuelTaskKind();      // farm/duel_kind.cpp

/// Every task kind, in the order their jobs are listed.
const std::vector<TaskKind>& TaskKinds();
const TaskKind* FindTaskKind(const std::string& name);

}  // namespace headstart::farm
