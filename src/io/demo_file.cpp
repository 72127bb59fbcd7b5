#include "io/demo_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "core/error.hpp"
#include "io/h5.hpp"
#include "learn/encoding_text.hpp"
#include "learn/state_encoding.hpp"

namespace headstart::io {
namespace {

std::string Join(const std::vector<std::string>& parts) {
  std::string text;
  for (std::size_t i = 0; i < parts.size(); ++i) text += (i ? "\n" : "") + parts[i];
  return text;
}

std::vector<std::string> Split(const std::string& text) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, '\n')) parts.push_back(part);
  return parts;
}

std::string ObservationColumnsText() {
  return Join({kDemoObservationColumns.begin(), kDemoObservationColumns.end()});
}

template <std::size_t N>
bool OneOf(const std::string& value, const std::array<const char*, N>& allowed) {
  return std::any_of(allowed.begin(), allowed.end(), [&](const char* a) { return value == a; });
}

template <std::size_t N>
std::string Listed(const std::array<const char*, N>& allowed) {
  std::string text;
  for (std::size_t i = 0; i < N; ++i) text += (i ? " | " : "") + std::string(allowed[i]);
  return text;
}

std::string StringAttribute(const H5File& file, const std::string& object, const std::string& name,
                            const std::string& what) {
  const auto names = file.AttributeNames(object);
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    throw InputError(what + ": attribute " + name + " is missing");
  }
  const AttributeValue value = file.GetAttribute(object, name);
  if (!std::holds_alternative<std::string>(value)) {
    throw InputError(what + ": attribute " + name + " is not a string");
  }
  return std::get<std::string>(value);
}

std::int64_t IntAttribute(const H5File& file, const std::string& object, const std::string& name,
                          const std::string& what) {
  const auto names = file.AttributeNames(object);
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    throw InputError(what + ": attribute " + name + " is missing");
  }
  const AttributeValue value = file.GetAttribute(object, name);
  if (!std::holds_alternative<std::int64_t>(value)) {
    throw InputError(what + ": attribute " + name + " is not an integer");
  }
  return std::get<std::int64_t>(value);
}

void WriteHeader(H5File& file, const DemoHeader& h) {
  file.SetContiguousDatasets(true);  // rewritten whole on every append: no chunk index needed
  file.SetAttribute("/", "format", std::string(kDemoFormat));
  file.SetAttribute("/", "format_version", kDemoFormatVersion);
  file.SetAttribute("/", "config", h.config);
  file.SetAttribute("/", "encoding", h.encoding);
  file.SetAttribute("/", "actions", Join(h.actions));
  file.SetAttribute("/", "observation_columns", ObservationColumnsText());
  file.SetAttribute("/", "states", h.states);
  file.SetAttribute("/", "robot", h.robot);
  file.SetAttribute("/", "source", h.source);
  file.SetAttribute("/", "version", h.version);
  file.CreateGroup("/episodes");
}

void WriteEpisode(H5File& file, std::size_t index, const DemoEpisode& e) {
  const std::string group = DemoEpisodeGroup(index);
  file.CreateGroup(group);
  file.SetAttribute(group, "run_seed", e.run_seed);
  file.SetAttribute(group, "seed_index", e.seed_index);
  file.SetAttribute(group, "episode", e.episode);
  file.SetAttribute(group, "pacing", e.pacing);
  file.SetAttribute(group, "goals", e.goals);
  file.SetAttribute(group, "decisions", static_cast<std::int64_t>(e.decisions()));
  file.SetAttribute(group, "final_state", e.final_state);
  file.SetAttribute(group, "wall_time_utc", e.wall_time_utc);
  Eigen::MatrixXd observation(static_cast<Eigen::Index>(e.observation.size()), 4);
  for (std::size_t r = 0; r < e.observation.size(); ++r) {
    for (int c = 0; c < 4; ++c) observation(static_cast<Eigen::Index>(r), c) = e.observation[r][c];
  }
  file.WriteMatrix(group + "/observation", observation);
  file.WriteInts(group + "/state", e.state);
  file.WriteInts(group + "/action", e.action);
  file.WriteMatrix(group + "/reward",
                   Eigen::Map<const Eigen::VectorXd>(e.reward.data(),
                                                     static_cast<Eigen::Index>(e.reward.size())));
  file.WriteUint8s(group + "/terminal", e.terminal);
  file.WriteUint8s(group + "/truncated", e.truncated);
}

