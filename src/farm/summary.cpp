#include "farm/summary.hpp"

#include <map>
#include <set>

#include "core/error.hpp"
#include "farm/results_file.hpp"
#include "farm/task_kinds.hpp"
#include "farm/statistics.hpp"

namespace headstart::farm {

std::string GroupLabel(const JobSpec& job) {
  std::string label = job.agent;
  for (const auto& [key, value] : job.sweep_point) label += " " + key + "=" + value;
  return label;
}

const JobResults& JobResultsView::operator[](std::size_t index) const {
  HEADSTART_DEMAND(index < size_, "job results index out of range");
  if (memory_) return (*memory_)[index];
  for (auto it = cache_.begin(); it != cache_.end(); ++it) {
    if (it->first == index) {
      cache_.splice(cache_.begin(), cache_, it);
      return cache_.front().second;
    }
  }
  cache_.emplace_front(index, load_(index));
  if (cache_.size() > kCachedJobs) cache_.pop_back();
  return cache_.front().second;
}

SummaryTable EpisodeSummary(const ExperimentSpec& experiment, const JobResultsView& results,
                            const std::string& task) {
  // Group jobs by label, keeping the order in which groups first appear.
  std::vector<std::string> labels;
  std::map<std::string, std::vector<std::size_t>> members;
  for (std::size_t i = 0; i < experiment.jobs.size(); ++i) {
    const JobSpec& job = experiment.jobs[i];
    if (job.task != task || results[i].episodes.empty()) continue;
    const std::string label = GroupLabel(job);
    if (!members.count(label)) labels.push_back(label);
    members[label].push_back(i);
  }
  SummaryTable summary;
  summary.name = task + "_episodes";
  summary.title = task + ": per-episode figures, mean over each job's episodes, then mean +- 95% CI over seeds";
  if (labels.empty()) return summary;

  // Numeric columns of the episodes table, in its order (phase and episode index are not figures).
  const io::Table first = EpisodesTable(results[members[labels.front()].front()].episodes);
  std::vector<std::string> figures;
  for (const auto& column : first.columns) {
    if (column.name == "episode" || column.name == "phase") continue;
    figures.push_back(column.name);
  }
  std::vector<std::string> group_column;
  std::vector<std::int64_t> seeds_column;
  std::vector<std::vector<double>> means(figures.size()), cis(figures.size());
  for (const std::string& label : labels) {
    group_column.push_back(label);
    seeds_column.push_back(static_cast<std::int64_t>(members[label].size()));
    // Job by job (each read once), then figure by figure over the seeds.
    std::vector<std::vector<double>> per_job(figures.size());
    for (const std::size_t i : members[label]) {
      const io::Table table = EpisodesTable(results[i].episodes);
      for (std::size_t f = 0; f < figures.size(); ++f) {
        const io::Column* column = table.Find(figures[f]);
        double sum = 0.0;
        std::size_t count = 0;
        if (column) {
          std::visit([&](const auto& values) {
            for (const auto& v : values) {
              if constexpr (!std::is_same_v<std::decay_t<decltype(v)>, std::string>) {
                sum += static_cast<double>(v);
                ++count;
              }
            }
          }, column->values);
        }
        per_job[f].push_back(count ? sum / static_cast<double>(count) : std::nan(""));
      }
    }
    for (std::size_t f = 0; f < figures.size(); ++f) {
      const MeanCi stat = MeanWithCi(per_job[f]);
      means[f].push_back(stat.mean);
      cis[f].push_back(stat.half_width);
    }
  }
  summary.table.columns.push_back({"group", group_column});
  summary.table.columns.push_back({"seeds", seeds_column});
  for (std::size_t f = 0; f < figures.size(); ++f) {
    summary.table.columns.push_back({figures[f] + "_mean", means[f]});
    summary.table.columns.push_back({figures[f] + "_ci95", cis[f]});
  }
  return summary;
}

std::vector<SummaryTable> BuildSummaries(const ExperimentSpec& experiment, const JobResultsView& results) {
  std::vector<SummaryTable> tables;
  std::set<std::string> tasks_seen;
  for (const auto& job : experiment.jobs) {
    if (tasks_seen.insert(job.task).second) tables.push_back(EpisodeSummary(experiment, results, job.task));
  }
  for (const std::string& task : tasks_seen) {
    const TaskKind* kind = FindTaskKind(task);
    if (kind && kind->add_summaries) kind->add_summaries(experiment, results, tables);
  }
  return tables;
}

}  // namespace headstart::farm
