#include "io/report.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "core/error.hpp"

namespace headstart::io {

ReportFormat ParseReportFormat(const std::string& name) {
  if (name == "text") return ReportFormat::kText;
  if (name == "markdown") return ReportFormat::kMarkdown;
  if (name == "csv") return ReportFormat::kCsv;
  if (name == "json") return ReportFormat::kJson;
  throw InputError("--format " + name + " is unknown: allowed text, markdown, csv, json");
}

std::size_t TerminalWidth() {
  winsize size{};
  if (isatty(STDOUT_FILENO) && ioctl(STDOUT_FILENO, TIOCGWINSZ, &size) == 0 && size.ws_col >= 20) {
    return size.ws_col;
  }
  if (const char* columns = std::getenv("COLUMNS")) {
    const long value = std::strtol(columns, nullptr, 10);
    if (value >= 20 && value <= 10000) return static_cast<std::size_t>(value);
  }
  return 100;
}

namespace {

bool EndsWith(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string Strip(const std::string& text, const std::string& suffix) {
  return EndsWith(text, suffix) ? text.substr(0, text.size() - suffix.size()) : text;
}

std::string FormatNumber(double value, int significant = 4) {
  if (std::isnan(value)) return "-";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::ostringstream out;
  out << std::setprecision(significant) << value;
  return out.str();
}

// Decimals that show `spread` with two significant digits (none for spreads of 10 or more).
int DecimalsFor(double spread) {
  const int magnitude = static_cast<int>(std::floor(std::log10(spread)));
  return std::clamp(1 - magnitude, 0, 9);
}

std::string Fixed(double value, int decimals) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(decimals) << value;
  std::string text = out.str();
  if (text.find_first_not_of("-0.") == std::string::npos && text[0] == '-')
    text.erase(0, 1);  // no "-0.00"
  return text;
}

bool IsNoise(double spread, double value) {
  return !(spread > 1e-9 * std::max(1.0, std::fabs(value)));
}

std::string ShortestNumber(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

bool IsMissingText(const std::string& text) { return text.empty() || text == "-"; }

std::string JsonString(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      char escaped[8];
      std::snprintf(escaped, sizeof escaped, "\\u%04x", c);
      out += escaped;
      continue;
    }
    out += c;
  }
  return out + "\"";
}

std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (const char c : text) out += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

// A cell as machine text: CSV (missing = empty) or JSON (missing = null, strings quoted).
std::string RawCell(const Column& column, std::size_t row, bool json) {
  return std::visit(
      [&](const auto& values) -> std::string {
        using T = typename std::decay_t<decltype(values)>::value_type;
        if constexpr (std::is_same_v<T, std::string>) {
          if (IsMissingText(values[row])) return json ? "null" : "";
          return json ? JsonString(values[row]) : CsvField(values[row]);
        } else if constexpr (std::is_same_v<T, double>) {
          if (!std::isfinite(values[row])) return json ? "null" : "";
          return ShortestNumber(values[row]);
        } else {
          return std::to_string(values[row]);
        }
      },
      column.values);
}

std::string DisplayCell(const Column& column, std::size_t row) {
  return std::visit(
      [&](const auto& values) -> std::string {
        using T = typename std::decay_t<decltype(values)>::value_type;
        if constexpr (std::is_same_v<T, std::string>)
          return IsMissingText(values[row]) ? "-" : values[row];
        else if constexpr (std::is_same_v<T, double>)
          return FormatNumber(values[row]);
        else
          return std::to_string(values[row]);
      },
      column.values);
}

double NumberAt(const Column& column, std::size_t row) {
  return std::visit(
      [&](const auto& values) -> double {
        using T = typename std::decay_t<decltype(values)>::value_type;
        if constexpr (std::is_same_v<T, std::string>)
          return std::nan("");
        else
          return static_cast<double>(values[row]);
      },
      column.values);
}

bool ParseNumber(const std::string& text, double& value) {
  if (text.empty()) return false;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  return result.ec == std::errc() && result.ptr == text.data() + text.size();
}

// Names of the columns that say which row is which: those TidyTable made from the group, then
// the keys the farm's table builders write right after it, whole numbers or text (a curve's block
// and episode_end, Fig. 2's action, the duel's opponent, head_novelty's phase), which --columns
// keeps like the group; the seed count and the figures that follow are data. Empty without a
// group.
std::vector<std::string> GroupColumns(const Table& raw, const Table& tidy) {
  if (!raw.Find("group")) return {};
  std::vector<std::string> names;
  const std::size_t count = tidy.columns.size() + 1 - raw.columns.size();  // agent and the keys
  for (std::size_t c = 0; c < count; ++c) names.push_back(tidy.columns[c].name);
  for (std::size_t c = count; c < tidy.columns.size(); ++c) {
    if (std::holds_alternative<std::vector<double>>(tidy.columns[c].values) ||
        tidy.columns[c].name == "seeds")
      break;
    names.push_back(tidy.columns[c].name);
  }
  return names;
}

struct DisplayColumn {
  std::string header;
  std::vector<std::string> stored;  // the stored columns it shows
  std::vector<std::string> cells;
};

std::vector<DisplayColumn> DisplayColumns(const Table& table) {
  std::vector<DisplayColumn> columns;
  std::set<std::string> shown;
  const std::size_t rows = table.rows();
  for (const Column& column : table.columns) {
    const std::string& name = column.name;
    if (shown.count(name)) continue;
    DisplayColumn display;
    const Column* ci =
        EndsWith(name, "_mean") ? table.Find(Strip(name, "_mean") + "_ci95") : nullptr;
    const Column* lo = table.Find(name + "_lo");
    const Column* hi = table.Find(name + "_hi");
    if (lo && hi) {
      display.header = Strip(name, "_mean");
      display.stored = {name, lo->name, hi->name};
      for (std::size_t r = 0; r < rows; ++r) {
        display.cells.push_back(
            FormatInterval(NumberAt(column, r), NumberAt(*lo, r), NumberAt(*hi, r)));
      }
    } else if (ci) {
      display.header = Strip(name, "_mean");
      display.stored = {name, ci->name};
      for (std::size_t r = 0; r < rows; ++r)
        display.cells.push_back(FormatMeanCi(NumberAt(column, r), NumberAt(*ci, r)));
    } else {
      display.header = name;
      display.stored = {name};
      for (std::size_t r = 0; r < rows; ++r) display.cells.push_back(DisplayCell(column, r));
    }
    for (const auto& stored : display.stored) shown.insert(stored);
    columns.push_back(std::move(display));
  }
  return columns;
}

std::size_t TextWidth(const std::string& s) {
  std::size_t n = 0;
  for (const unsigned char c : s) n += (c & 0xC0) != 0x80;  // UTF-8: "±" counts as one
  return n;
}

std::string WrapWords(const std::string& text, std::size_t width) {
  std::istringstream words(text);
  std::string word, line, out;
  while (words >> word) {
    if (!line.empty() && TextWidth(line) + 1 + TextWidth(word) > width) {
      out += line + "\n";
      line.clear();
    }
    line += (line.empty() ? "" : " ") + word;
  }
  return out + line + "\n";
}

// Which display columns to keep: the group's, then those asked for (by display or stored name).
std::vector<DisplayColumn> SelectColumns(std::vector<DisplayColumn> columns,
                                         const std::vector<std::string>& group,
                                         const std::vector<std::string>& wanted) {
  if (wanted.empty()) return columns;
  std::vector<DisplayColumn> kept;
  for (auto& column : columns) {
    const bool is_group = std::find(group.begin(), group.end(), column.header) != group.end();
    bool asked = std::find(wanted.begin(), wanted.end(), column.header) != wanted.end();
    for (const auto& stored : column.stored)
      asked = asked || std::find(wanted.begin(), wanted.end(), stored) != wanted.end();
    if (is_group || asked) kept.push_back(std::move(column));
  }
  return kept;
}

std::string RenderText(const NamedTable& named, const std::vector<DisplayColumn>& columns,
                       std::size_t group_count, std::size_t width, bool markdown) {
  std::ostringstream out;
  const std::size_t rows = named.table.rows();
  if (markdown) {
    out << "**" << named.title << "** (`" << named.name << "`)\n\n|";
    for (const auto& column : columns) out << " " << column.header << " |";
    out << "\n|";
    for (std::size_t c = 0; c < columns.size(); ++c) out << " --- |";
    out << "\n";
    for (std::size_t r = 0; r < rows; ++r) {
      out << "|";
      for (const auto& column : columns) out << " " << column.cells[r] << " |";
      out << "\n";
    }
    return out.str();
  }
  std::vector<std::size_t> widths;
  for (const auto& column : columns) {
    std::size_t w = TextWidth(column.header);
    for (const auto& cell : column.cells) w = std::max(w, TextWidth(cell));
    widths.push_back(w);
  }
  // Parts that fit the width; each repeats the group's columns so that its rows stay readable.
  std::size_t fixed = 0;
  for (std::size_t c = 0; c < group_count; ++c) fixed += 2 + widths[c];
  std::vector<std::vector<std::size_t>> parts;
  std::vector<std::size_t> part;
  std::size_t used = fixed;
  for (std::size_t c = group_count; c < columns.size(); ++c) {
    if (!part.empty() && used + 2 + widths[c] > width) {
      parts.push_back(part);
      part.clear();
      used = fixed;
    }
    part.push_back(c);
    used += 2 + widths[c];
  }
  if (!part.empty() || parts.empty()) parts.push_back(part);
  const auto pad = [&](const std::string& s, std::size_t w) {
    return s + std::string(w - TextWidth(s), ' ');
  };
  out << WrapWords(named.title + " [" + named.name + "]", width);
  for (std::size_t p = 0; p < parts.size(); ++p) {
    std::vector<std::size_t> shown;
    for (std::size_t c = 0; c < group_count; ++c) shown.push_back(c);
    shown.insert(shown.end(), parts[p].begin(), parts[p].end());
    if (parts.size() > 1) out << "(part " << p + 1 << " of " << parts.size() << ")\n";
    const auto line = [&](const std::function<std::string(std::size_t)>& text) {
      std::string row;
      for (const std::size_t c : shown) row += "  " + pad(text(c), widths[c]);
      while (!row.empty() && row.back() == ' ') row.pop_back();
      out << row << "\n";
    };
    line([&](std::size_t c) { return columns[c].header; });
    for (std::size_t r = 0; r < rows; ++r) line([&](std::size_t c) { return columns[c].cells[r]; });
  }
  return out.str();
}

// Stored (tidy) columns to keep for csv and json.
std::vector<const Column*> SelectStored(const Table& tidy, const std::vector<std::string>& group,
                                        const std::vector<std::string>& wanted) {
  std::vector<const Column*> kept;
  if (wanted.empty()) {
    for (const auto& column : tidy.columns) kept.push_back(&column);
    return kept;
  }
  const std::vector<DisplayColumn> display = SelectColumns(DisplayColumns(tidy), group, wanted);
  for (const auto& column : display) {
    for (const auto& stored : column.stored) kept.push_back(tidy.Find(stored));
  }
  return kept;
}

std::string RenderCsv(const Table& tidy, const std::vector<const Column*>& columns) {
  std::ostringstream out;
  for (std::size_t c = 0; c < columns.size(); ++c)
    out << (c ? "," : "") << CsvField(columns[c]->name);
  out << "\n";
  for (std::size_t r = 0; r < tidy.rows(); ++r) {
    for (std::size_t c = 0; c < columns.size(); ++c)
      out << (c ? "," : "") << RawCell(*columns[c], r, false);
    out << "\n";
  }
  return out.str();
}

std::string RenderJson(const NamedTable& named, const Table& tidy,
                       const std::vector<const Column*>& columns) {
  std::ostringstream out;
  out << "{\"name\": " << JsonString(named.name) << ", \"title\": " << JsonString(named.title)
      << ", \"columns\": [";
  for (std::size_t c = 0; c < columns.size(); ++c)
    out << (c ? ", " : "") << JsonString(columns[c]->name);
  out << "], \"rows\": [";
  for (std::size_t r = 0; r < tidy.rows(); ++r) {
    out << (r ? ",\n    " : "\n    ") << "{";
    for (std::size_t c = 0; c < columns.size(); ++c) {
      out << (c ? ", " : "") << JsonString(columns[c]->name) << ": "
          << RawCell(*columns[c], r, true);
    }
    out << "}";
  }
  out << "]}";
  return out.str();
}

void RequireColumns(const std::vector<NamedTable>& tables, const std::vector<std::string>& wanted) {
  for (const std::string& name : wanted) {
    bool found = false;
    std::set<std::string> allowed;
    for (const auto& named : tables) {
      const Table tidy = TidyTable(named.table);
      for (const auto& display : DisplayColumns(tidy)) {
        allowed.insert(display.header);
        found =
            found || display.header == name ||
            std::find(display.stored.begin(), display.stored.end(), name) != display.stored.end();
      }
    }
    if (!found) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw InputError("--columns " + name + ": no selected table has that column; allowed " +
                       list);
    }
  }
}

}  // namespace

