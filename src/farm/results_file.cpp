#include "farm/results_file.hpp"

#include <algorithm>

#include "core/error.hpp"
#include "farm/checkpoint.hpp"
#include "farm/summary.hpp"
#include "farm/task_kinds.hpp"
#include "io/results_layout.hpp"

#ifndef HEADSTART_VERSION
#define HEADSTART_VERSION "0.0.0"
#endif

namespace headstart::farm {

io::Table EpisodesTable(const std::vector<tasks::EpisodeRecord>& episodes) {
  std::vector<std::int64_t> episode, decisions, goals;
  std::vector<std::string> phase;
  std::vector<double> return_value, mean_reward, final_reward, sim_seconds;
  const std::size_t extra = episodes.empty() ? 0 : episodes.front().measurements.size();
  std::vector<std::vector<double>> measurements(extra);
  for (const auto& e : episodes) {
    episode.push_back(e.episode);
    phase.push_back(e.phase);
    decisions.push_back(e.decisions);
    return_value.push_back(e.return_value);
    mean_reward.push_back(e.mean_reward);
    final_reward.push_back(e.final_reward);
    goals.push_back(e.goals);
    sim_seconds.push_back(e.sim_seconds);
    HEADSTART_DEMAND(e.measurements.size() == extra,
                     "episodes of one job measure different things");
    for (std::size_t m = 0; m < extra; ++m) {
      HEADSTART_DEMAND(e.measurements[m].first == episodes.front().measurements[m].first,
                       "measurement names differ between episodes");
      measurements[m].push_back(e.measurements[m].second);
    }
  }
  io::Table table;
  namespace l = io::layout;
  table.columns = {{l::kEpisodeColumn, episode},
                   {l::kPhaseColumn, phase},
                   {l::kDecisionsColumn, decisions},
                   {l::kReturnColumn, return_value},
                   {l::kMeanRewardColumn, mean_reward},
                   {l::kFinalRewardColumn, final_reward},
                   {l::kGoalsColumn, goals},
                   {l::kSimSecondsColumn, sim_seconds}};
  for (std::size_t m = 0; m < extra; ++m) {
    table.columns.push_back({episodes.front().measurements[m].first, std::move(measurements[m])});
  }
  return table;
}

bool AffectsResults(const std::string& key) {
  return key != "run.threads" && key.rfind("checkpoint.", 0) != 0;
}

std::string ResultsConfigText(const io::Config& config) {
  io::Config normalised = config;
  for (const io::KeySpec& key : ExperimentSchema().keys()) {
    if (!AffectsResults(key.name))
      normalised = normalised.With(key.name, key.default_value, "results");
  }
  return normalised.ToIni();
}

namespace {

// Keys of the job's own task section and of the shared sections, with their typed values.
void WriteJobParameters(io::H5File& file, const std::string& group, const JobSpec& job) {
  const io::Config& c = *job.config;
  for (const io::KeySpec& key : ExperimentSchema().keys()) {
    const std::string section = key.name.substr(0, key.name.find('.'));
    if (section != job.task) continue;
    switch (key.type) {
      case io::KeyType::kInt:
        file.SetAttribute(group, key.name, c.GetInt(key.name));
        break;
      case io::KeyType::kDouble:
        file.SetAttribute(group, key.name, c.GetDouble(key.name));
        break;
      case io::KeyType::kBool:
        file.SetAttribute(group, key.name, static_cast<std::int64_t>(c.GetBool(key.name)));
        break;
      case io::KeyType::kString:
        file.SetAttribute(group, key.name, c.GetString(key.name));
        break;
    }
  }
  for (const auto& [key, value] : job.sweep_point) file.SetAttribute(group, "sweep:" + key, value);
}

// What the summaries read of job `job` (its episode rows and the matrices and attributes its
// task's summaries name), read back from the results file being written.
JobResults SummaryInputs(const io::H5File& file, const JobSpec& job) {
  const std::string group = "/jobs/" + job.id;
  JobResults r;
  r.episodes = EpisodesFromTable(file.ReadTable(group + "/episodes"));
  const TaskKind* kind = FindTaskKind(job.task);
  if (!kind) return r;
  for (const std::string& name : kind->summary_matrices) {
    if (file.Exists(group + "/" + name))
      r.matrices.emplace_back(name, file.ReadMatrix(group + "/" + name));
  }
  const std::vector<std::string> stored = file.AttributeNames(group);
  for (const std::string& name : kind->summary_attributes) {
    if (std::find(stored.begin(), stored.end(), name) != stored.end()) {
      r.attributes.emplace_back("", name, file.GetAttribute(group, name));
    }
  }
  return r;
}

}  // namespace

void WriteResultsFile(const std::string& path, const ExperimentSpec& experiment,
                      const JobResultsView& results, const std::vector<JobTiming>& timing,
                      const RunTiming& run_timing) {
  HEADSTART_DEMAND(results.size() == experiment.jobs.size() && timing.size() == results.size(),
                   "one result per job");
  io::WriteFileAtomically(path, [&](io::H5File& file) {
    file.SetAttribute("/", "format_version", kResultsFormatVersion);
    file.SetAttribute("/", "headstart_version", std::string(HEADSTART_VERSION));
    file.SetAttribute("/", "config", ResultsConfigText(*experiment.config));
    file.SetAttribute("/", "seed", static_cast<std::int64_t>(experiment.seed));
    file.SetAttribute("/", "seeds", experiment.seeds);
    file.SetAttribute("/", "name", experiment.name);
    // Which build, machine and inputs made the file (differs between builds: excluded like /timing
    // when comparing runs of two builds).
    if (!experiment.provenance.build.empty()) io::WriteProvenance(file, experiment.provenance);
    file.CreateGroup("/timing");
    file.SetAttribute("/timing", "created", run_timing.created_utc);
    file.SetAttribute("/timing", "wall_seconds", run_timing.wall_seconds);
    file.SetAttribute("/timing", "threads", static_cast<std::int64_t>(run_timing.threads));
    file.CreateGroup("/jobs");
    for (std::size_t i = 0; i < results.size(); ++i) {
      const JobSpec& job = experiment.jobs[i];
      const JobResults& r = results[i];
      const std::string group = "/jobs/" + job.id;
      file.CreateGroup(group);
      file.SetAttribute(group, "task", job.task);
      file.SetAttribute(group, "robot", job.robot);
      file.SetAttribute(group, "agent", job.agent);
      file.SetAttribute(group, "seed_index", job.seed_index);
      file.SetAttribute(group, "episodes", job.episodes);
      WriteJobParameters(file, group, job);
      file.WriteTable(group + "/episodes", EpisodesTable(r.episodes));
      for (const auto& [name, values] : r.matrices) file.WriteMatrix(group + "/" + name, values);
      for (const auto& [name, values] : r.int_arrays) file.WriteInts(group + "/" + name, values);
      for (const auto& [name, values] : r.string_arrays)
        file.WriteStrings(group + "/" + name, values);
      for (const auto& [object, name, value] : r.attributes) {
        file.SetAttribute(object.empty() ? group : group + "/" + object, name, value);
      }
      file.CreateGroup(group + "/timing");
      file.SetAttribute(group + "/timing", "wall_seconds", timing[i].wall_seconds);
      file.SetAttribute(group + "/timing", "episodes_per_second", timing[i].episodes_per_second);
    }
    // Jobs loaded on demand (a run's checkpoints, a merge's shards) are loaded once, above: the
    // summaries, which pass over the jobs several times, read them back from this file instead,
    // a few at a time.
    const JobResultsView written(
        results.size(), [&](std::size_t i) { return SummaryInputs(file, experiment.jobs[i]); });
    file.CreateGroup("/summary");
    // Task tables first (Table 2 before its curve), the generic per-episode tables last.
    std::vector<SummaryTable> summaries =
        BuildSummaries(experiment, results.loads_on_demand() ? written : results);
    std::stable_partition(summaries.begin(), summaries.end(), [](const SummaryTable& t) {
      return t.name.size() < 9 || t.name.compare(t.name.size() - 9, 9, "_episodes") != 0;
    });
    for (std::size_t i = 0; i < summaries.size(); ++i) {
      const std::string table_path = "/summary/" + summaries[i].name;
      file.WriteTable(table_path, summaries[i].table);
      file.SetAttribute(table_path, "title", summaries[i].title);
      file.SetAttribute(table_path, "order", static_cast<std::int64_t>(i));
    }
  });
}

}  // namespace headstart::farm
