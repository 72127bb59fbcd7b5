#include "farm/replay.hpp"

#include <fnmatch.h>

#include <algorithm>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <optional>
#include <sstream>

#include "core/error.hpp"
#include "farm/checkpoint.hpp"
#include "farm/experiment.hpp"
#include "farm/job_world.hpp"
#include "farm/jobs.hpp"
#include "farm/replay_recorder.hpp"
#include "io/config.hpp"

namespace headstart::farm {

namespace fs = std::filesystem;

namespace {

std::string JobList(const io::H5File& results) {
  const std::vector<std::string> jobs = results.Children("/jobs");
  std::string list;
  for (std::size_t i = 0; i < jobs.size() && i < 12; ++i) list += (i ? ", " : "") + jobs[i];
  if (jobs.size() > 12)
    list += ", ... (" + std::to_string(jobs.size()) + " jobs; headstart inspect lists them)";
  return list;
}

void RequireJob(const io::H5File& results, const std::string& job) {
  if (!results.IsGroup("/jobs"))
    throw InputError(results.path() + ": not a headstart results file (no /jobs group)");
  if (!results.IsGroup("/jobs/" + job)) {
    throw InputError(results.path() + ": no job '" + job + "'; it holds " + JobList(results));
  }
}

// The writer's types: 1-D integers (visits), float matrices, text arrays.
void ReadDataset(const io::H5File& results, const std::string& path, const std::string& name,
                 JobResults& out) {
  try {
    out.int_arrays.emplace_back(name, results.ReadInts(path));
    return;
  } catch (const InputError&) {
  }
  try {
    out.matrices.emplace_back(name, results.ReadMatrix(path));
    return;
  } catch (const InputError&) {
  }
  out.string_arrays.emplace_back(name, results.ReadStrings(path));
}

// Every dataset below a job's group except its episodes and timing, by path relative to the job.
void CollectDatasets(const io::H5File& results, const std::string& root,
                     const std::string& relative, JobResults& out) {
  const std::string group = relative.empty() ? root : root + "/" + relative;
  for (const std::string& child : results.Children(group)) {
    const std::string name = relative.empty() ? child : relative + "/" + child;
    const std::string path = root + "/" + name;
    if (name == "episodes" || name == "timing") continue;
    if (results.IsGroup(path)) {
      CollectDatasets(results, root, name, out);
    } else {
      ReadDataset(results, path, name, out);
    }
    for (const std::string& attribute : results.AttributeNames(path)) {
      out.attributes.emplace_back(name, attribute, results.GetAttribute(path, attribute));
    }
  }
}

std::string Number(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

std::int64_t ParseIndex(const std::string& text, const std::string& whole) {
  std::int64_t value = -1;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size() || value < 0) {
    throw InputError("--record " + whole + ": '" + text +
                     "' is not an episode index (allowed: JOB_PATTERN:EPISODES with EPISODES like "
                     "0,5,10-12, all or last)");
  }
  return value;
}

}  // namespace

FinishedRun OpenFinishedRun(const std::string& dir) {
  if (!fs::is_directory(dir)) throw InputError(dir + ": no such run folder");
  FinishedRun folder{dir, (fs::path(dir) / "config.ini").string(),
                     (fs::path(dir) / "results.h5").string()};
  if (!fs::is_regular_file(folder.config_path))
    throw InputError(dir + ": no config.ini, so this is not a run folder");
  if (!fs::is_regular_file(folder.results_path)) {
    throw InputError(dir + ": no results.h5 (the run has not finished; resume it first)");
  }
  return folder;
}

tasks::EpisodeRecord StoredEpisode(const io::H5File& results, const std::string& job,
                                   std::int64_t episode) {
  RequireJob(results, job);
  const std::string path = "/jobs/" + job + "/episodes";
  if (!results.Exists(path))
    throw InputError(results.path() + ": job '" + job + "' has no episodes table");
  const std::vector<tasks::EpisodeRecord> rows = EpisodesFromTable(results.ReadTable(path));
  if (episode < 0 || episode >= static_cast<std::int64_t>(rows.size())) {
    throw InputError(results.path() + ": job '" + job + "' has no episode " +
                     std::to_string(episode) + " (it has episodes 0.." +
                     std::to_string(static_cast<std::int64_t>(rows.size()) - 1) + ")");
  }
  const tasks::EpisodeRecord& row = rows[static_cast<std::size_t>(episode)];
  if (row.episode != episode) {
    throw InputError(results.path() + ": job '" + job + "' row " + std::to_string(episode) +
                     " holds episode " + std::to_string(row.episode));
  }
  return row;
}

JobResults StoredJobResults(const io::H5File& results, const std::string& job) {
  RequireJob(results, job);
  const std::string root = "/jobs/" + job;
  JobResults out;
  CollectDatasets(results, root, "", out);
  for (const std::string& attribute : results.AttributeNames(root)) {
    out.attributes.emplace_back("", attribute, results.GetAttribute(root, attribute));
  }
  if (results.Exists(root + "/episodes"))
    out.episodes = EpisodesFromTable(results.ReadTable(root + "/episodes"));
  return out;
}

std::string RowDifference(const tasks::EpisodeRecord& stored,
                          const tasks::EpisodeRecord& replayed) {
  struct Field {
    const char* name;
    double a, b;
  };
  const Field fields[] = {
      {"decisions", static_cast<double>(stored.decisions), static_cast<double>(replayed.decisions)},
      {"return", stored.return_value, replayed.return_value},
      {"goals", static_cast<double>(stored.goals), static_cast<double>(replayed.goals)},
      {"final_reward", stored.final_reward, replayed.final_reward},
  };
  bool differ = false;
  // Bit for bit: the same config and seeds give the same numbers (NaN equals NaN here).
  const auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  for (const Field& f : fields) differ = differ || !same(f.a, f.b);
  if (!differ) return "";
  std::string stored_line = "  stored (results.h5): ", replayed_line = "  replayed:            ";
  for (const Field& f : fields) {
    const std::string mark = same(f.a, f.b) ? "" : " *";
    stored_line += std::string(f.name) + " " + Number(f.a) + mark + "   ";
    replayed_line += std::string(f.name) + " " + Number(f.b) + mark + "   ";
  }
  return stored_line + "\n" + replayed_line + "\n  (* differs)";
}

bool RecordSpec::MatchesJob(const std::string& job) const {
  return ::fnmatch(job_pattern.c_str(), job.c_str(), 0) == 0;
}

bool RecordSpec::Records(std::int64_t episode, std::int64_t episodes_in_job) const {
  if (all) return true;
  if (last && episode == episodes_in_job - 1) return true;
  return std::any_of(ranges.begin(), ranges.end(), [&](const auto& range) {
    return episode >= range.first && episode <= range.second;
  });
}

RecordSpec ParseRecordSpec(const std::string& text) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size()) {
    throw InputError("--record " + text +
                     ": expected JOB_PATTERN:EPISODES, e.g. 'dribble-fsm-*:0,10-12', '*:last' or "
                     "'head-rl-s00:all'");
  }
  RecordSpec spec;
  spec.text = text;
  spec.job_pattern = text.substr(0, colon);
  std::stringstream items(text.substr(colon + 1));
  std::string item;
  while (std::getline(items, item, ',')) {
    if (item == "all") {
      spec.all = true;
    } else if (item == "last") {
      spec.last = true;
    } else if (const std::size_t dash = item.find('-'); dash != std::string::npos) {
      const std::int64_t from = ParseIndex(item.substr(0, dash), text),
                         to = ParseIndex(item.substr(dash + 1), text);
      if (to < from) throw InputError("--record " + text + ": range " + item + " runs backwards");
      spec.ranges.emplace_back(from, to);
    } else {
      const std::int64_t at = ParseIndex(item, text);
      spec.ranges.emplace_back(at, at);
    }
  }
  if (!spec.all && !spec.last && spec.ranges.empty())
    throw InputError("--record " + text + ": no episodes given");
  return spec;
}