void RequireResultsFile(const H5File& file) {
  const auto root = file.AttributeNames("/");
  if (!file.IsGroup("/jobs") ||
      std::find(root.begin(), root.end(), "format_version") == root.end()) {
    throw InputError(file.path() + ": not a headstart results file (no " +
                     (file.IsGroup("/jobs") ? "format_version attribute" : "/jobs group") + ")");
  }
  const AttributeValue version = file.GetAttribute("/", "format_version");
  const auto* number = std::get_if<std::int64_t>(&version);
  if (number == nullptr || *number != kResultsFormatVersion) {
    const std::string shown = number ? std::to_string(*number) : "not an integer";
    throw InputError(file.path() + ": results format_version " + shown +
                     " is not supported (this build reads version " +
                     std::to_string(kResultsFormatVersion) + ")");
  }
}

std::string FormatMeanCi(double mean, double half_width) {
  if (std::isnan(mean)) return "-";
  if (!std::isfinite(mean) || std::isnan(half_width) || IsNoise(half_width, mean))
    return FormatNumber(mean);
  const int decimals = DecimalsFor(half_width);
  if (decimals > 6)
    return FormatNumber(mean, 3) + " ± " + FormatNumber(half_width, 2);  // tiny: 1.9e-08 ± 3e-09
  return Fixed(mean, decimals) + " ± " + Fixed(half_width, decimals);
}

