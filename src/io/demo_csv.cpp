#include "io/demo_csv.hpp"

// The library's own thread reads ahead; one thread keeps errors and their line numbers simple.
#define CSV_IO_NO_THREAD
// Its error types strncpy file names into fixed buffers on purpose (truncating long paths).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wstringop-truncation"
#include <libfccp/csv.h>
#pragma GCC diagnostic pop

#include <charconv>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <set>
#include <string_view>

#include "core/error.hpp"
#include "core/input_file.hpp"

namespace headstart::io {
namespace {

using Reader =
    ::io::CSVReader<kDemoCsvColumns.size(), ::io::trim_chars<' ', '\t'>,
                    ::io::double_quote_escape<',', '"'>, ::io::throw_on_overflow, ::io::no_comment>;

struct Cells {
  std::array<std::string, kDemoCsvColumns.size()> text;
  bool Empty(std::size_t c) const { return text[c].empty(); }
};

class RowError {
 public:
  RowError(const std::string& path, std::int64_t line) : path_(path), line_(line) {}
  [[noreturn]] void operator()(std::size_t column, const std::string& what) const {
    throw InputError(path_ + ":" + std::to_string(line_) + ": column " + kDemoCsvColumns[column] +
                     ": " + what);
  }

 private:
  const std::string& path_;
  std::int64_t line_;
};

std::string Quoted(const std::string& text) {
  return "'" + (text.size() > 40 ? text.substr(0, 40) + "..." : text) + "'";
}

double Number(const Cells& cells, std::size_t c, const RowError& fail) {
  const std::string& t = cells.text[c];
  double value = 0.0;
  const auto [end, error] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (t.empty() || error != std::errc() || end != t.data() + t.size()) {
    fail(c, Quoted(t) + " is not a number");
  }
  if (!std::isfinite(value)) fail(c, Quoted(t) + " is not finite; allowed: a finite number");
  return value;
}

// An observation cell: empty = not seen (NaN). Ranges are >= 0, bearings in [-pi, pi]: what
// the encoding's bins assume of a real robot's log.
double Observation(const Cells& cells, std::size_t c, bool is_range, const RowError& fail) {
  if (cells.Empty(c)) return std::numeric_limits<double>::quiet_NaN();
  const double value = Number(cells, c, fail);
  if (is_range && value < 0.0)
    fail(c, Quoted(cells.text[c]) + "; allowed: a range >= 0 m, or empty (not seen)");
  if (!is_range && std::abs(value) > std::numbers::pi) {
    fail(c, Quoted(cells.text[c]) + "; allowed: a bearing in [-pi, pi] rad, or empty (not seen)");
  }
  return value;
}

bool Flag(const Cells& cells, std::size_t c, const RowError& fail) {
  const std::string& t = cells.text[c];
  if (t == "0") return false;
  if (t == "1") return true;
  fail(c, Quoted(t) + "; allowed: 0 or 1");
}

// The first 8 bytes of every HDF5 file.
constexpr std::string_view kHdf5Signature{"\x89HDF\r\n\x1a\n", 8};

constexpr std::size_t kEpisode = 0, kObservation = 1, kAction = 5, kReward = 6, kTerminal = 7,
                      kTruncated = 8, kGoal = 9;

}  // namespace

std::vector<DemoCsvEpisode> ReadDemoCsv(const std::string& path) {
  const std::string bytes = ReadInputFile(path, kMaxDemoCsvFileBytes, "demonstrations CSV");
  // A binary file (an HDF5 demos.h5 or results.h5 given by mistake) would otherwise be parsed
  // as a header with columns missing.
  if (bytes.rfind(kHdf5Signature, 0) == 0) {
    throw InputError(path +
                     ": an HDF5 file, not a demonstrations CSV (demos import reads CSV text; "
                     "a demos.h5 is used as it is, as dribble.expert_file)");
  }
  if (bytes.find('\0') != std::string::npos) {
    throw InputError(path + ": holds NUL bytes: a binary file, not a demonstrations CSV (text)");
  }
  std::vector<DemoCsvEpisode> episodes;
  try {
    Reader reader(path, bytes.data(), bytes.data() + bytes.size());
    try {
      std::apply([&](auto... names) { reader.read_header(::io::ignore_extra_column, names...); },
                 kDemoCsvColumns);
    } catch (const ::io::error::missing_column_in_header& error) {
      std::string required;
      for (const char* name : kDemoCsvColumns)
        required += (required.empty() ? "" : ", ") + std::string(name);
      throw InputError(path + ":1: column " + error.column_name +
                       ": missing from the header (required: " + required + ")");
    }
    Cells cells;
    std::set<std::int64_t> finished;  // labels of earlier episodes
    const auto read = [&] {
      return std::apply([&](auto&... text) { return reader.read_row(text...); }, cells.text);
    };
    while (read()) {
      const auto line = static_cast<std::int64_t>(reader.get_file_line());
      const RowError fail(path, line);
      std::int64_t label = -1;
      {
        const std::string& t = cells.text[kEpisode];
        const auto [end, error] = std::from_chars(t.data(), t.data() + t.size(), label);
        if (t.empty() || error != std::errc() || end != t.data() + t.size() || label < 0)
          fail(kEpisode, Quoted(t) + "; allowed: an integer >= 0");
      }
      if (episodes.empty() || episodes.back().label != label) {
        if (!episodes.empty()) finished.insert(episodes.back().label);
        if (finished.count(label)) {
          fail(kEpisode, "episode " + std::to_string(label) +
                             " continues after other episodes; an episode's rows are contiguous");
        }
        DemoCsvEpisode e;
        e.label = label;
        episodes.push_back(std::move(e));
      }
      DemoCsvEpisode& e = episodes.back();
      std::array<double, 4> observation{};
      for (std::size_t k = 0; k < 4; ++k)
        observation[k] = Observation(cells, kObservation + k, /*is_range=*/k % 2 == 0, fail);
      if (e.final_observation) {
        fail(kAction, "a row after episode " + std::to_string(label) +
                          "'s final observation (line " + std::to_string(e.final_line) +
                          ", empty action), which must be its last row");
      }
      if (cells.Empty(kAction)) {
        if (e.decisions.empty()) {
          fail(kAction, "empty, but episode " + std::to_string(label) +
                            " has no decision before it (an empty action marks the observation "
                            "after an episode's last decision)");
        }
        for (const std::size_t c : {kReward, kTerminal, kTruncated, kGoal}) {
          if (!cells.Empty(c))
            fail(c, "must be empty on a final-observation row (the action is empty)");
        }
        e.final_observation = observation;
        e.final_line = line;
        continue;
      }
      if (!e.decisions.empty()) {
        const DemoCsvDecision& previous = e.decisions.back();
        if (previous.terminal || previous.truncated || e.goal) {
          fail(kEpisode, "episode " + std::to_string(label) + " goes on after line " +
                             std::to_string(previous.line) +
                             " set terminal, truncated or goal; only its last row may");
        }
      }
      DemoCsvDecision d;
      d.line = line;
      d.observation = observation;
      d.action = cells.text[kAction];
      d.reward = Number(cells, kReward, fail);
      d.terminal = Flag(cells, kTerminal, fail);
      d.truncated = Flag(cells, kTruncated, fail);
      e.goal = Flag(cells, kGoal, fail);
      if (d.terminal && d.truncated) fail(kTruncated, "1 with terminal 1; allowed: one of them");
      if (e.goal && !d.terminal) fail(kGoal, "1 needs terminal 1 (a goal ends the episode)");
      e.decisions.push_back(std::move(d));
    }
  } catch (const ::io::error::base& error) {
    // The library's messages name the file, the line and the column.
    throw InputError(path + ": " + error.what());
  }
  if (episodes.empty()) throw InputError(path + ": no decision rows after the header");
  return episodes;
}

}  // namespace headstart::io
