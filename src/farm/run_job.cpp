#include "farm/run_job.hpp"

#include <chrono>

#include "core/error.hpp"

namespace headstart::farm {

namespace {

double SteadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

JobOutcome RunJob(const JobSpec& spec, const std::function<std::unique_ptr<Job>()>& make_job,
                  JobCheckpoint& checkpoint, const RunJobHooks& hooks) {
  HEADSTART_DEMAND(checkpoint.job_id == spec.id,
                   "checkpoint of job " + checkpoint.job_id + " given for " + spec.id);
  HEADSTART_DEMAND(static_cast<bool>(hooks.save), "RunJob needs a save hook");
  if (checkpoint.finished) return JobOutcome::kFinished;
  const auto now =
      hooks.clock_seconds ? hooks.clock_seconds : std::function<double()>(SteadySeconds);
  const auto set = [](const std::atomic<bool>* flag) { return flag && flag->load(); };

  double session_start = now();
  std::unique_ptr<Job> job = make_job();
  if (!checkpoint.episodes.empty()) job->LoadState(checkpoint.state);
  const auto save = [&] {
    const double t = now();
    checkpoint.wall_seconds += t - session_start;
    session_start = t;
    checkpoint.state = {};
    job->SaveState(checkpoint.state);
    hooks.save(checkpoint);
  };
  double last_save = now();
  std::int64_t since_save = 0;
  for (auto e = static_cast<std::int64_t>(checkpoint.episodes.size()); e < spec.episodes; ++e) {
    if (set(hooks.abandon)) return JobOutcome::kAbandoned;
    if (set(hooks.stop)) {
      if (since_save > 0) save();
      return JobOutcome::kStopped;
    }
    tasks::EpisodeObserver* observer = hooks.observer_for ? hooks.observer_for(e) : nullptr;
    if (observer) job->SetObserver(observer);
    checkpoint.episodes.push_back(job->RunEpisode(e));
    if (observer) {
      job->SetObserver(nullptr);
      if (hooks.observed) hooks.observed(e, checkpoint.episodes.back());
    }
    if (hooks.episode_done) hooks.episode_done(checkpoint.episodes.back());
    ++since_save;
    // No checkpoint after the last episode: the finished one follows at once.
    if (e + 1 < spec.episodes &&
        (since_save >= hooks.cadence.episodes || now() - last_save >= hooks.cadence.seconds)) {
      save();
      since_save = 0;
      last_save = now();
    }
  }
  job->CollectResults(checkpoint.results);
  checkpoint.finished = true;
  save();
  return JobOutcome::kFinished;
}

JobResults ResultsOf(JobCheckpoint&& finished) {
  HEADSTART_DEMAND(finished.finished, "results of unfinished job " + finished.job_id);
  JobResults results = std::move(finished.results);
  results.episodes = std::move(finished.episodes);
  return results;
}

}  // namespace headstart::farm
