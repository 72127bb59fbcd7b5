#pragma once
// `headstart report` and `headstart inspect`: render the /summary tables of a results.h5 (computed
// by the farm when it assembled the file) and describe what a results file holds.
//
// Column conventions of the stored tables, which the text and markdown views merge into one
// column: X_mean with X_ci95 shows as "X" = "mean ± half-width"; C with C_lo and C_hi shows as
// "C" = "value [lo, hi]" (an interval that need not be symmetric, e.g. Wilson or bootstrap). A
// "group" column ("agent key=value ...") is split into "agent" and one column per swept key in
// every view. Missing values: "-" in text and markdown, an empty field in CSV, null in JSON.

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "io/h5.hpp"

namespace headstart::io {

/// The results.h5 format this build reads and writes (README "results.h5").
inline constexpr std::int64_t kResultsFormatVersion = 1;

/// Throws InputError naming the file unless it is a headstart results file (a /jobs group and a
/// root format_version attribute) of kResultsFormatVersion.
void RequireResultsFile(const H5File& file);

enum class ReportFormat { kText, kMarkdown, kCsv, kJson };

/// Throws InputError naming the allowed formats.
ReportFormat ParseReportFormat(const std::string& name);

struct ReportOptions {
  ReportFormat format = ReportFormat::kText;
  std::size_t width = 0;  // text: longest line; 0 = the terminal's width (100 off a terminal)
  std::vector<std::string> tables;  // /summary names to show; empty = all
  std::vector<std::string>
      columns;  // columns to show besides the group's (display or stored names); empty = all
};

struct NamedTable {
  std::string name;  // the /summary name, stable across versions
  std::string title;
  Table table;
};

/// Width of the terminal on stdout, else $COLUMNS, else 100.
std::size_t TerminalWidth();

/// A summary row's group label "agent key=value key=value ..." in parts; values may hold spaces.
struct GroupLabelParts {
  std::string agent;
  std::vector<std::pair<std::string, std::string>> values;  // swept key, its value
};
GroupLabelParts ParseGroupLabel(const std::string& label);

/// The table with its "group" column split into "agent" and one column per swept key (named by
/// the key without its section unless that clashes); a key column whose values are all numbers
/// becomes a float column, a missing key a missing value. Tables without a group stay as they are.
Table TidyTable(const Table& table);

/// Display text of a mean and its 95% half-width: the half-width with two significant digits and
/// the mean rounded to the same decimal; a half-width that is floating-point noise (below 1e-9 of
/// the mean) or missing is not shown.
std::string FormatMeanCi(double mean, double half_width);
/// "value [lo, hi]" rounded like FormatMeanCi; a zero-width or missing interval shows the value.
std::string FormatInterval(double value, double lo, double hi);

/// Renders one table (after TidyTable), keeping only `options.columns` (plus the group's columns).
/// Text tables wider than the width are split into parts that repeat the group's columns. CSV is
/// one header line and one line per row (pandas.read_csv reads it without options). Throws
/// InputError for a column name the table does not have when the table is the only one asked for.
std::string RenderTable(const NamedTable& table, const ReportOptions& options);
/// Compatibility form: every column, text at the terminal's width.
std::string RenderTable(const std::string& title, const Table& table, ReportFormat format);

/// The /summary tables in the order the farm stored (attribute "order"), then by name. Throws
/// InputError when the file is missing, not HDF5 or not a headstart results file.
std::vector<NamedTable> ReadSummaryTables(const std::string& results_path);

/// The report: every (or every selected) table. CSV with several tables is long format
/// (table,row,column,value); with one table it is that table. JSON is
/// {"tables": [{"name", "title", "columns", "rows": [{column: typed value}]}]}.
/// Throws InputError naming the allowed names for an unknown --table or --columns entry.
std::string ReportText(const std::string& results_path, const ReportOptions& options);
std::string ReportText(const std::string& results_path, ReportFormat format);

/// Writes DIR/NAME.csv for every selected table and returns the paths written.
std::vector<std::string> WriteCsvTables(const std::string& results_path,
                                        const ReportOptions& options, const std::string& dir);

/// Root attributes, provenance, then each job with its task, agent, robot, seed, episodes and
/// datasets.
std::string InspectResultsText(const std::string& results_path);

}  // namespace headstart::io
