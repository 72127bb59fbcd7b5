#include "farm/shard.hpp"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <iostream>
#include <map>
#include <numeric>
#include <optional>
#include <regex>

#include "core/error.hpp"
#include "farm/checkpoint.hpp"
#include "farm/progress.hpp"
#include "farm/provenance.hpp"
#include "farm/results_file.hpp"
#include "farm/run_folder.hpp"
#include "farm/run_job.hpp"
#include "io/h5.hpp"
#include "io/provenance.hpp"

#ifndef HEADSTART_VERSION
#define HEADSTART_VERSION "0.0.0"
#endif

namespace headstart::farm {

namespace fs = std::filesystem;

ShardId ParseShard(const std::string& text, const std::string& what) {
  static const std::regex pattern("([0-9]{1,6})/([0-9]{1,6})");
  std::smatch match;
  ShardId shard;
  if (std::regex_match(text, match, pattern)) {
    shard.index = std::stoi(match[1]);
    shard.count = std::stoi(match[2]);
    if (shard.index >= 1 && shard.index <= shard.count && shard.count <= kMaxShards) return shard;
  }
  throw InputError(what + " '" + text.substr(0, 40) + "': expected K/N with 1 <= K <= N <= " +
                   std::to_string(kMaxShards) + " (shard K of N, e.g. 1/3)");
}

std::string ShardFolderName(const ShardId& shard) {
  return "shard-" + std::to_string(shard.index) + "-of-" + std::to_string(shard.count);
}

std::optional<ShardId> ShardOfFolderName(const std::string& name) {
  static const std::regex pattern("shard-([0-9]{1,6})-of-([0-9]{1,6})");
  std::smatch match;
  if (!std::regex_match(name, match, pattern)) return std::nullopt;
  return ShardId{std::stoi(match[1]), std::stoi(match[2])};
}

std::vector<int> PartitionJobs(const ExperimentSpec& experiment, int count) {
  HEADSTART_DEMAND(count >= 1, "partition into at least one shard");
  const std::size_t n = experiment.jobs.size();
  // Union-find over "depends on": a component is an expert with every learner that reads it.
  std::vector<std::size_t> parent(n);
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  const auto find = [&](std::size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  std::map<std::string, std::size_t> index_of;
  for (std::size_t i = 0; i < n; ++i) index_of[experiment.jobs[i].id] = i;
  for (std::size_t i = 0; i < n; ++i) {
    for (const std::string& dep : experiment.jobs[i].depends_on) {
      const std::size_t a = find(i), b = find(index_of.at(dep));
      if (a != b) parent[std::max(a, b)] = std::min(a, b);  // the root is the component's first job
    }
  }
  struct Component {
    std::size_t first = 0;
    double cost = 0.0;
    std::vector<std::size_t> jobs;
  };
  std::map<std::size_t, Component> components;
  for (std::size_t i = 0; i < n; ++i) {
    Component& c = components[find(i)];
    c.first = find(i);
    c.cost += experiment.jobs[i].cost_estimate;
    c.jobs.push_back(i);
  }
  // Tasks in the order they first appear; a component belongs to its first job's task.
  std::vector<std::string> tasks;
  std::map<std::string, std::vector<const Component*>> by_task;
  std::map<std::string, double> task_total;
  for (const auto& [root, c] : components) {
    const std::string& task = experiment.jobs[c.first].task;
    if (!by_task.count(task)) tasks.push_back(task);
    by_task[task].push_back(&c);
    task_total[task] += c.cost;
  }
  std::vector<int> shard_of(n, 0);
  std::vector<double> earlier(static_cast<std::size_t>(count),
                              0.0);  // share of the tasks dealt so far
  for (const std::string& task : tasks) {
    std::vector<const Component*>& list = by_task[task];
    std::stable_sort(list.begin(), list.end(),
                     [](const Component* a, const Component* b) { return a->cost > b->cost; });
    std::vector<double> load(static_cast<std::size_t>(count), 0.0);
    for (const Component* c : list) {
      std::size_t best = 0;
      for (std::size_t s = 1; s < load.size(); ++s) {
        if (load[s] < load[best] || (load[s] == load[best] && earlier[s] < earlier[best])) best = s;
      }
      load[best] += c->cost;
      for (const std::size_t j : c->jobs) shard_of[j] = static_cast<int>(best);
    }
    const double total = task_total[task] > 0 ? task_total[task] : 1.0;
    for (std::size_t s = 0; s < load.size(); ++s) earlier[s] += load[s] / total;
  }
  return shard_of;
}

std::vector<std::size_t> ShardJobs(const ExperimentSpec& experiment, const ShardId& shard) {
  const std::vector<int> partition = PartitionJobs(experiment, shard.count);
  std::vector<std::size_t> jobs;
  for (std::size_t i = 0; i < partition.size(); ++i) {
    if (partition[i] == shard.index - 1) jobs.push_back(i);
  }
  return jobs;
}

std::vector<double> ShardWork(const ExperimentSpec& experiment, const std::vector<int>& partition,
                              int count, const std::map<std::string, double>& rates) {
  std::vector<double> work(static_cast<std::size_t>(count), 0.0);
  for (std::size_t i = 0; i < partition.size(); ++i) {
    const auto rate = rates.find(experiment.jobs[i].task);
    work[static_cast<std::size_t>(partition[i])] +=
        experiment.jobs[i].cost_estimate * (rate == rates.end() ? 1.0 : rate->second);
  }
  return work;
}

void WriteShardManifest(const fs::path& shard_dir, const ShardManifest& manifest) {
  io::WriteFileAtomically((shard_dir / kShardManifest).string(), [&](io::H5File& file) {
    file.SetAttribute("/", "format_version", kResultsFormatVersion);
    file.SetAttribute("/", "headstart_version", manifest.headstart_version);
    file.SetAttribute("/", "shard_index", static_cast<std::int64_t>(manifest.shard.index));
    file.SetAttribute("/", "shard_count", static_cast<std::int64_t>(manifest.shard.count));
    file.SetAttribute("/", "jobs", manifest.jobs);
    file.SetAttribute("/", "wall_seconds", manifest.wall_seconds);
    file.SetAttribute("/", "threads", static_cast<std::int64_t>(manifest.threads));
  });
}

namespace {

// The merged run's provenance: the shards' build and inputs, which must be one build's (as a
// resume must); hosts may differ (a cluster's nodes) and are all listed, and so are the builds
// that resumed a shard with --force (that shard's results mix programs, as a forced resume's
// do). Config files are not compared here: their results-affecting keys are (CheckSameConfig),
// so that a comment edited between two shards' starts does not block the merge. Empty when the
// shards predate provenance.txt. What differs is added to problems.
io::Provenance MergedProvenance(const std::map<int, fs::path>& shards,
                                std::vector<std::string>& problems) {
  std::optional<io::Provenance> merged;
  std::vector<std::string> hosts;
  std::string first_name, forced;
  for (const auto& [k, folder] : shards) {
    const std::optional<io::Provenance> read = ReadRunProvenance(folder.string());
    if (!read) continue;
    const std::string name = folder.filename().string();
    if (const std::string* host = read->Find("host");
        host && std::find(hosts.begin(), hosts.end(), *host) == hosts.end()) {
      hosts.push_back(*host);
    }
    if (const std::string* history = read->Find(kResumedByOtherBuilds))
      forced += (forced.empty() ? "" : " | ") + name + ": " + *history;
    const io::Provenance p = WithoutResumeHistory(*read);
    if (!merged) {
      merged = p;
      first_name = name;
      continue;
    }
    if (const std::string mismatch = ShardStartMismatch(*merged, first_name, p, name);
        !mismatch.empty())
      problems.push_back(mismatch);
  }
  if (!merged) return {};
  std::string host_list;
  for (const std::string& h : hosts) host_list += (host_list.empty() ? "" : ", ") + h;
  for (auto& [name, value] : merged->build) {
    if (name == "host") value = host_list;
  }
  if (!forced.empty()) merged->build.emplace_back(kResumedByOtherBuilds, forced);
  return *merged;
}

ShardManifest ReadShardManifest(const fs::path& path) {
  const io::H5File file(path.string(), io::H5File::Mode::kReadOnly);
  ShardManifest m;
  try {
    m.headstart_version = std::get<std::string>(file.GetAttribute("/", "headstart_version"));
    m.shard.index = static_cast<int>(std::get<std::int64_t>(file.GetAttribute("/", "shard_index")));
    m.shard.count = static_cast<int>(std::get<std::int64_t>(file.GetAttribute("/", "shard_count")));
    m.jobs = std::get<std::int64_t>(file.GetAttribute("/", "jobs"));
    m.wall_seconds = std::get<double>(file.GetAttribute("/", "wall_seconds"));
    m.threads = static_cast<int>(std::get<std::int64_t>(file.GetAttribute("/", "threads")));
  } catch (const std::bad_variant_access&) {
    throw InputError(path.string() +
                     ": not a headstart shard manifest (attributes of the wrong type)");
  } catch (const InternalError& error) {
    throw InputError(path.string() + ": damaged shard manifest: " + error.what());
  }
  return m;
}

std::string Join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

}  // namespace

fs::path MergeShards(const fs::path& dir, const fs::path& out_dir) {
  std::error_code error;
  if (!fs::is_directory(dir, error))
    throw InputError(dir.string() + ": no such folder (merge needs the --out of the shards)");
  // Every shard folder, by count and index.
  std::map<int, std::map<int, fs::path>> found;  // count -> index -> folder
  std::vector<std::string> problems;
  for (const auto& entry : fs::directory_iterator(dir, error)) {
    const std::string name = entry.path().filename().string();
    const std::optional<ShardId> shard = ShardOfFolderName(name);
    if (!entry.is_directory() || !shard) continue;
    const int index = shard->index, count = shard->count;
    if (found[count].count(index)) {
      problems.push_back("shard " + std::to_string(index) + "/" + std::to_string(count) +
                         " is there twice (" + found[count][index].filename().string() + ", " +
                         name + ")");
    }
    found[count][index] = entry.path();
  }
  if (found.empty()) {
    throw InputError(dir.string() +
                     ": holds no shard-K-of-N folders; run the shards first "
                     "(headstart run CONFIG... --shard K/N --out " +
                     dir.string() + ")");
  }
  if (found.size() > 1) {
    std::vector<std::string> counts;
    for (const auto& [count, shards] : found)
      counts.push_back(std::to_string(shards.size()) + " of N = " + std::to_string(count));
    throw InputError(dir.string() + ": holds shards of different runs (" + Join(counts) +
                     "); merge the shards of one N only (nothing was written)");
  }
  const int count = found.begin()->first;
  const std::map<int, fs::path>& shards = found.begin()->second;
  std::vector<std::string> missing, unfinished, other_version;
  for (int k = 1; k <= count; ++k) {
    const auto it = shards.find(k);
    if (it == shards.end()) {
      missing.push_back(std::to_string(k) + "/" + std::to_string(count));
      continue;
    }
    if (!fs::exists(it->second / kShardManifest)) {
      unfinished.push_back(it->second.filename().string());
      continue;
    }
    const ShardManifest m = ReadShardManifest(it->second / kShardManifest);
    if (m.shard.index != k || m.shard.count != count) {
      problems.push_back(it->second.filename().string() + " holds the manifest of shard " +
                         m.shard.text());
    }
    if (m.headstart_version != HEADSTART_VERSION) {
      other_version.push_back(it->second.filename().string() + " (" + m.headstart_version + ")");
    }
  }
  for (const auto& [k, folder] : shards) {
    if (k < 1 || k > count)
      problems.push_back(folder.filename().string() + " is not a shard of " +
                         std::to_string(count));
  }
  if (!missing.empty()) problems.push_back("missing shards " + Join(missing));
  if (!unfinished.empty()) {
    problems.push_back("unfinished shards " + Join(unfinished) + " (no " + kShardManifest +
                       ": still running or interrupted; continue them with --resume-if-present)");
  }
  if (!other_version.empty()) {
    problems.push_back("shards of another headstart version than this one (" +
                       std::string(HEADSTART_VERSION) + "): " + Join(other_version));
  }
  const auto fail = [&] {
    std::string text;
    for (const auto& p : problems) text += "\n  " + p;
    throw InputError(dir.string() + ": cannot merge (nothing was written):" + text);
  };
  if (!problems.empty()) fail();

  // One config for all: the first shard's, and every other's results-affecting keys equal to it.
  const fs::path first_config = shards.begin()->second / "config.ini";
  if (!fs::exists(first_config))
    throw InputError(first_config.string() + ": missing (nothing was written)");
  auto config = std::make_shared<const io::Config>(
      io::LoadConfig(ExperimentSchema(), {first_config.string()}, {}));
  for (const auto& [k, folder] : shards) {
    try {
      if (!fs::exists(folder / "config.ini"))
        throw InputError((folder / "config.ini").string() + ": missing");
      CheckSameConfig(folder / "config.ini", *config, "the shards were not run with one config:");
    } catch (const InputError& e) {
      problems.push_back(folder.filename().string() + ": " + e.what());
    }
  }
  if (!problems.empty()) fail();
  ExperimentSpec experiment = BuildExperiment(config);
  experiment.provenance = MergedProvenance(shards, problems);
  if (!problems.empty()) fail();
  const std::vector<int> partition = PartitionJobs(experiment, count);
  const auto checkpoint_of = [&](std::size_t i) {
    return shards.at(partition[i] + 1) / "jobs" / (experiment.jobs[i].id + ".h5");
  };
  std::vector<std::string> absent;
  for (std::size_t i = 0; i < experiment.jobs.size(); ++i) {
    if (!fs::exists(checkpoint_of(i)))
      absent.push_back(shards.at(partition[i] + 1).filename().string() + "/jobs/" +
                       experiment.jobs[i].id + ".h5");
  }
  if (!absent.empty()) {
    problems.push_back(
        std::to_string(absent.size()) + " finished job file(s) missing: " +
        Join(std::vector<std::string>(absent.begin(),
                                      absent.begin() + std::min<std::size_t>(absent.size(), 5))) +
        (absent.size() > 5 ? ", ..." : ""));
    fail();
  }

  const fs::path out = out_dir.empty() ? dir : out_dir;
  // Another folder must hold no run of its own: results.h5 beside an unfinished run's config.ini
  // and checkpoints (or beside other shards) would be reported as theirs and block their resume.
  if (!out_dir.empty() && fs::is_directory(out, error) && !fs::equivalent(out, dir, error) &&
      !fs::exists(out / "results.h5", error)) {  // that one is named below
    // An earlier merge of this run (its results.h5 removed to merge again) left its config.ini
    // and provenance.txt: that folder is this run's.
    for (const auto& entry : fs::directory_iterator(out, error)) {
      const std::string name = entry.path().filename().string();
      if (name == "jobs" || ShardOfFolderName(name)) {
        throw InputError(out.string() + ": holds a run of its own (" + name +
                         "); merge into a new or empty --out (nothing was written)");
      }
    }
    if (fs::exists(out / "config.ini", error)) {
      CheckSameConfig(out / "config.ini", *config,
                      "merge --out " + out.string() +
                          " holds another run (its config.ini; nothing was written):");
    }
  }
  fs::create_directories(out, error);
  if (!fs::is_directory(out))
    throw InputError(out.string() + ": cannot create the output folder: " + error.message());
  const FolderLock lock(out);
  const fs::path results_path = out / "results.h5";
  if (fs::exists(results_path)) {
    throw InputError(results_path.string() +
                     ": already there; merge into another --out (nothing was written)");
  }
  RemoveStaleTemporaries(out);
  // Timing of the merged run: the shards' wall times are separate processes; keep the longest.
  RunTiming run_timing;
  run_timing.created_utc = UtcNow("%Y-%m-%dT%H:%M:%SZ");
  std::vector<JobTiming> timing(experiment.jobs.size());
  for (const auto& [k, folder] : shards) {
    const ShardManifest m = ReadShardManifest(folder / kShardManifest);
    run_timing.wall_seconds = std::max(run_timing.wall_seconds, m.wall_seconds);
    run_timing.threads = std::max(run_timing.threads, m.threads);
  }
  const JobResultsView results(experiment.jobs.size(), [&](std::size_t i) {
    auto saved = [&] {
      try {
        return ReadJobCheckpoint(checkpoint_of(i).string(), experiment.jobs[i].id);
      } catch (const InputError& damaged) {
        const fs::path& shard_dir = shards.at(partition[i] + 1);
        throw InputError(std::string(damaged.what()) + " (remove it and " +
                         (shard_dir / kShardManifest).string() +
                         ", then run that shard again with --shard " +
                         std::to_string(partition[i] + 1) + "/" + std::to_string(count) +
                         " --resume: the job runs again; nothing was written)");
      }
    }();
    if (saved) RequireCheckpointOf(*saved, experiment.jobs[i], checkpoint_of(i).string());
    if (!saved || !saved->finished)
      throw InputError(checkpoint_of(i).string() + ": the job has not finished");
    const double wall = saved->wall_seconds;
    timing[i] = {wall, wall > 0 ? static_cast<double>(experiment.jobs[i].episodes) / wall : 0.0};
    return ResultsOf(std::move(*saved));
  });
  // A big sweep's merge reads thousands of checkpoints (47 s for 4200 jobs): said before it starts.
  std::cerr << "merge: writing " << results_path.string() << " from " << experiment.jobs.size()
            << " job checkpoints of " << count << " shards\n";
  // Timing is read while the jobs are written: WriteResultsFile reads job i before writing its
  // timing.
  WriteResultsFile(results_path.string(), experiment, results, timing, run_timing);
  if (!fs::exists(out / "config.ini")) WriteTextAtomically(out / "config.ini", config->ToIni());
  if (!fs::exists(out / "provenance.txt")) WriteRunProvenance(out.string(), experiment);
  return results_path;
}

}  // namespace headstart::farm