DemoHeader ReadHeader(const H5File& file, const std::string& path) {
  const std::string what = path + ": /";
  const std::string format = StringAttribute(file, "/", "format", what);
  if (format != kDemoFormat) {
    throw InputError(what + ": attribute format is \"" + format + "\", not \"" + kDemoFormat +
                     "\": not a demonstrations file");
  }
  const std::int64_t version = IntAttribute(file, "/", "format_version", what);
  if (version != kDemoFormatVersion) {
    throw InputError(what + ": attribute format_version is " + std::to_string(version) +
                     "; this build reads version " + std::to_string(kDemoFormatVersion));
  }
  DemoHeader h;
  h.config = StringAttribute(file, "/", "config", what);
  h.encoding = StringAttribute(file, "/", "encoding", what);
  h.actions = Split(StringAttribute(file, "/", "actions", what));
  const std::string columns = StringAttribute(file, "/", "observation_columns", what);
  if (columns != ObservationColumnsText()) {
    throw InputError(what + ": attribute observation_columns must be the lines " +
                     Listed(kDemoObservationColumns) + " in that order");
  }
  h.states = IntAttribute(file, "/", "states", what);
  h.robot = StringAttribute(file, "/", "robot", what);
  h.source = StringAttribute(file, "/", "source", what);
  h.version = StringAttribute(file, "/", "version", what);
  ValidateDemoHeader(h, what);
  return h;
}

// Datasets of one episode, each checked for its length against `decisions`.
DemoEpisode ReadEpisode(const H5File& file, const DemoHeader& header, const std::string& group,
                        const std::string& what) {
  DemoEpisode e;
  e.run_seed = IntAttribute(file, group, "run_seed", what);
  e.seed_index = IntAttribute(file, group, "seed_index", what);
  e.episode = IntAttribute(file, group, "episode", what);
  e.pacing = StringAttribute(file, group, "pacing", what);
  e.goals = IntAttribute(file, group, "goals", what);
  const std::int64_t decisions = IntAttribute(file, group, "decisions", what);
  e.final_state = IntAttribute(file, group, "final_state", what);
  e.wall_time_utc = StringAttribute(file, group, "wall_time_utc", what);
  if (decisions < 1) {
    throw InputError(what + ": attribute decisions is " + std::to_string(decisions) +
                     "; an episode has at least one decision");
  }
  const auto rows = static_cast<std::size_t>(decisions);
  const auto demand_rows = [&](const std::string& name, std::size_t got) {
    if (got != rows) {
      throw InputError(what + "/" + name + ": " + std::to_string(got) +
                       " rows; attribute decisions says " + std::to_string(rows));
    }
  };
  const Eigen::MatrixXd observation = file.ReadMatrix(group + "/observation");
  demand_rows("observation", static_cast<std::size_t>(observation.rows()));
  if (observation.cols() != 4) {
    throw InputError(what + "/observation: " + std::to_string(observation.cols()) +
                     " columns; it has 4 (" + Listed(kDemoObservationColumns) + ")");
  }
  e.observation.resize(rows);
  for (std::size_t r = 0; r < rows; ++r) {
    for (int c = 0; c < 4; ++c) e.observation[r][c] = observation(static_cast<Eigen::Index>(r), c);
  }
  e.state = file.ReadInts(group + "/state");
  demand_rows("state", e.state.size());
  e.action = file.ReadInts(group + "/action");
  demand_rows("action", e.action.size());
  const Eigen::MatrixXd reward = file.ReadMatrix(group + "/reward");
  if (reward.cols() != 1) throw InputError(what + "/reward: not a vector");
  demand_rows("reward", static_cast<std::size_t>(reward.rows()));
  e.reward.assign(reward.data(), reward.data() + reward.rows());
  const auto flags = [&](const std::string& name) {
    const std::vector<std::int64_t> values = file.ReadInts(group + "/" + name);
    demand_rows(name, values.size());
    std::vector<std::uint8_t> out(values.size());
    for (std::size_t r = 0; r < values.size(); ++r) {
      if (values[r] != 0 && values[r] != 1) {
        throw InputError(what + "/" + name + ": row " + std::to_string(r) + " is " +
                         std::to_string(values[r]) + "; allowed: 0 or 1");
      }
      out[r] = static_cast<std::uint8_t>(values[r]);
    }
    return out;
  };
  e.terminal = flags("terminal");
  e.truncated = flags("truncated");
  ValidateDemoEpisode(header, e, what);
  return e;
}

