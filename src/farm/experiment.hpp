#pragma once
// The experiment: every config key the farm understands (the schema), and the validated
// ExperimentSpec built from a Config: run settings, the shared world spec, and the job list
// expanded over tasks x agents x sweep points x seeds.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "farm/job.hpp"
#include "io/config.hpp"
#include "io/provenance.hpp"
#include "perception/localisation_reward.hpp"
#include "sim/world.hpp"

namespace headstart::farm {

/// Longest run.name: runs/<name>-<UTC time> must fit the 255 bytes of a file name.
inline constexpr std::size_t kMaxRunNameLength = 200;

/// The schema of every key, built once (static storage: Configs point into it).
const io::ConfigSchema& ExperimentSchema();

struct ExperimentSpec {
  std::shared_ptr<const io::Config> config;  // as loaded (before sweep expansion)
  std::string name;
  std::uint64_t seed = 1;
  std::int64_t seeds = 1;
  int threads = 0;
  std::string assets_dir;
  std::shared_ptr<const sim::WorldSpec> world;
  std::vector<JobSpec> jobs;  // in a fixed, readable order; dependencies point backwards
  io::Provenance provenance;  // the build and input files (set by the command line; empty in tests)
  // What the config sets that the experiment ignores, for the command line to print as notes.
  std::vector<std::string> notes;

  std::int64_t total_episodes() const;
  const JobSpec* FindJob(const std::string& id) const;
};

/// Where robots/*.urdf are when run.assets is empty: $HEADSTART_ASSETS, else
/// PREFIX/share/headstart/assets of an installed executable (PREFIX/bin/headstart), else the source
/// tree's assets/.
std::string DefaultAssetsDir();

/// The file a path-valued key (an expert's results.h5 or demos.h5) names: the path as given when
/// it is absolute or exists relative to the working directory, else the file under the assets
/// folder (run.assets or DefaultAssetsDir) when that exists, so that the shipped
/// `demos/fsm_robosapien.h5` is found from any directory and by an installed executable; else the
/// path as given, for the reader's message to name.
std::string ResolveInputFile(const io::Config& config, const std::string& key);

/// Every URDF the experiment's jobs load (resolved paths, each once).
std::vector<std::string> UsedUrdfFiles(const ExperimentSpec& experiment);

/// Every expert file the experiment's jobs read (TaskKind::expert_file: dribble.expert_file of
/// a learner with dribble.expert = file or demos, duel.expert_file of a duel learner with
/// duel.expert = file), each once; files that do not exist are left out (the job that needs one
/// says so).
std::vector<std::string> UsedExpertFiles(const ExperimentSpec& experiment);

/// The eq. 2 weights from the [perception] keys (shared by every task).
perception::UncertaintyWeights UncertaintyWeightsFrom(const io::Config& config);

/// Builds the world spec from a config (loads and validates the URDFs: InputError on a bad one).
std::shared_ptr<const sim::WorldSpec> BuildWorldSpec(const io::Config& config);

/// How BuildExperiment checks the jobs: every job made once (each agent's and expert's values,
/// the expert files read), or every job but those whose expert file does not exist yet (teleop
/// records the demonstrations such a learner will read).
enum class JobChecks { kMakeEveryJob, kSkipMissingExpertFiles };

/// Validates cross-key constraints and expands the jobs. Throws InputError naming the key.
ExperimentSpec BuildExperiment(std::shared_ptr<const io::Config> config,
                               JobChecks checks = JobChecks::kMakeEveryJob);

/// The stable, readable, file-safe id of a job: task-agent[-key=value...]-sNN, e.g.
/// dribble-imitative-beta=0.5-expert=fsm-s03. The key is written without its section (with it
/// when two swept keys share a name); the value keeps letters, digits and . _ + - and writes
/// every other byte as %XX (so '=' is %3D, '/' %2F, a space %20). Different jobs never share an
/// id: tasks, agents and keys hold neither '-' nor '=' and a written value holds no '=', so the
/// pieces between '-' that hold an '=' are exactly the key=value pairs (see README, "Job ids").
std::string JobId(const std::string& task, const std::string& agent,
                  const std::vector<std::pair<std::string, std::string>>& sweep_point,
                  std::int64_t seed_index);

/// What a job's random streams are derived from (JobSpec::stream_key): the job id in the format
/// before ids separated key and value, task-agent[-keyvalue...]-sNN with the value's '-' written
/// 'm' and characters other than letters, digits, '.', '_' dropped. Kept so that renaming ids
/// changes no result; equal to JobId for a job without a sweep point.
std::string StreamKey(const std::string& task, const std::string& agent,
                      const std::vector<std::pair<std::string, std::string>>& sweep_point,
                      std::int64_t seed_index);

/// The most jobs one experiment may hold: every job is a JobSpec in memory (and a row of the dry
/// run's list), so a grid that multiplies to millions is refused before it is built, not left to
/// exhaust the machine. overnight.ini at 10x its seeds is 4200 jobs.
inline constexpr std::int64_t kMaxJobs = 100000;

/// Appends the jobs of one task: sweep points (the grid over [sweep] axes in the task's section or
/// a shared one: field, physics, humanoid, robosapien, camera, perception) x agents x seeds, with
/// ids task-agent[-key=value...]-sNN (JobId). `fill` sets robot, episodes, cost and dependencies.
/// Throws InputError when the task's grid (points x agents x seeds, counted before any job is
/// made) and the `jobs_elsewhere` jobs of other tasks (those of spec.jobs when it is the
/// experiment's own list) would exceed kMaxJobs.
void ExpandTask(ExperimentSpec& spec, const std::string& task,
                const std::vector<std::string>& agents, const std::function<void(JobSpec&)>& fill,
                std::size_t jobs_elsewhere = 0);

/// Splits a comma-separated list key into trimmed items; each must be one of `allowed` (if not
/// empty), and none may repeat. Throws InputError naming the key, its origin and the allowed items.
std::vector<std::string> ListValue(const io::Config& config, const std::string& key,
                                   const std::vector<std::string>& allowed);

}  // namespace headstart::farm
