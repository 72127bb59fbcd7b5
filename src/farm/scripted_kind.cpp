// Scripted play as a farm task: the smoke job, and the world/camera/filter figures without
// learning.

#include <cmath>
#include <sstream>

#include "agents/scripted_agents.hpp"
#include "core/error.hpp"
#include "farm/job_world.hpp"
#include "farm/task_kinds.hpp"
#include "sim/robot_model.hpp"
#include "sim/world.hpp"
#include "tasks/episode_loop.hpp"
#include "tasks/scripted_play.hpp"

namespace headstart::farm {

namespace {

tasks::ScriptedPlaySpec SpecFromConfig(const JobSpec& job) {
  tasks::ScriptedPlaySpec spec;
  spec.behaviour = tasks::ParseScriptedBehaviour(job.agent);
  spec.episode_seconds = job.config->GetDouble("scripted.episode_seconds");
  spec.decision_hz = job.config->GetDouble("scripted.decision_hz");
  spec.weights = UncertaintyWeightsFrom(*job.config);
  return spec;
}

// One behaviour agent drives every robot on the field.
class ScriptedJob final : public Job {
 public:
  ScriptedJob(const JobSpec& job, const ExperimentSpec& experiment)
      : world_(WorldFor(job, experiment)),
        run_seed_(experiment.seed),
        seed_index_(job.seed_index),
        env_(world_, SpecFromConfig(job)),
        agent_(tasks::ParseScriptedBehaviour(job.agent), world_->field,
               tasks::ScriptedPlayEnv::RobotCount(*world_)),
        slots_(static_cast<std::size_t>(tasks::ScriptedPlayEnv::RobotCount(*world_))) {
    for (tasks::AgentSlot& slot : slots_) slot.agent = &agent_;
  }

  tasks::EpisodeRecord RunEpisode(std::int64_t episode) override {
    return tasks::RunEpisode(env_, {run_seed_, seed_index_, episode}, slots_, false);
  }

  void CollectResults(JobResults&) const override {}
  void SetObserver(tasks::EpisodeObserver* observer) override { env_.SetObserver(observer); }

 private:
  std::shared_ptr<const sim::WorldSpec> world_;
  std::uint64_t run_seed_;
  std::int64_t seed_index_;
  tasks::ScriptedPlayEnv env_;
  agents::ScriptedAgent agent_;
  std::vector<tasks::AgentSlot> slots_;
};

// The camera rate scripted play steps by: ScriptedPlayEnv::Frame advances the world by the
// humanoid camera's period.
double ScriptedCameraHz() { return sim::DefaultCamera(sim::RobotKind::kHumanoid).rate_hz; }

// Its frame rate at a physics rate: the whole physics steps covering a camera period (World's
// StepsCovering), e.g. 25 Hz at physics.hz = 100.
double ScriptedFrameHz(double physics_hz) {
  return physics_hz /
         static_cast<double>(sim::StepsCovering(1.0 / ScriptedCameraHz(), 1.0 / physics_hz));
}

void AddScriptedKeys(io::ConfigSchema& s) {
  const tasks::ScriptedPlaySpec d;
  AddTaskSwitchKeys(s, "scripted",
                    "Run scripted-play jobs (every robot on the field follows a fixed "
                    "behaviour; no learning).",
                    "chase,wander",
                    "Comma-separated behaviours, one job each: chase (walk at the ball), wander "
                    "(random waypoints).");
  s.Add(io::IntKey("scripted.episodes", 4, "1", "Episodes per scripted job.", 1, 1000000));
  s.Add(io::DoubleKey("scripted.episode_seconds", d.episode_seconds, "s",
                      "Simulated seconds per scripted episode.", 0.1, 3600));
  // A robot decides at a camera frame (the task steps frame by frame), so no faster than the
  // cameras run: above that it would decide at their rate, silently.
  s.Add(io::DoubleKey("scripted.decision_hz", d.decision_hz, "Hz",
                      "Behaviour updates per simulated second, each at a camera frame (a rate "
                      "that is not the cameras' rate / n keeps its mean on the nearest frames).",
                      0.1, ScriptedCameraHz()));
}

// A scripted robot decides at a camera frame: a faster rate would run at the frames' rate.
void CheckScriptedRate(const io::Config& c) {
  const double frame_hz = ScriptedFrameHz(c.GetDouble("physics.hz"));
  if (c.GetDouble("scripted.decision_hz") <= frame_hz * (1.0 + 1e-12)) return;
  std::ostringstream error;
  error.precision(6);
  error << c.PlaceOf({"scripted.decision_hz", "physics.hz"})
        << ": scripted.decision_hz = " << c.GetText("scripted.decision_hz") << " ("
        << c.Origin("scripted.decision_hz") << ") exceeds the cameras' " << frame_hz
        << " Hz at physics.hz = " << c.GetText("physics.hz") << " (" << c.Origin("physics.hz")
        << "): a scripted robot decides at a camera frame; allowed "
        << *ExperimentSchema().Find("scripted.decision_hz")->min << " .. " << frame_hz;
  throw InputError(error.str());
}

void ExpandScripted(ExperimentSpec& spec) {
  const io::Config& c = *spec.config;
  if (!c.GetBool("scripted.enabled")) return;
  ExpandTask(spec, "scripted", ListValue(c, "scripted.agents", tasks::ScriptedBehaviourNames()),
             [](JobSpec& job) {
               CheckScriptedRate(*job.config);
               job.robot = "both";
               job.episodes = job.config->GetInt("scripted.episodes");
               job.cost_estimate = static_cast<double>(job.episodes) *
                                   job.config->GetDouble("scripted.episode_seconds");
             });
}

}  // namespace

TaskKind ScriptedTaskKind() {
  TaskKind kind;
  kind.name = "scripted";
  kind.add_keys = AddScriptedKeys;
  kind.expand = ExpandScripted;
  kind.make_job = [](const JobSpec& job, const ExperimentSpec& experiment, const FinishedJobs&) {
    return std::unique_ptr<Job>(std::make_unique<ScriptedJob>(job, experiment));
  };
  kind.add_summaries = nullptr;
  return kind;
}

}  // namespace headstart::farm
