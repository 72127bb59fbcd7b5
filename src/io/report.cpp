#include "io/report.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <iomanip>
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

namespace {

std::string FormatNumber(double value, int significant = 4) {
  if (std::isnan(value)) return "-";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::ostringstream out;
  out << std::setprecision(significant) << value;
  return out.str();
}

std::string ShortestNumber(double value) {
  if (!std::isfinite(value)) return "null";
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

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
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string out = "\"";
  for (const char c : text) out += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

// A cell of column `c` at `row` as display text (text/markdown) or raw text (csv).
std::string Cell(const Column& column, std::size_t row, bool raw) {
  return std::visit([&](const auto& values) -> std::string {
    using T = typename std::decay_t<decltype(values)>::value_type;
    if constexpr (std::is_same_v<T, std::string>) return values[row];
    else if constexpr (std::is_same_v<T, double>) return raw ? ShortestNumber(values[row]) : FormatNumber(values[row]);
    else return std::to_string(values[row]);
  }, column.values);
}

double NumberAt(const Column& column, std::size_t row) {
  return std::visit([&](const auto& values) -> double {
    using T = typename std::decay_t<decltype(values)>::value_type;
    if constexpr (std::is_same_v<T, std::string>) return std::nan("");
    else return static_cast<double>(values[row]);
  }, column.values);
}

struct DisplayColumn {
  std::string header;
  std::vector<std::string> cells;
};

std::vector<DisplayColumn> DisplayColumns(const Table& table) {
  std::vector<DisplayColumn> columns;
  const std::size_t rows = table.rows();
  for (std::size_t c = 0; c < table.columns.size(); ++c) {
    const Column& column = table.columns[c];
    const std::string& name = column.name;
    const bool is_mean = name.size() > 5 && name.compare(name.size() - 5, 5, "_mean") == 0;
    const Column* ci = is_mean ? table.Find(name.substr(0, name.size() - 5) + "_ci95") : nullptr;
    if (name.size() > 5 && name.compare(name.size() - 5, 5, "_ci95") == 0 &&
        table.Find(name.substr(0, name.size() - 5) + "_mean")) {
      continue;  // shown with its mean
    }
    DisplayColumn display;
    display.header = ci ? name.substr(0, name.size() - 5) : name;
    for (std::size_t r = 0; r < rows; ++r) {
      if (ci) {
        const double half = NumberAt(*ci, r);
        display.cells.push_back(FormatNumber(NumberAt(column, r)) +
                                (std::isnan(half) ? "" : " ± " + FormatNumber(half, 2)));
      } else {
        display.cells.push_back(Cell(column, r, false));
      }
    }
    columns.push_back(std::move(display));
  }
  return columns;
}

}  // namespace

std::string RenderTable(const std::string& title, const Table& table, ReportFormat format) {
  std::ostringstream out;
  const std::size_t rows = table.rows();
  if (format == ReportFormat::kCsv) {
    out << "# " << title << "\n";
    for (std::size_t c = 0; c < table.columns.size(); ++c) out << (c ? "," : "") << CsvField(table.columns[c].name);
    out << "\n";
    for (std::size_t r = 0; r < rows; ++r) {
      for (std::size_t c = 0; c < table.columns.size(); ++c) out << (c ? "," : "") << CsvField(Cell(table.columns[c], r, true));
      out << "\n";
    }
    return out.str();
  }
  if (format == ReportFormat::kJson) {
    out << "{\"title\": " << JsonString(title) << ", \"rows\": [";
    for (std::size_t r = 0; r < rows; ++r) {
      out << (r ? ", " : "") << "{";
      for (std::size_t c = 0; c < table.columns.size(); ++c) {
        const Column& column = table.columns[c];
        out << (c ? ", " : "") << JsonString(column.name) << ": ";
        if (std::holds_alternative<std::vector<std::string>>(column.values)) out << JsonString(Cell(column, r, true));
        else out << Cell(column, r, true);
      }
      out << "}";
    }
    out << "]}";
    return out.str();
  }
  const std::vector<DisplayColumn> columns = DisplayColumns(table);
  if (format == ReportFormat::kMarkdown) {
    out << "**" << title << "**\n\n|";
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
  // Plain text: columns padded to their widest cell ("±" counts as one character).
  const auto width = [](const std::string& s) {
    std::size_t n = 0;
    for (const unsigned char c : s) n += (c & 0xC0) != 0x80;
    return n;
  };
  std::vector<std::size_t> widths;
  for (const auto& column : columns) {
    std::size_t w = width(column.header);
    for (const auto& cell : column.cells) w = std::max(w, width(cell));
    widths.push_back(w);
  }
  const auto pad = [&](const std::string& s, std::size_t w) { return s + std::string(w - width(s), ' '); };
  out << title << "\n";
  for (std::size_t c = 0; c < columns.size(); ++c) out << (c ? "  " : "  ") << pad(columns[c].header, widths[c]);
  out << "\n";
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < columns.size(); ++c) out << "  " << pad(columns[c].cells[r], widths[c]);
    out << "\n";
  }
  return out.str();
}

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

