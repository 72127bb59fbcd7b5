#include "farm/jobs.hpp"

#include "core/error.hpp"
#include "tasks/scripted_play.hpp"

namespace headstart::farm {

namespace {

class ScriptedJob final : public Job {
 public:
  ScriptedJob(const JobSpec& job, const ExperimentSpec& experiment)
      : world_(experiment.world), run_seed_(experiment.seed), seed_index_(job.seed_index) {
    spec_.behaviour = tasks::ParseScriptedBehaviour(job.agent);
    spec_.episode_seconds = job.config->GetDouble("scripted.episode_seconds");
    spec_.decision_hz = job.config->GetDouble("scripted.decision_hz");
  }

  tasks::EpisodeRecord RunEpisode(std::int64_t episode) override {
    return tasks::RunScriptedEpisode(world_, spec_, run_seed_, seed_index_, episode);
  }

  void CollectResults(JobResults&) const override {}

 private:
  std::shared_ptr<const sim::WorldSpec> world_;
  tasks::ScriptedPlaySpec spec_;
  std::uint64_t run_seed_;
  std::int64_t seed_index_;
};

}  // namespace

std::unique_ptr<Job> MakeJob(const JobSpec& job, const ExperimentSpec& experiment,
                             const FinishedJobs& /*dependencies*/) {
  if (job.task == "scripted") return std::make_unique<ScriptedJob>(job, experiment);
  HEADSTART_DEMAND(false, "no job kind for task '" + job.task + "'");
}

}  // namespace headstart::farm