void CheckRecordSpecs(const std::vector<RecordSpec>& specs, const ExperimentSpec& experiment) {
  for (const RecordSpec& spec : specs) {
    std::vector<const JobSpec*> matched;
    for (const JobSpec& job : experiment.jobs) {
      if (spec.MatchesJob(job.id)) matched.push_back(&job);
    }
    if (matched.empty()) {
      throw InputError("--record " + spec.text + ": the pattern '" + spec.job_pattern +
                       "' matches no job of this run (" + std::to_string(experiment.jobs.size()) +
                       " jobs, e.g. " +
                       (experiment.jobs.empty() ? std::string("none") : experiment.jobs[0].id) +
                       "; --dry-run lists them)");
    }
    // Every index or range it lists must be in some job it matches: "0,1000" on jobs of 100
    // episodes would otherwise record episode 0 and drop 1000 without a word.
    std::int64_t most = 0;
    for (const JobSpec* job : matched) most = std::max(most, job->episodes);
    const auto missing = [&](std::int64_t first, const std::string& what) {
      if (first < most) return;
      throw InputError("--record " + spec.text + ": no job it matches has episode " + what + " (" +
                       std::to_string(matched.size()) + " matched; the longest has " +
                       std::to_string(most) + (most == 1 ? " episode" : " episodes") +
                       (most > 0 ? ", 0.." + std::to_string(most - 1) : std::string()) + ")");
    };
    if (spec.all || spec.last) missing(0, spec.all ? "all" : "last");
    for (const auto& [first, last] : spec.ranges) {
      missing(first, first == last ? std::to_string(first)
                                   : std::to_string(first) + "-" + std::to_string(last));
    }
  }
}

