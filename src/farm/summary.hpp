#pragma once
// The report's tables, computed once when results are assembled and stored under /summary so that
// `headstart report` and the plot tools need not recompute them.

#include <string>
#include <utility>
#include <vector>

#include "farm/experiment.hpp"
#include "farm/job.hpp"
#include "io/h5.hpp"

namespace headstart::farm {

struct SummaryTable {
  std::string name;     // stored as /summary/<name>
  std::string title;    // one line shown above the table by the report
  io::Table table;
};

/// Label of a job's group in summaries: agent plus its sweep point (seeds are pooled).
std::string GroupLabel(const JobSpec& job);

/// Per task: every episode figure, per-job mean over episodes, then mean and 95% CI over seeds.
SummaryTable EpisodeSummary(const ExperimentSpec& experiment, const std::vector<JobResults>& results,
                            const std::string& task);

/// Orders a table's rows by group: by the value of a swept "*.expert" key, then by agent (in the
/// order agents first appear), then by the other swept keys (numbers as numbers). Rows of one group
/// keep their order.
void OrderGroups(io::Table& table);

/// Every summary table of the experiment (rows ordered by OrderGroups).
std::vector<SummaryTable> BuildSummaries(const ExperimentSpec& experiment,
                                         const std::vector<JobResults>& results);

}  // namespace headstart::farm
