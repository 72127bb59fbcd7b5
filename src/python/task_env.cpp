#include "python/task_env.hpp"

#include <span>

#include "agents/dribble_agents.hpp"
#include "core/error.hpp"
#include "farm/task_kinds.hpp"

namespace headstart::python {

namespace {

std::string ActionList(const tasks::EnvSpec& spec, const learn::ActionMask* allowed) {
  std::string out;
  for (std::size_t a = 0; a < spec.action_names.size(); ++a) {
    if (allowed && !(*allowed)[a]) continue;
    out += (out.empty() ? "" : ", ") + std::to_string(a) + " " + spec.action_names[a];
  }
  return out;
}

// A dribble expert's protocol (its own training, then the test passes that measure it) is not
// what a Python learner follows; the default job is the task's first learner.
bool IsDefaultCandidate(const farm::JobSpec& job) {
  return job.task != "dribble" || !agents::IsExpert(agents::ParseDribbleAgentKind(job.agent));
}

}  // namespace

EnvSource FindEnvSource(std::shared_ptr<const io::Config> config, const std::string& task,
                        const std::string& job_id) {
  EnvSource source;
  source.experiment =
      std::make_shared<const farm::ExperimentSpec>(farm::BuildExperiment(std::move(config)));
  std::string ids;
  const farm::JobSpec* first = nullptr;
  for (const farm::JobSpec& job : source.experiment->jobs) {
    if (job.task != task) continue;
    if (job_id.empty() ? IsDefaultCandidate(job) : job.id == job_id) {
      source.job = &job;
      return source;
    }
    if (first == nullptr) first = &job;
    if (ids.size() < 400) ids += (ids.empty() ? "" : ", ") + job.id;
  }
  if (job_id.empty() && first != nullptr) {  // only experts, e.g. dribble.agents = fsm
    source.job = first;
    return source;
  }
  throw UsageError{UsageError::Kind::kUnknownName,
                   job_id.empty()
                       ? "the config makes no " + task + " job (is " + task + ".agents empty?)"
                       : "job " + job_id + ": the config makes no such " + task + " job (its " +
                             task + " jobs: " + ids + ")"};
}

TaskEnv::TaskEnv(const EnvSource& source)
    : source_(source), env_(farm::MakeJobEnv(*source.experiment, *source.job)) {
  HEADSTART_DEMAND(env_ != nullptr, "no env for task " + source.job->task);
}

void TaskEnv::CheckKey(std::int64_t seed_index, std::int64_t episode) {
  if (seed_index < 0) {
    throw UsageError{UsageError::Kind::kValue,
                     "seed_index = " + std::to_string(seed_index) + ": allowed 0 or more"};
  }
  if (episode < 0) {
    throw UsageError{UsageError::Kind::kValue,
                     "episode = " + std::to_string(episode) + ": allowed 0 or more"};
  }
}

void TaskEnv::CheckReset(std::uint64_t run_seed, std::int64_t seed_index,
                         std::int64_t episode) const {
  CheckKey(seed_index, episode);
  env_->CheckReset(tasks::EpisodeKey{run_seed, seed_index, episode});
}

void TaskEnv::Reset(std::uint64_t run_seed, std::int64_t seed_index, std::int64_t episode) {
  CheckKey(seed_index, episode);
  // The env refuses an episode it has not (a head job's schedule ends) before it changes; this
  // one changes only after it, so a refused reset leaves the running episode as it was.
  const tasks::EpisodeKey key{run_seed, seed_index, episode};
  env_->Reset(key);
  key_ = key;
  record_.reset();
  last_reward_ = 0.0;
  HEADSTART_DEMAND(env_->controlled() == 1,
                   "the Python env drives tasks with one controlled robot");
  started_ = true;
}

void TaskEnv::CheckStep(std::int64_t index) const {
  if (!started_)
    throw UsageError{UsageError::Kind::kValue, "step() before reset(): call reset() first"};
  const tasks::StepOutcome& before = env_->outcome();
  if (before.terminal || before.truncated) {
    throw UsageError{UsageError::Kind::kValue, std::string("the episode is over (") +
                                                   (before.terminal ? "terminated" : "truncated") +
                                                   "): call reset() before stepping again"};
  }
  const tasks::EnvSpec& s = env_->spec();
  const int actions = static_cast<int>(s.action_names.size());
  if (index < 0 || index >= actions) {
    throw UsageError{UsageError::Kind::kValue,
                     "action " + std::to_string(index) + " out of range: allowed 0 to " +
                         std::to_string(actions - 1) + " (" + ActionList(s, nullptr) + ")"};
  }
  const learn::ActionMask& allowed = observation().allowed;
  if (!allowed.empty() && !allowed[static_cast<std::size_t>(index)]) {
    throw UsageError{UsageError::Kind::kValue, "action " + std::to_string(index) + " (" +
                                                   s.action_names[static_cast<std::size_t>(index)] +
                                                   ") is not allowed in this state: allowed " +
                                                   ActionList(s, &allowed)};
  }
}

const tasks::StepOutcome& TaskEnv::Step(int index) {
  CheckStep(index);
  tasks::Action action;
  action.index = index;
  const tasks::StepOutcome& outcome = env_->Step(std::span<const tasks::Action>(&action, 1));
  last_reward_ = outcome.rewards.empty() ? 0.0 : outcome.rewards.front();
  return outcome;
}

const tasks::EpisodeRecord& TaskEnv::Record() {
  if (!done())
    throw UsageError{UsageError::Kind::kValue, "the episode has not ended: no record yet"};
  if (!record_) record_ = env_->Finish({});
  return *record_;
}

std::pair<std::vector<double>, std::vector<double>> TaskEnv::StateBounds() const {
  const std::size_t n = env_->spec().state_names.size();
  if (n == 0) return {};
  // The head task squashes every state dimension into [0, head.tau] (learn::ContinuousEncoding).
  const double tau = source_.job->task == "head" ? source_.job->config->GetDouble("head.tau")
                                                 : std::numeric_limits<double>::infinity();
  return {std::vector<double>(n, source_.job->task == "head" ? 0.0 : -tau),
          std::vector<double>(n, tau)};
}

}  // namespace headstart::python