std::string FormatInterval(double value, double lo, double hi) {
  if (std::isnan(value)) return "-";
  if (!std::isfinite(value) || std::isnan(lo) || std::isnan(hi) || IsNoise(hi - lo, value))
    return FormatNumber(value);
  const int decimals = DecimalsFor((hi - lo) / 2);
  if (decimals > 6)
    return FormatNumber(value, 3) + " [" + FormatNumber(lo, 3) + ", " + FormatNumber(hi, 3) + "]";
  return Fixed(value, decimals) + " [" + Fixed(lo, decimals) + ", " + Fixed(hi, decimals) + "]";
}

GroupLabelParts ParseGroupLabel(const std::string& label) {
  // Labels are "agent key=value key=value ..." (farm::GroupLabel), and a value may hold spaces
  // ("-180, -60, 60, 180", "robosapien 1.5 -1 180 1"): a value runs up to the next " key=", a
  // key being a dotted config key, which no value of a swept key starts a word with.
  static const std::regex kKey(R"((?:^| )([A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z0-9_]+)+)=)");
  GroupLabelParts parts;
  const std::size_t space = label.find(' ');
  parts.agent = label.substr(0, space);
  if (space == std::string::npos) return parts;
  const std::string rest = label.substr(space);
  std::vector<std::smatch> keys;
  for (auto it = std::sregex_iterator(rest.begin(), rest.end(), kKey); it != std::sregex_iterator();
       ++it)
    keys.push_back(*it);
  for (std::size_t k = 0; k < keys.size(); ++k) {
    const auto from = static_cast<std::size_t>(keys[k].position(0) + keys[k].length(0));
    const auto to =
        k + 1 < keys.size() ? static_cast<std::size_t>(keys[k + 1].position(0)) : rest.size();
    parts.values.emplace_back(keys[k][1].str(), rest.substr(from, to - from));
  }
  return parts;
}

