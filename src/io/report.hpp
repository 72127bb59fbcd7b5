#pragma once
// `headstart report` and `headstart inspect`: render the /summary tables of a results.h5 (computed
// by the farm when it assembled the file) and describe what a results file holds.

#include <cstdint>
#include <string>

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

/// Renders one table. In text and markdown, column pairs X_mean / X_ci95 show as one "X" column
/// "mean ± ci"; csv and json keep every column as stored.
std::string RenderTable(const std::string& title, const Table& table, ReportFormat format);

/// Every /summary table of the file. Throws InputError when the file is missing, not HDF5 or not
/// a headstart results file.
std::string ReportText(const std::string& results_path, ReportFormat format);

/// Root attributes, then each job with its task, agent, robot, seed, episodes and datasets.
std::string InspectResultsText(const std::string& results_path);

}  // namespace headstart::io