namespace {

// Attributes of the wrong type in a file that passed RequireResultsFile: a damaged or foreign
// file, not a bug.
[[noreturn]] void WrongType(const std::string& path) {
  throw InputError(path + ": not a headstart results file (an attribute of the wrong type)");
}

std::string AttributeText(const AttributeValue& value) {
  return std::visit([](const auto& v) -> std::string {
    using T = std::decay_t<decltype(v)>;
    if constexpr (std::is_same_v<T, std::string>) return v;
    else if constexpr (std::is_same_v<T, double>) return FormatNumber(v, 6);
    else return std::to_string(v);
  }, value);
}

}  // namespace

std::string ReportText(const std::string& results_path, ReportFormat format) try {
  const H5File file(results_path, H5File::Mode::kReadOnly);
  RequireResultsFile(file);
  std::ostringstream out;
  std::vector<std::string> names = file.Exists("/summary") ? file.Children("/summary") : std::vector<std::string>{};
  // Tables carry the order the farm wants them read in; without it, by name.
  const auto order_of = [&](const std::string& name) -> std::int64_t {
    const auto attributes = file.AttributeNames("/summary/" + name);
    if (std::find(attributes.begin(), attributes.end(), "order") == attributes.end()) return INT64_MAX;
    return std::get<std::int64_t>(file.GetAttribute("/summary/" + name, "order"));
  };
  std::stable_sort(names.begin(), names.end(),
                   [&](const std::string& a, const std::string& b) { return order_of(a) < order_of(b); });
  if (format == ReportFormat::kJson) out << "[";
  bool first = true;
  for (const std::string& name : names) {
    const std::string path = "/summary/" + name;
    std::string title = name;
    const auto attributes = file.AttributeNames(path);
    if (std::find(attributes.begin(), attributes.end(), "title") != attributes.end()) {
      title = std::get<std::string>(file.GetAttribute(path, "title"));
    }
    if (format == ReportFormat::kJson) out << (first ? "" : ",\n ");
    out << RenderTable(title, file.ReadTable(path), format);
    if (format != ReportFormat::kJson) out << "\n";
    first = false;
  }
  if (format == ReportFormat::kJson) out << "]\n";
  return out.str();
} catch (const std::bad_variant_access&) {
  WrongType(results_path);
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
  const auto jobs = file.Children("/jobs");
  out << "  " << jobs.size() << " jobs\n";
  for (const std::string& job : jobs) {
    const std::string group = "/jobs/" + job;
    out << "  " << job << ": task " << AttributeText(file.GetAttribute(group, "task")) << ", agent "
        << AttributeText(file.GetAttribute(group, "agent")) << ", robot "
        << AttributeText(file.GetAttribute(group, "robot")) << ", seed "
        << AttributeText(file.GetAttribute(group, "seed_index")) << "\n";
    for (const std::string& child : file.Children(group)) {
      const std::string path = group + "/" + child;
      if (child == "episodes") {
        out << "    episodes: " << file.ReadTable(path).rows() << " rows\n";
      } else {
        out << "    " << child << (file.IsGroup(path) ? ": " + std::to_string(file.Children(path).size()) + " entries" : "") << "\n";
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