Table TidyTable(const Table& table) {
  const Column* group = table.Find("group");
  if (!group || !std::holds_alternative<std::vector<std::string>>(group->values)) return table;
  const auto& labels = std::get<std::vector<std::string>>(group->values);
  std::vector<std::string> agents;
  std::vector<std::string> keys;
  std::vector<std::map<std::string, std::string>> values(labels.size());
  for (std::size_t r = 0; r < labels.size(); ++r) {
    GroupLabelParts parts = ParseGroupLabel(labels[r]);
    agents.push_back(parts.agent);
    for (auto& [key, value] : parts.values) {
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(key);
      values[r][key] = std::move(value);
    }
  }
  Table tidy;
  tidy.columns.push_back({"agent", agents});
  std::set<std::string> names = {"agent"};
  for (const auto& column : table.columns) names.insert(column.name);
  std::map<std::string, int> short_uses;
  for (const auto& key : keys) ++short_uses[key.substr(key.rfind('.') + 1)];
  for (const auto& key : keys) {
    std::string name = key.substr(key.rfind('.') + 1);
    if (short_uses[name] > 1 || names.count(name)) name = key;
    std::vector<std::string> text;
    bool numeric = true;
    std::vector<double> numbers;
    for (std::size_t r = 0; r < labels.size(); ++r) {
      const auto found = values[r].find(key);
      text.push_back(found == values[r].end() ? "" : found->second);
      double number = std::nan("");
      if (!text.back().empty() && !ParseNumber(text.back(), number)) numeric = false;
      numbers.push_back(number);
    }
    if (numeric)
      tidy.columns.push_back({name, numbers});
    else
      tidy.columns.push_back({name, text});
  }
  for (const auto& column : table.columns) {
    if (&column != group) tidy.columns.push_back(column);
  }
  return tidy;
}

