#include "farm/checkpoint.hpp"

#include <filesystem>

#include "core/error.hpp"
#include "farm/experiment.hpp"
#include "farm/results_file.hpp"
#include "io/provenance.hpp"
#include "io/results_layout.hpp"

namespace headstart::farm {

namespace {

// Result names hold '/' ("q/visits"); inside a checkpoint they are flat dataset names.
std::string Flatten(const std::string& name) {
  std::string out = name;
  for (char& c : out)
    if (c == '/') c = '|';
  return out;
}

std::string Unflatten(const std::string& name) {
  std::string out = name;
  for (char& c : out)
    if (c == '|') c = '/';
  return out;
}

template <class T>
const std::vector<T>& ColumnValues(const io::Table& table, const std::string& name) {
  const io::Column* column = table.Find(name);
  if (!column || !std::holds_alternative<std::vector<T>>(column->values)) {
    throw InputError("checkpoint episodes table: column '" + name +
                     "' is missing or of the wrong type");
  }
  return std::get<std::vector<T>>(column->values);
}

void WriteMatrices(io::H5File& file, const std::string& group,
                   const std::vector<std::pair<std::string, Eigen::MatrixXd>>& matrices) {
  file.CreateGroup(group);
  for (const auto& [name, values] : matrices) file.WriteMatrix(group + "/" + Flatten(name), values);
}

void WriteIntArrays(io::H5File& file, const std::string& group,
                    const std::vector<std::pair<std::string, std::vector<std::int64_t>>>& arrays) {
  file.CreateGroup(group);
  for (const auto& [name, values] : arrays) file.WriteInts(group + "/" + Flatten(name), values);
}

}  // namespace

std::vector<tasks::EpisodeRecord> EpisodesFromTable(const io::Table& table) {
  std::vector<tasks::EpisodeRecord> episodes(table.rows());
  namespace l = io::layout;
  const auto& episode = ColumnValues<std::int64_t>(table, l::kEpisodeColumn);
  const auto& phase = ColumnValues<std::string>(table, l::kPhaseColumn);
  const auto& decisions = ColumnValues<std::int64_t>(table, l::kDecisionsColumn);
  const auto& return_value = ColumnValues<double>(table, l::kReturnColumn);
  const auto& mean_reward = ColumnValues<double>(table, l::kMeanRewardColumn);
  const auto& final_reward = ColumnValues<double>(table, l::kFinalRewardColumn);
  const auto& goals = ColumnValues<std::int64_t>(table, l::kGoalsColumn);
  const auto& sim_seconds = ColumnValues<double>(table, l::kSimSecondsColumn);
  for (std::size_t r = 0; r < episodes.size(); ++r) {
    tasks::EpisodeRecord& e = episodes[r];
    e.episode = episode[r];
    e.phase = phase[r];
    e.decisions = decisions[r];
    e.return_value = return_value[r];
    e.mean_reward = mean_reward[r];
    e.final_reward = final_reward[r];
    e.goals = goals[r];
    e.sim_seconds = sim_seconds[r];
  }
  for (std::size_t c = l::kFixedEpisodeColumns; c < table.columns.size(); ++c) {
    const auto& values = ColumnValues<double>(table, table.columns[c].name);
    for (std::size_t r = 0; r < episodes.size(); ++r)
      episodes[r].Measure(table.columns[c].name, values[r]);
  }
  return episodes;
}

void WriteJobCheckpoint(const std::string& path, const JobCheckpoint& checkpoint) {
  const auto fill = [&](io::H5File& file) {
    file.SetAttribute("/", "format_version", kCheckpointFormatVersion);
    file.SetAttribute("/", "job_id", checkpoint.job_id);
    if (!checkpoint.fingerprint.empty())
      file.SetAttribute("/", "job_fingerprint", checkpoint.fingerprint);
    file.SetAttribute("/", "finished", static_cast<std::int64_t>(checkpoint.finished));
    file.SetAttribute("/", "episodes_done", static_cast<std::int64_t>(checkpoint.episodes.size()));
    file.SetAttribute("/", "wall_seconds", checkpoint.wall_seconds);
    if (!checkpoint.episodes.empty())
      file.WriteTable("/episodes", EpisodesTable(checkpoint.episodes));
    WriteMatrices(file, "/state/matrices", checkpoint.state.matrices);
    WriteIntArrays(file, "/state/ints", checkpoint.state.int_arrays);
    const JobResults& r = checkpoint.results;
    WriteMatrices(file, "/results/matrices", r.matrices);
    WriteIntArrays(file, "/results/ints", r.int_arrays);
    file.CreateGroup("/results/strings");
    for (const auto& [name, values] : r.string_arrays)
      file.WriteStrings("/results/strings/" + Flatten(name), values);
    // Attributes keep their order: attribute i is stored as "i|object|name".
    file.CreateGroup("/results/attributes");
    for (std::size_t i = 0; i < r.attributes.size(); ++i) {
      const auto& [object, name, value] = r.attributes[i];
      file.SetAttribute("/results/attributes", std::to_string(i) + "|" + object + "|" + name,
                        value);
    }
    file.SetAttribute("/results/attributes", "count",
                      static_cast<std::int64_t>(r.attributes.size()));
  };
  // A checkpoint replaces the previous one only once it reads back whole.
  const auto verify = [&](const io::H5File& file) {
    const auto done = std::get<std::int64_t>(file.GetAttribute("/", "episodes_done"));
    HEADSTART_DEMAND(done == static_cast<std::int64_t>(checkpoint.episodes.size()),
                     "checkpoint episode count");
    if (done > 0) {
      HEADSTART_DEMAND(file.ReadTable("/episodes").rows() == checkpoint.episodes.size(),
                       "checkpoint episodes table did not read back whole");
    }
  };
  io::WriteFileAtomically(path, fill, verify);
}

std::string JobFingerprint(const JobSpec& spec) {
  std::string text =
      spec.id + "\n" + std::to_string(spec.seed_index) + "\n" + spec.stream_key + "\n";
  for (const io::KeySpec& key : ExperimentSchema().keys()) {
    if (AffectsResults(key.name)) text += key.name + "=" + spec.config->GetText(key.name) + "\n";
  }
  return io::Sha256Hex(text);
}

void RequireCheckpointOf(const JobCheckpoint& checkpoint, const JobSpec& spec,
                         const std::string& path) {
  if (checkpoint.fingerprint.empty() || checkpoint.fingerprint == JobFingerprint(spec)) return;
  throw InputError(path + ": checkpoint of another run's " + spec.id +
                   " (its seed or a results-affecting key differ from this run's), so resuming "
                   "from it would mix two experiments; remove it to rerun the job, or resume "
                   "the run it came from");
}

std::optional<JobCheckpoint> ReadJobCheckpoint(const std::string& path, const std::string& job_id) {
  if (!std::filesystem::exists(path)) return std::nullopt;
  const io::H5File file(path, io::H5File::Mode::kReadOnly);
  JobCheckpoint checkpoint;
  try {
    const auto version = std::get<std::int64_t>(file.GetAttribute("/", "format_version"));
    if (version != kCheckpointFormatVersion) {
      throw InputError(path + ": checkpoint format " + std::to_string(version) + " is not " +
                       std::to_string(kCheckpointFormatVersion));
    }
    checkpoint.job_id = std::get<std::string>(file.GetAttribute("/", "job_id"));
    const auto root = file.AttributeNames("/");
    if (std::find(root.begin(), root.end(), "job_fingerprint") != root.end())
      checkpoint.fingerprint = std::get<std::string>(file.GetAttribute("/", "job_fingerprint"));
    checkpoint.finished = std::get<std::int64_t>(file.GetAttribute("/", "finished")) != 0;
    checkpoint.wall_seconds = std::get<double>(file.GetAttribute("/", "wall_seconds"));
    if (file.Exists("/episodes"))
      checkpoint.episodes = EpisodesFromTable(file.ReadTable("/episodes"));
    for (const auto& name : file.Children("/state/matrices")) {
      checkpoint.state.matrices.emplace_back(Unflatten(name),
                                             file.ReadMatrix("/state/matrices/" + name));
    }
    for (const auto& name : file.Children("/state/ints")) {
      checkpoint.state.int_arrays.emplace_back(Unflatten(name),
                                               file.ReadInts("/state/ints/" + name));
    }
    JobResults& r = checkpoint.results;
    for (const auto& name : file.Children("/results/matrices")) {
      r.matrices.emplace_back(Unflatten(name), file.ReadMatrix("/results/matrices/" + name));
    }
    for (const auto& name : file.Children("/results/ints")) {
      r.int_arrays.emplace_back(Unflatten(name), file.ReadInts("/results/ints/" + name));
    }
    for (const auto& name : file.Children("/results/strings")) {
      r.string_arrays.emplace_back(Unflatten(name), file.ReadStrings("/results/strings/" + name));
    }
    const auto count = std::get<std::int64_t>(file.GetAttribute("/results/attributes", "count"));
    const auto names = file.AttributeNames("/results/attributes");
    for (std::int64_t i = 0; i < count; ++i) {
      const std::string prefix = std::to_string(i) + "|";
      const auto it = std::find_if(names.begin(), names.end(),
                                   [&](const std::string& n) { return n.rfind(prefix, 0) == 0; });
      HEADSTART_DEMAND(it != names.end(), "checkpoint attribute " + prefix + " missing");
      const std::string rest = it->substr(prefix.size());
      const auto bar = rest.find('|');
      r.attributes.emplace_back(rest.substr(0, bar), rest.substr(bar + 1),
                                file.GetAttribute("/results/attributes", *it));
    }
  } catch (const std::bad_variant_access&) {
    throw InputError(path + ": not a headstart job checkpoint (attributes of the wrong type)");
  } catch (const InternalError& error) {
    throw InputError(path + ": damaged job checkpoint: " + error.what());
  }
  if (checkpoint.job_id != job_id) {
    throw InputError(path + ": checkpoint of job '" + checkpoint.job_id + "', expected '" + job_id +
                     "'");
  }
  return checkpoint;
}

}  // namespace headstart::farm
