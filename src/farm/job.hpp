#pragma once
// A job: one (task, agent, seed, sweep point) that owns its world, filters and agent and loops
// episodes. Jobs never share mutable state; an expert is handed to its learners as an immutable
// snapshot once the expert job has finished.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "io/config.hpp"
#include "io/h5.hpp"
#include "tasks/episode.hpp"
#include "tasks/snapshot.hpp"

namespace headstart::farm {

struct JobSpec {
  std::string id;     // stable, readable and file-safe: task-agent[-key=value...]-sNN (JobId)
  std::string task;   // scripted | head | dribble | duel
  std::string robot;  // humanoid | robosapien | both; a duel: robot 0,robot 1
  std::string agent;
  std::int64_t seed_index = 0;
  std::int64_t episodes = 0;
  double cost_estimate = 1.0;           // relative cost, for longest-first scheduling and --dry-run
  std::vector<std::string> depends_on;  // ids of jobs whose results this job reads
  // Swept keys of this job's point and their values (also part of the id and the stream key).
  std::vector<std::pair<std::string, std::string>> sweep_point;
  // What the job's random streams are derived from: the sweep point in the original id format
  // (StreamKey), independent of how ids are displayed. Set by BuildExperiment.
  std::string stream_key;
  std::shared_ptr<const io::Config> config;  // resolved config at this job's sweep point
};

/// What a finished job hands to the results writer. Paths are relative to /jobs/ID.
struct JobResults {
  std::vector<tasks::EpisodeRecord> episodes;
  std::vector<std::pair<std::string, Eigen::MatrixXd>> matrices;
  std::vector<std::pair<std::string, std::vector<std::int64_t>>> int_arrays;
  std::vector<std::pair<std::string, std::vector<std::string>>> string_arrays;
  // (object path relative to /jobs/ID, "" for the job group itself; attribute name; value)
  std::vector<std::tuple<std::string, std::string, io::AttributeValue>> attributes;
};

/// Everything a job needs to continue after its last finished episode (its learned tables and
/// counters), for checkpoints. Random streams are not part of it: every episode draws from streams
/// derived from (run seed, job, episode), so a resumed job draws exactly what it would have.
struct JobState {
  std::vector<std::pair<std::string, Eigen::MatrixXd>> matrices;
  std::vector<std::pair<std::string, std::vector<std::int64_t>>> int_arrays;

  const Eigen::MatrixXd* FindMatrix(const std::string& name) const {
    for (const auto& [n, m] : matrices)
      if (n == name) return &m;
    return nullptr;
  }
  const std::vector<std::int64_t>* FindInts(const std::string& name) const {
    for (const auto& [n, v] : int_arrays)
      if (n == name) return &v;
    return nullptr;
  }
};

class Job {
 public:
  virtual ~Job() = default;
  /// Runs episode `episode` (0-based, in order).
  virtual tasks::EpisodeRecord RunEpisode(std::int64_t episode) = 0;
  /// Adds the job's tables and weights (everything but the episodes) after its last episode.
  virtual void CollectResults(JobResults& results) const = 0;
  /// Saves and restores the learned state between episodes (stateless jobs keep the defaults).
  /// LoadState throws InputError when the state does not fit this job.
  virtual void SaveState(JobState& /*state*/) const {}
  virtual void LoadState(const JobState& /*state*/) {}
  /// Attaches an observer (a replay recorder) to the job's task for the following episodes;
  /// nullptr detaches. Not owned. Observing changes no result.
  virtual void SetObserver(tasks::EpisodeObserver* observer) = 0;
};

}  // namespace headstart::farm