std::string RenderTable(const NamedTable& named, const ReportOptions& options) {
  const Table tidy = TidyTable(named.table);
  const std::vector<std::string> group = GroupColumns(named.table, tidy);
  if (options.format == ReportFormat::kCsv)
    return RenderCsv(tidy, SelectStored(tidy, group, options.columns));
  if (options.format == ReportFormat::kJson)
    return RenderJson(named, tidy, SelectStored(tidy, group, options.columns));
  const auto columns = SelectColumns(DisplayColumns(tidy), group, options.columns);
  std::size_t group_count = 0;
  while (group_count < columns.size() && group_count < group.size() &&
         columns[group_count].header == group[group_count]) {
    ++group_count;
  }
  if (group.empty() && !columns.empty()) group_count = 1;  // the first column names the row
  const std::size_t width = options.width ? options.width : TerminalWidth();
  return RenderText(named, columns, group_count, width, options.format == ReportFormat::kMarkdown);
}

std::string RenderTable(const std::string& title, const Table& table, ReportFormat format) {
  ReportOptions options;
  options.format = format;
  return RenderTable(NamedTable{title, title, table}, options);
}

namespace {

// Attributes of the wrong type in a file that passed RequireResultsFile: a damaged or foreign
// file, not a bug.
[[noreturn]] void WrongType(const std::string& path) {
  throw InputError(path + ": not a headstart results file (an attribute of the wrong type)");
}

std::string AttributeText(const AttributeValue& value) {
  return std::visit(
      [](const auto& v) -> std::string {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::string>)
          return v;
        else if constexpr (std::is_same_v<T, double>)
          return FormatNumber(v, 6);
        else
          return std::to_string(v);
      },
      value);
}

