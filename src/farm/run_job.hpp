#pragma once
// One job from where its checkpoint left off to its JobResults: episodes in order, a checkpoint
// after every `cadence.episodes` episodes or `cadence.seconds` seconds (whichever comes first),
// and a stop request honoured at the next episode boundary. Where checkpoints go and which thread
// runs the job are the caller's business, so this is testable without files or threads.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>

#include "farm/checkpoint.hpp"
#include "farm/job.hpp"

namespace headstart::farm {

struct CheckpointCadence {
  std::int64_t episodes = 20;  // checkpoint.episodes
  double seconds = 60.0;       // checkpoint.seconds
};

struct RunJobHooks {
  CheckpointCadence cadence;
  // Set by a stop signal: checkpoint what is new at the next episode boundary and return.
  const std::atomic<bool>* stop = nullptr;
  // Set when another job failed: return at the next episode boundary without writing anything.
  const std::atomic<bool>* abandon = nullptr;
  // Persists a checkpoint (WriteJobCheckpoint in a run). Required.
  std::function<void(const JobCheckpoint&)> save;
  // Called after every finished episode (progress counters).
  std::function<void(const tasks::EpisodeRecord&)> episode_done;
  // --record: asked before every episode; when it gives an observer, that episode runs with it
  // attached to the job (detached after), and `observed` then gets the episode's row.
  std::function<tasks::EpisodeObserver*(std::int64_t episode)> observer_for;
  std::function<void(std::int64_t episode, const tasks::EpisodeRecord& row)> observed;
  // Monotonic seconds for the time cadence and wall_seconds; steady_clock when empty.
  std::function<double()> clock_seconds;
};

enum class JobOutcome { kFinished, kStopped, kAbandoned };

/// Runs the job `checkpoint` describes (job_id set; episodes and state from an earlier session, or
/// none) to its end or to a stop. `make_job` is called only when there are episodes left. On
/// kFinished, `checkpoint` is finished and holds every episode and the job's results, and the last
/// save() was of exactly that; on kStopped the last save() holds every episode run.
JobOutcome RunJob(const JobSpec& spec, const std::function<std::unique_ptr<Job>()>& make_job,
                  JobCheckpoint& checkpoint, const RunJobHooks& hooks);

/// The results a finished checkpoint holds (its episodes put back into them).
JobResults ResultsOf(JobCheckpoint&& finished);

}  // namespace headstart::farm