// The header fields an append must find equal (the version may differ: a rebuilt binary continues
// a session), as attribute names.
std::string FirstDifference(const DemoHeader& a, const DemoHeader& b) {
  if (a.config != b.config) return "config";
  if (a.encoding != b.encoding) return "encoding";
  if (a.actions != b.actions) return "actions";
  if (a.states != b.states) return "states";
  if (a.robot != b.robot) return "robot";
  if (a.source != b.source) return "source";
  return "";
}

}  // namespace

std::string DemoEpisodeGroup(std::size_t index) {
  char name[32];
  std::snprintf(name, sizeof name, "/episodes/%06zu", index);
  return name;
}

void ValidateDemoHeader(const DemoHeader& h, const std::string& what) {
  if (h.actions.empty() ||
      std::any_of(h.actions.begin(), h.actions.end(), [](const auto& a) { return a.empty(); })) {
    throw InputError(what + ": attribute actions must name at least one action, one per line");
  }
  if (h.states < 1) {
    throw InputError(what + ": attribute states is " + std::to_string(h.states) +
                     "; at least 1 is allowed");
  }
  try {
    const learn::ParsedEncoding parsed = learn::ParseEncodingText(h.encoding);
    if (!parsed.tabular()) throw InputError("not a tabular (bins) encoding");
    const learn::TabularEncoding encoding(parsed.bins);
    if (encoding.states() != h.states) {
      throw InputError("it has " + std::to_string(encoding.states()) +
                       " states and attribute states says " + std::to_string(h.states));
    }
  } catch (const InputError& error) {
    throw InputError(what + ": attribute encoding: " + error.what());
  }
  if (!OneOf(h.robot, kDemoRobots)) {
    throw InputError(what + ": attribute robot is \"" + h.robot +
                     "\"; allowed: " + Listed(kDemoRobots));
  }
  if (!OneOf(h.source, kDemoSources)) {
    throw InputError(what + ": attribute source is \"" + h.source +
                     "\"; allowed: " + Listed(kDemoSources));
  }
}

