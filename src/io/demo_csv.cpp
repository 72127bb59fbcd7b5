#include "io/demo_csv.hpp"

// The library's own thread reads ahead; one thread keeps errors and their line numbers simple.
#define CSV_IO_NO_THREAD
// Its error types strncpy file names into fixed buffers on purpose (truncating long paths).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wstringop-truncation"
#include <libfccp/csv.h>
#pragma GCC diagnostic pop

#include <algorithm>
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

// Whether line `line` (1-based) of text holds only blanks (spaces, tabs, a CR), or is past its end.
bool BlankLine(const std::string& text, int line) {
  std::size_t start = 0;
  for (int l = 1; l < line; ++l) {
    start = text.find('\n', start);
    if (start == std::string::npos) return true;
    ++start;
  }
  const std::size_t end = std::min(text.find('\n', start), text.size());
  return text.find_first_not_of(" \t\r", start) >= end;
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
  if (bytes.find('\r') != std::string::npos && bytes.find('\n') == std::string::npos) {
    throw InputError(path +
                     ": its lines end in CR alone (old Mac text); allowed: LF or CRLF line ends");
  }
  if (bytes.find_first_not_of(" \t\r\n") == std::string::npos) {
    throw InputError(path + ": empty; allowed: a header line naming the columns, then rows");
  }
  if (BlankLine(bytes, 1)) {
    throw InputError(path + ":1: a blank line; the header must be the first line");
  }
  // Blank lines at the end (an editor's or exporter's extra newline) are no rows: the parser is
  // given the text up to the last non-blank character, so every earlier line keeps its number.
  const std::size_t last = bytes.find_last_not_of(" \t\r\n");
  const std::size_t used = last == std::string::npos ? 0 : last + 1;
  std::vector<DemoCsvEpisode> episodes;
  try {
    Reader reader(path, bytes.data(), bytes.data() + used);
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
      // An object is seen (range and bearing) or not (both empty): the robot never logs half a
      // sighting, and the encoding would give half of one a bin no learner's state can reach.
      for (const std::size_t range : {kObservation, kObservation + 2}) {
        if (cells.Empty(range) == cells.Empty(range + 1)) continue;
        const std::size_t empty = cells.Empty(range) ? range : range + 1;
        const std::size_t given = empty == range ? range + 1 : range;
        fail(empty, std::string("empty but ") + kDemoCsvColumns[given] +
                        " is not; allowed: both empty (not seen) or both given");
      }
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
  } catch (const ::io::error::too_few_columns& error) {
    const std::string at = path + ":" + std::to_string(error.file_line) + ": ";
    if (BlankLine(bytes, error.file_line)) {
      throw InputError(at + "a blank line; allowed: rows only, one cell per header column " +
                       "(blank lines at the end of the file are skipped)");
    }
    throw InputError(at + "fewer cells than the header has columns; allowed: one cell per " +
                     "header column, empty ones included (e.g. 0,,,1.2,0.3,stop,0,0,0,0)");
  } catch (const ::io::error::too_many_columns& error) {
    throw InputError(path + ":" + std::to_string(error.file_line) +
                     ": more cells than the header has columns (a comma too many, or a comma "
                     "inside a cell that is not in double quotes); allowed: one cell per header "
                     "column");
  } catch (const ::io::error::escaped_string_not_closed& error) {
    throw InputError(path + ":" + std::to_string(error.file_line) +
                     ": a double quote opened in this row is not closed; allowed: a cell "
                     "wholly in double quotes, with \"\" for a quote inside it");
  } catch (const ::io::error::base& error) {
    // The library's other messages name the file and the line.
    throw InputError(path + ": " + error.what());
  }
  if (episodes.empty()) throw InputError(path + ": no decision rows after the header");
  return episodes;
}

}  // namespace headstart::io