bool HasAttribute(const H5File& file, const std::string& path, const std::string& name) {
  const auto names = file.AttributeNames(path);
  return std::find(names.begin(), names.end(), name) != names.end();
}

std::vector<NamedTable> SelectTables(const std::string& results_path,
                                     const ReportOptions& options) {
  std::vector<NamedTable> all = ReadSummaryTables(results_path);
  if (options.tables.empty()) {
    // An empty report would look like a run that produced nothing.
    if (all.empty()) {
      throw InputError(results_path +
                       ": holds no summary tables (/summary): a file written before the summaries "
                       "existed, or not a farm run's results; its jobs are in /jobs (inspect)");
    }
    RequireColumns(all, options.columns);
    return all;
  }
  std::vector<NamedTable> selected;
  for (const std::string& name : options.tables) {
    const auto found =
        std::find_if(all.begin(), all.end(), [&](const NamedTable& t) { return t.name == name; });
    if (found == all.end()) {
      std::string list;
      for (const auto& t : all) list += (list.empty() ? "" : ", ") + t.name;
      throw InputError(results_path + ": --table " + name + " is not in the file: allowed " +
                       (list.empty() ? "(none: the file has no summary tables)" : list));
    }
    selected.push_back(*found);
  }
  RequireColumns(selected, options.columns);
  return selected;
}

}  // namespace

std::vector<NamedTable> ReadSummaryTables(const std::string& results_path) try {
  const H5File file(results_path, H5File::Mode::kReadOnly);
  RequireResultsFile(file);
  std::vector<std::string> names =
      file.Exists("/summary") ? file.Children("/summary") : std::vector<std::string>{};
  // Tables carry the order the farm wants them read in; without it, by name.
  const auto order_of = [&](const std::string& name) -> std::int64_t {
    if (!HasAttribute(file, "/summary/" + name, "order")) return INT64_MAX;
    return std::get<std::int64_t>(file.GetAttribute("/summary/" + name, "order"));
  };
  std::stable_sort(names.begin(), names.end(), [&](const std::string& a, const std::string& b) {
    return order_of(a) < order_of(b);
  });
  std::vector<NamedTable> tables;
  for (const std::string& name : names) {
    const std::string path = "/summary/" + name;
    NamedTable table{name, name, file.ReadTable(path)};
    if (HasAttribute(file, path, "title"))
      table.title = std::get<std::string>(file.GetAttribute(path, "title"));
    tables.push_back(std::move(table));
  }
  return tables;
} catch (const std::bad_variant_access&) {
  WrongType(results_path);
}

std::string ReportText(const std::string& results_path, const ReportOptions& options) {
  const std::vector<NamedTable> tables = SelectTables(results_path, options);
  std::ostringstream out;
  if (options.format == ReportFormat::kJson) {
    out << "{\"tables\": [";
    for (std::size_t t = 0; t < tables.size(); ++t)
      out << (t ? ",\n  " : "\n  ") << RenderTable(tables[t], options);
    out << "\n]}\n";
    return out.str();
  }
  if (options.format == ReportFormat::kCsv && tables.size() != 1) {
    // Long format: one file for every table, loadable with one read_csv.
    out << "table,row,column,value\n";
    for (const auto& named : tables) {
      const Table tidy = TidyTable(named.table);
      const auto columns = SelectStored(tidy, GroupColumns(named.table, tidy), options.columns);
      for (std::size_t r = 0; r < tidy.rows(); ++r) {
        for (const Column* column : columns) {
          out << CsvField(named.name) << "," << r << "," << CsvField(column->name) << ","
              << RawCell(*column, r, false) << "\n";
        }
      }
    }
    return out.str();
  }
  for (std::size_t t = 0; t < tables.size(); ++t) {
    out << RenderTable(tables[t], options);
    if (options.format != ReportFormat::kCsv && t + 1 < tables.size()) out << "\n";
  }
  return out.str();
}

