#pragma once
// The report's tables, computed once when results are assembled and stored under /summary so that
// `headstart report` and the plot tools need not recompute them.

#include <cstddef>
#include <functional>
#include <list>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "farm/experiment.hpp"
#include "farm/job.hpp"
#include "io/h5.hpp"

namespace headstart::farm {

/// The finished jobs' results by index into experiment.jobs, read on demand and only a few at a
/// time, so that assembling a run needs the memory of a few jobs, not of the whole run. A reference
/// from operator[] stays valid until kCachedJobs other jobs have been asked for. Not thread-safe.
class JobResultsView {
 public:
  static constexpr std::size_t kCachedJobs = 4;
  using Loader = std::function<JobResults(std::size_t)>;
  JobResultsView(std::size_t size, Loader load) : size_(size), load_(std::move(load)) {}
  /// Results held in memory (tests, small tools).
  JobResultsView(const std::vector<JobResults>& results)  // NOLINT(google-explicit-constructor)
      : size_(results.size()), memory_(&results) {}
  std::size_t size() const { return size_; }
  bool loads_on_demand() const { return memory_ == nullptr; }  // by the loader, not held in memory
  const JobResults& operator[](std::size_t index) const;

 private:
  std::size_t size_ = 0;
  Loader load_;
  const std::vector<JobResults>* memory_ = nullptr;
  mutable std::list<std::pair<std::size_t, JobResults>> cache_;  // most recently used first
};

struct SummaryTable {
  std::string name;   // stored as /summary/<name>
  std::string title;  // one line shown above the table by the report
  io::Table table;
};

/// Label of a job's group in summaries: agent plus its sweep point (seeds are pooled).
std::string GroupLabel(const JobSpec& job);

/// The jobs of `task` that have episodes, grouped by GroupLabel; labels in the order in which
/// groups first appear, members in job order.
struct JobGroups {
  std::vector<std::string> labels;
  std::map<std::string, std::vector<std::size_t>> members;
};
JobGroups GroupJobsWithEpisodes(const ExperimentSpec& experiment, const JobResultsView& results,
                                const std::string& task);

/// Per task: every episode figure, per-job mean over episodes, then mean and 95% CI over seeds.
SummaryTable EpisodeSummary(const ExperimentSpec& experiment, const JobResultsView& results,
                            const std::string& task);

/// Orders a table's rows by group: by the value of a swept "*.expert" key, then by agent (in the
/// order agents first appear), then by the other swept keys (numbers as numbers). Rows of one group
/// keep their order.
void OrderGroups(io::Table& table);

/// Every summary table of the experiment (rows ordered by OrderGroups).
std::vector<SummaryTable> BuildSummaries(const ExperimentSpec& experiment,
                                         const JobResultsView& results);

}  // namespace headstart::farm
