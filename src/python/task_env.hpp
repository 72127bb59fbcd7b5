#pragma once
// A farm job's world stepped from Python: one tasks::Env built exactly as the farm's job builds it
// (farm::MakeJobEnv), with the checks a caller from outside needs (action index and mask, order
// of calls) and the messages Python raises. Nothing here knows Python; the module wraps it.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "farm/experiment.hpp"
#include "tasks/env.hpp"
#include "tasks/episode.hpp"

namespace headstart::python {

/// What a caller did wrong; the module raises ValueError (KeyError for kUnknownName).
struct UsageError {
  enum class Kind { kValue, kUnknownName } kind = Kind::kValue;
  std::string message;
};

/// The experiment of a config with `task` enabled and the job whose protocol an env follows (the
/// given id, or the task's first learner job: dribble experts only when there is no learner).
/// Throws UsageError for an unknown job, InputError for a bad config.
struct EnvSource {
  std::shared_ptr<const farm::ExperimentSpec> experiment;
  const farm::JobSpec* job = nullptr;
};
EnvSource FindEnvSource(std::shared_ptr<const io::Config> config, const std::string& task,
                        const std::string& job_id);

class TaskEnv {
 public:
  explicit TaskEnv(const EnvSource& source);

  const tasks::EnvSpec& spec() const { return env_->spec(); }
  const farm::JobSpec& job() const { return *source_.job; }
  std::uint64_t default_run_seed() const { return source_.experiment->seed; }

  /// Starts episode (run seed, seed index, episode); UsageError for a negative index.
  void Reset(std::uint64_t run_seed, std::int64_t seed_index, std::int64_t episode);
  /// Throws what Reset would for these arguments (UsageError, or InputError for an episode the
  /// job has not), changing nothing.
  void CheckReset(std::uint64_t run_seed, std::int64_t seed_index, std::int64_t episode) const;
  /// Throws UsageError when Step(index) may not be called: before Reset, after the episode
  /// ended, for an index out of range or an action the current state does not allow.
  void CheckStep(std::int64_t index) const;
  /// One decision with action `index` (checked as CheckStep does).
  const tasks::StepOutcome& Step(int index);

  bool started() const { return started_; }
  bool done() const { return started_ && env_->done(); }
  /// The last step's physics went non-finite (the step is terminal; do not learn from it).
  bool diverged() const { return started_ && env_->outcome().diverged; }
  const tasks::EpisodeKey& key() const { return key_; }
  const tasks::Observation& observation() const { return env_->Observe(0); }
  double last_reward() const { return last_reward_; }
  /// The finished episode's record (UsageError while it runs).
  const tasks::EpisodeRecord& Record();
  /// Bounds of Observation::state for continuous tasks (empty for tabular ones).
  std::pair<std::vector<double>, std::vector<double>> StateBounds() const;
  const tasks::Env& env() const { return *env_; }

 private:
  // UsageError for a negative seed index or episode.
  static void CheckKey(std::int64_t seed_index, std::int64_t episode);

  EnvSource source_;
  std::unique_ptr<tasks::Env> env_;
  tasks::EpisodeKey key_;
  bool started_ = false;
  double last_reward_ = 0.0;
  std::optional<tasks::EpisodeRecord> record_;
};

}  // namespace headstart::python
