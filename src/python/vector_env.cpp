#include "python/vector_env.hpp"

#include <algorithm>
#include <string>

#include "core/error.hpp"

namespace headstart::python {

VectorTaskEnv::VectorTaskEnv(const EnvSource& source, int num_envs, int threads)
    : pool_(threads),
      next_episode_(static_cast<std::size_t>(num_envs), 0),
      restart_(static_cast<std::size_t>(num_envs), 0),
      exhausted_(static_cast<std::size_t>(num_envs), 0),
      rewards_(static_cast<std::size_t>(num_envs), 0.0),
      terminated_(static_cast<std::size_t>(num_envs), 0),
      truncated_(static_cast<std::size_t>(num_envs), 0) {
  for (int i = 0; i < num_envs; ++i) envs_.push_back(std::make_unique<TaskEnv>(source));
}

void VectorTaskEnv::CheckWorld(std::size_t i, const std::function<void()>& check) const {
  try {
    check();
  } catch (const UsageError& error) {
    throw UsageError{error.kind, "world " + std::to_string(i) + ": " + error.message};
  } catch (const InputError& error) {
    throw InputError("world " + std::to_string(i) + ": " + error.what());
  }
}

void VectorTaskEnv::Reset(std::uint64_t run_seed, std::int64_t seed_index) {
  run_seed_ = run_seed;
  seed_index_ = seed_index;
  const std::int64_t n = size();
  // Every world's first episode is checked first (a head job may have fewer than num_envs).
  for (std::size_t i = 0; i < envs_.size(); ++i)
    CheckWorld(i,
               [&] { envs_[i]->CheckReset(run_seed, seed_index, static_cast<std::int64_t>(i)); });
  records_.clear();
  pool_.Run(envs_.size(), [&](std::size_t i) {
    const auto episode = static_cast<std::int64_t>(i);
    envs_[i]->Reset(run_seed_, seed_index_, episode);
    next_episode_[i] = episode + n;
    restart_[i] = 0;
    exhausted_[i] = 0;
    rewards_[i] = 0.0;
    terminated_[i] = truncated_[i] = 0;
  });
  started_ = true;
}

void VectorTaskEnv::Step(const std::int64_t* actions) {
  if (!started_)
    throw UsageError{UsageError::Kind::kValue, "step() before reset(): call reset() first"};
  const std::int64_t n = size();
  // A world whose job has no next episode (a head job's schedule ends) is exhausted: it stays as
  // its last episode ended while the others go on. The run seed and seed index were checked by
  // Reset, so an episode refused here can only be one past the schedule.
  std::vector<std::uint8_t> exhausted = exhausted_;
  for (std::size_t i = 0; i < envs_.size(); ++i) {
    if (!restart_[i] || exhausted[i]) continue;
    try {
      envs_[i]->CheckReset(run_seed_, seed_index_, next_episode_[i]);
    } catch (const InputError&) {
      exhausted[i] = 1;
    }
  }
  if (std::find(exhausted.begin(), exhausted.end(), 0) == exhausted.end()) {
    exhausted_ = exhausted;  // true, though nothing else moves
    throw UsageError{UsageError::Kind::kValue, "every world has played its last episode of job " +
                                                   envs_[0]->job().id +
                                                   ": call reset() to start over"};
  }
  // Check every action first, so that a bad one leaves every world where it was.
  for (std::size_t i = 0; i < envs_.size(); ++i) {
    if (!restart_[i] && !exhausted[i]) CheckWorld(i, [&] { envs_[i]->CheckStep(actions[i]); });
  }
  exhausted_ = exhausted;
  pool_.Run(envs_.size(), [&](std::size_t i) {
    TaskEnv& env = *envs_[i];
    if (exhausted_[i]) {
      rewards_[i] = 0.0;
      terminated_[i] = truncated_[i] = 0;
      return;
    }
    if (restart_[i]) {
      env.Reset(run_seed_, seed_index_, next_episode_[i]);
      next_episode_[i] += n;
      restart_[i] = 0;
      rewards_[i] = 0.0;
      terminated_[i] = truncated_[i] = 0;
      return;
    }
    const tasks::StepOutcome& outcome = env.Step(static_cast<int>(actions[i]));
    rewards_[i] = env.last_reward();
    terminated_[i] = outcome.terminal;
    truncated_[i] = outcome.truncated;
    if (outcome.terminal || outcome.truncated) {
      env.Record();  // Finish now, on this world's thread
      restart_[i] = 1;
    }
  });
  for (std::size_t i = 0; i < envs_.size(); ++i) {
    if (terminated_[i] || truncated_[i])
      records_.emplace_back(static_cast<int>(i), envs_[i]->Record());
  }
}

std::vector<std::pair<int, tasks::EpisodeRecord>> VectorTaskEnv::TakeRecords() {
  std::vector<std::pair<int, tasks::EpisodeRecord>> out;
  out.swap(records_);
  return out;
}

}  // namespace headstart::python