std::string ReportText(const std::string& results_path, ReportFormat format) {
  ReportOptions options;
  options.format = format;
  return ReportText(results_path, options);
}

std::vector<std::string> WriteCsvTables(const std::string& results_path,
                                        const ReportOptions& options, const std::string& dir) {
  const std::vector<NamedTable> tables = SelectTables(results_path, options);
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw InputError(dir + ": cannot create the folder: " + error.message());
  ReportOptions csv = options;
  csv.format = ReportFormat::kCsv;
  std::vector<std::string> written;
  for (const auto& named : tables) {
    const std::string path = (std::filesystem::path(dir) / (named.name + ".csv")).string();
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << RenderTable(named, csv);
    out.flush();
    if (!out) throw InputError(path + ": cannot write (disk full or not writable)");
    written.push_back(path);
  }
  return written;
}

std::string InspectResultsText(const std::string& results_path) try {
  const H5File file(results_path, H5File::Mode::kReadOnly);
  RequireResultsFile(file);
  std::ostringstream out;
  out << results_path << ": headstart results\n";
  for (const std::string& name : file.AttributeNames("/")) {
    if (name == "config") continue;
    out << "  " << name << " = " << AttributeText(file.GetAttribute("/", name)) << "\n";
  }
  if (file.Exists("/provenance")) {
    out << "  provenance (the build and inputs that made this file):\n";
    for (const std::string& name : file.AttributeNames("/provenance")) {
      out << "    " << name << " = " << AttributeText(file.GetAttribute("/provenance", name))
          << "\n";
    }
    if (file.Exists("/provenance/files")) {
      const Table files = file.ReadTable("/provenance/files");
      for (std::size_t r = 0; r < files.rows(); ++r) {
        out << "    " << DisplayCell(*files.Find("role"), r) << " "
            << DisplayCell(*files.Find("path"), r) << " sha256 "
            << DisplayCell(*files.Find("sha256"), r) << "\n";
      }
    }
  }
  const auto jobs = file.Children("/jobs");
  out << "  " << jobs.size() << " jobs\n";
  for (const std::string& job : jobs) {
    const std::string group = "/jobs/" + job;
    out << "  " << job << ": task " << AttributeText(file.GetAttribute(group, "task")) << ", agent "
        << AttributeText(file.GetAttribute(group, "agent")) << ", robot "
        << AttributeText(file.GetAttribute(group, "robot")) << ", seed index "
        << AttributeText(file.GetAttribute(group, "seed_index")) << "\n";
    for (const std::string& child : file.Children(group)) {
      const std::string path = group + "/" + child;
      if (child == "episodes") {
        out << "    episodes: " << file.ReadTable(path).rows() << " rows\n";
      } else {
        out << "    " << child;
        if (file.IsGroup(path)) {
          // Groups such as timing hold attributes only; others hold datasets and groups.
          const std::size_t children = file.Children(path).size();
          const std::size_t attributes = file.AttributeNames(path).size();
          out << ": ";
          if (children > 0 || attributes == 0) out << children << " entries";
          if (children > 0 && attributes > 0) out << ", ";
          if (attributes > 0) out << attributes << " attributes";
        }
        out << "\n";
      }
    }
  }
  if (file.Exists("/summary")) {
    out << "  summary tables:";
    for (const auto& name : file.Children("/summary")) out << " " << name;
    out << "\n";
  }
  return out.str();
} catch (const std::bad_variant_access&) {
  WrongType(results_path);
}

}  // namespace headstart::io