Resimulation Resimulate(const FinishedRun& folder, const std::string& job_id, std::int64_t episode,
                        bool record) {
  const io::H5File results(folder.results_path, io::H5File::Mode::kReadOnly);
  StoredEpisode(results, job_id, episode);  // names a missing job or episode
  const std::vector<tasks::EpisodeRecord> rows =
      EpisodesFromTable(results.ReadTable("/jobs/" + job_id + "/episodes"));
  std::shared_ptr<const io::Config> config;
  try {
    config = std::make_shared<const io::Config>(
        io::LoadConfig(ExperimentSchema(), {folder.config_path}, {}));
  } catch (const InputError& e) {
    throw InputError(std::string(e.what()) +
                     " (the run's config no longer validates with this headstart)");
  }
  const ExperimentSpec experiment = BuildExperiment(config);
  const JobSpec* job = experiment.FindJob(job_id);
  if (job == nullptr) {
    throw InputError(folder.config_path + ": makes no job '" + job_id + "' although " +
                     folder.results_path + " holds it (the config or this headstart changed)");
  }
  std::vector<JobResults> dependencies;
  dependencies.reserve(job->depends_on.size());
  FinishedJobs finished;
  for (const std::string& dep : job->depends_on) {
    dependencies.push_back(StoredJobResults(results, dep));
    finished[dep] = &dependencies.back();
  }
  Resimulation out;
  out.job = *job;
  const std::unique_ptr<Job> made = MakeJob(*job, experiment, finished);
  std::optional<ReplayRecorder> recorder;
  if (record) recorder.emplace(WorldFor(*job, experiment));
  for (std::int64_t e = 0; e <= episode; ++e) {
    if (e == episode && recorder) made->SetObserver(&*recorder);
    out.replayed.push_back(made->RunEpisode(e));
    out.stored.push_back(rows[static_cast<std::size_t>(e)]);
    if (out.first_difference < 0) {
      out.difference = RowDifference(out.stored.back(), out.replayed.back());
      if (!out.difference.empty()) out.first_difference = e;
    }
  }
  made->SetObserver(nullptr);
  if (recorder) out.replay = recorder->Take();
  return out;
}

void DescribeReplay(io::Replay& replay, const std::string& run_name, const JobSpec& job,
                    const tasks::EpisodeRecord& row) {
  replay.title = job.id + " episode " + std::to_string(row.episode);
  replay.meta = {{"run", run_name},
                 {"task", job.task},
                 {"agent", job.agent},
                 {"robot", job.robot},
                 {"seed index", std::to_string(job.seed_index)},
                 {"phase", row.phase}};
  for (const auto& [key, value] : job.sweep_point) replay.meta.emplace_back(key, value);
  replay.result = {{"return", row.return_value},
                   {"decisions", static_cast<double>(row.decisions)},
                   {"goals", static_cast<double>(row.goals)},
                   {"final_reward", row.final_reward},
                   {"sim_seconds", row.sim_seconds}};
  // The head task's reward is the paper's eq. 2; the others' are their own task's reward.
  for (io::ReplayDecisions& d : replay.decisions)
    d.reward_name = job.task == "head" ? "R (eq. 2)" : "reward";
}

std::string ReplayPath(const std::string& run_dir, const std::string& job, std::int64_t episode,
                       const std::string& extension) {
  return (fs::path(run_dir) / "replays" / (job + "-e" + std::to_string(episode) + "." + extension))
      .string();
}

}  // namespace headstart::farm