void ValidateDemoEpisode(const DemoHeader& h, const DemoEpisode& e, const std::string& what) {
  if (!OneOf(e.pacing, kDemoPacings)) {
    throw InputError(what + ": attribute pacing is \"" + e.pacing +
                     "\"; allowed: " + Listed(kDemoPacings));
  }
  if (e.goals != 0 && e.goals != 1) {
    throw InputError(what + ": attribute goals is " + std::to_string(e.goals) +
                     "; allowed: 0 or 1");
  }
  const std::size_t rows = e.decisions();
  if (rows == 0) throw InputError(what + "/action: no rows; an episode has at least one decision");
  const auto demand_rows = [&](const char* name, std::size_t got) {
    if (got != rows) {
      throw InputError(what + "/" + name + ": " + std::to_string(got) + " rows; action has " +
                       std::to_string(rows));
    }
  };
  demand_rows("observation", e.observation.size());
  demand_rows("state", e.state.size());
  demand_rows("reward", e.reward.size());
  demand_rows("terminal", e.terminal.size());
  demand_rows("truncated", e.truncated.size());
  const auto row = [](std::size_t r) { return ": row " + std::to_string(r) + " "; };
  const auto actions = static_cast<std::int64_t>(h.actions.size());
  for (std::size_t r = 0; r < rows; ++r) {
    for (int c = 0; c < 4; ++c) {
      if (std::isinf(e.observation[r][c])) {
        throw InputError(what + "/observation" + row(r) + "column " + kDemoObservationColumns[c] +
                         " is infinite; allowed: a finite value or NaN (not seen)");
      }
    }
    if (e.state[r] < 0 || e.state[r] >= h.states) {
      throw InputError(what + "/state" + row(r) + "is " + std::to_string(e.state[r]) +
                       "; allowed: 0 to " + std::to_string(h.states - 1));
    }
    if (e.action[r] < 0 || e.action[r] >= actions) {
      throw InputError(what + "/action" + row(r) + "is " + std::to_string(e.action[r]) +
                       "; allowed: 0 to " + std::to_string(actions - 1) + " (" +
                       std::to_string(actions) + " actions)");
    }
    if (!std::isfinite(e.reward[r])) {
      throw InputError(what + "/reward" + row(r) + "is not finite");
    }
    const bool last = r + 1 == rows;
    if (e.terminal[r] > 1 || (e.terminal[r] == 1 && !last)) {
      throw InputError(what + "/terminal" + row(r) +
                       "is set; allowed: 0, or 1 on the last row only");
    }
    if (e.truncated[r] > 1 || (e.truncated[r] == 1 && !last)) {
      throw InputError(what + "/truncated" + row(r) +
                       "is set; allowed: 0, or 1 on the last row only");
    }
  }
  if (e.final_state < 0 || e.final_state >= h.states) {
    throw InputError(what + ": attribute final_state is " + std::to_string(e.final_state) +
                     "; allowed: 0 to " + std::to_string(h.states - 1));
  }
}

DemoFile ReadDemoFile(const std::string& path) {
  H5File file(path, H5File::Mode::kReadOnly);
  DemoFile demos;
  demos.header = ReadHeader(file, path);
  if (!file.IsGroup("/episodes")) throw InputError(path + ": /episodes: no such group");
  const std::vector<std::string> children = file.Children("/episodes");
  for (std::size_t i = 0; i < children.size(); ++i) {
    const std::string group = DemoEpisodeGroup(i);
    if ("/episodes/" + children[i] != group) {
      throw InputError(path + ": /episodes/" + children[i] + ": unexpected; episode groups are " +
                       "named 000000, 000001, ... consecutively (expected " + group + ")");
    }
    if (!file.IsGroup(group)) throw InputError(path + ": " + group + ": not a group");
    demos.episodes.push_back(ReadEpisode(file, demos.header, group, path + ": " + group));
  }
  file.Close();
  return demos;
}

void WriteDemoFile(const std::string& path, const DemoFile& demos) {
  ValidateDemoHeader(demos.header, path + ": header");
  for (std::size_t i = 0; i < demos.episodes.size(); ++i) {
    ValidateDemoEpisode(demos.header, demos.episodes[i], path + ": " + DemoEpisodeGroup(i));
  }
  WriteFileAtomically(
      path,
      [&](H5File& file) {
        WriteHeader(file, demos.header);
        for (std::size_t i = 0; i < demos.episodes.size(); ++i) {
          WriteEpisode(file, i, demos.episodes[i]);
        }
      },
      [&](const H5File& file) {
        // The bytes on disk read back as a valid file with every episode.
        const std::vector<std::string> children = file.Children("/episodes");
        HEADSTART_DEMAND(children.size() == demos.episodes.size(),
                         path + ": episodes written and read back differ");
      });
}

std::size_t AppendDemoEpisode(const std::string& path, const DemoHeader& header,
                              const DemoEpisode& episode) {
  DemoFile demos;
  if (std::filesystem::exists(path)) {
    demos = ReadDemoFile(path);
    const std::string differs = FirstDifference(demos.header, header);
    if (!differs.empty()) {
      throw InputError(path + ": attribute " + differs +
                       " differs from this session's: a demos file holds the demonstrations of "
                       "one config, encoding, action set, robot and source (use another file)");
    }
  } else {
    demos.header = header;
  }
  demos.episodes.push_back(episode);
  WriteDemoFile(path, demos);
  return demos.episodes.size() - 1;
}

}  // namespace headstart::io
