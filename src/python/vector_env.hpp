#pragma once
// N worlds of one farm job stepped together on a StepPool (EnvPool's contract): world i runs the
// job's episodes i, i + N, i + 2N, ... of one seed index, with Gymnasium's next-step autoreset.
// Every world writes only its own slots, so the outputs do not depend on the thread count.

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "python/step_pool.hpp"
#include "python/task_env.hpp"

namespace headstart::python {

class VectorTaskEnv {
 public:
  VectorTaskEnv(const EnvSource& source, int num_envs, int threads);

  int size() const { return static_cast<int>(envs_.size()); }
  int threads() const { return pool_.threads(); }
  const TaskEnv& env(int i) const { return *envs_[static_cast<std::size_t>(i)]; }

  /// Starts world i at episode i of (run seed, seed index).
  void Reset(std::uint64_t run_seed, std::int64_t seed_index);
  /// One step of every world: a world whose episode ended at the previous step starts its next
  /// episode instead (reward 0, neither terminated nor truncated), or, when its job has none
  /// (a head job's schedule ends), becomes exhausted. Every action is checked before any world
  /// moves (UsageError naming the world); UsageError when every world is exhausted. Call with the
  /// GIL released.
  void Step(const std::int64_t* actions);

  const std::vector<double>& rewards() const { return rewards_; }
  const std::vector<std::uint8_t>& terminated() const { return terminated_; }
  const std::vector<std::uint8_t>& truncated() const { return truncated_; }
  /// Worlds whose job has no next episode for them (head jobs: a world plays episodes i, i + N,
  /// ...): they are not reset, ignore their actions and return reward 0, neither flag set.
  const std::vector<std::uint8_t>& exhausted() const { return exhausted_; }
  /// Records of the episodes that ended, in order of (step, world); TakeRecords empties it.
  std::vector<std::pair<int, tasks::EpisodeRecord>> TakeRecords();

 private:
  // Runs a check of world i, its message prefixed with the world.
  void CheckWorld(std::size_t i, const std::function<void()>& check) const;

  std::vector<std::unique_ptr<TaskEnv>> envs_;
  StepPool pool_;
  std::uint64_t run_seed_ = 1;
  std::int64_t seed_index_ = 0;
  std::vector<std::int64_t> next_episode_;
  std::vector<std::uint8_t> restart_;  // the world's episode ended at the last step
  // The world's job has no next episode for it: it stays as its last episode ended.
  std::vector<std::uint8_t> exhausted_;
  std::vector<double> rewards_;
  std::vector<std::uint8_t> terminated_, truncated_;
  std::vector<std::pair<int, tasks::EpisodeRecord>> records_;
  bool started_ = false;
};

}  // namespace headstart::python
