#include "farm/summary.hpp"

#include <cstdlib>
#include <map>
#include <set>
#include <sstream>

#include "core/error.hpp"
#include "farm/results_file.hpp"
#include "farm/statistics.hpp"
#include "farm/task_kinds.hpp"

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

JobGroups GroupJobsWithEpisodes(const ExperimentSpec& experiment, const JobResultsView& results,
                                const std::string& task) {
  JobGroups groups;
  for (std::size_t i = 0; i < experiment.jobs.size(); ++i) {
    const JobSpec& job = experiment.jobs[i];
    if (job.task != task || results[i].episodes.empty()) continue;
    const std::string label = GroupLabel(job);
    if (!groups.members.count(label)) groups.labels.push_back(label);
    groups.members[label].push_back(i);
  }
  return groups;
}

SummaryTable EpisodeSummary(const ExperimentSpec& experiment, const JobResultsView& results,
                            const std::string& task) {
  auto [labels, members] = GroupJobsWithEpisodes(experiment, results, task);
  const TaskKind* kind = FindTaskKind(task);
  // A job's episodes the summary counts: all, or (a kind that says which) a copy of those,
  // valid until the next call.
  std::vector<tasks::EpisodeRecord> kept;
  const auto counted = [kind, &kept](const std::vector<tasks::EpisodeRecord>& episodes)
      -> const std::vector<tasks::EpisodeRecord>& {
    if (!kind || !kind->in_episode_summary) return episodes;
    kept.clear();
    for (const auto& episode : episodes) {
      if (kind->in_episode_summary(episode.phase)) kept.push_back(episode);
    }
    return kept;
  };
  SummaryTable summary;
  summary.name = task + "_episodes";
  summary.title = task + ": per-episode figures, mean over each job's " +
                  (kind && !kind->episode_summary_text.empty() ? kind->episode_summary_text
                                                               : std::string("episodes")) +
                  ", then mean ± 95% Student-t CI over seeds";
  if (labels.empty()) return summary;

  // Numeric columns of the episodes table, in its order (phase and episode index are not figures).
  const io::Table first = EpisodesTable(counted(results[members[labels.front()].front()].episodes));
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
      const io::Table table = EpisodesTable(counted(results[i].episodes));
      for (std::size_t f = 0; f < figures.size(); ++f) {
        const io::Column* column = table.Find(figures[f]);
        double sum = 0.0;
        std::size_t count = 0;
        if (column) {
          std::visit(
              [&](const auto& values) {
                for (const auto& v : values) {
                  if constexpr (!std::is_same_v<std::decay_t<decltype(v)>, std::string>) {
                    sum += static_cast<double>(v);
                    ++count;
                  }
                }
              },
              column->values);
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

namespace {

bool ParseNumber(const std::string& text, double& value) {
  char* end = nullptr;
  value = std::strtod(text.c_str(), &end);
  return !text.empty() && end == text.c_str() + text.size();
}

// Sweep values compare as numbers when both are numbers (beta=0.25 before beta=1), else as text.
bool ValueLess(const std::string& a, const std::string& b) {
  double x = 0.0, y = 0.0;
  if (ParseNumber(a, x) && ParseNumber(b, y)) return x < y;
  return a < b;
}

}  // namespace

void OrderGroups(io::Table& table) {
  const io::Column* group = table.Find("group");
  if (!group || !std::holds_alternative<std::vector<std::string>>(group->values)) return;
  const auto labels = std::get<std::vector<std::string>>(group->values);
  struct Key {
    std::string expert;
    std::size_t agent_rank = 0;
    std::vector<std::pair<std::string, std::string>> others;  // (key, value) in the label's order
  };
  std::map<std::string, std::size_t> agent_rank;
  std::vector<Key> keys;
  for (const std::string& label : labels) {
    std::istringstream words(label);
    std::string agent, word;
    words >> agent;
    Key key;
    key.agent_rank = agent_rank.emplace(agent, agent_rank.size()).first->second;
    while (words >> word) {
      const auto eq = word.find('=');
      const std::string name = word.substr(0, eq),
                        value = eq == std::string::npos ? "" : word.substr(eq + 1);
      if (name.size() >= 7 && name.compare(name.size() - 7, 7, ".expert") == 0)
        key.expert = value;
      else
        key.others.emplace_back(name, value);
    }
    keys.push_back(std::move(key));
  }
  std::vector<std::size_t> order(labels.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const Key &x = keys[a], &y = keys[b];
    if (x.expert != y.expert) return x.expert < y.expert;
    if (x.agent_rank != y.agent_rank) return x.agent_rank < y.agent_rank;
    for (std::size_t k = 0; k < std::min(x.others.size(), y.others.size()); ++k) {
      if (x.others[k].first != y.others[k].first) return x.others[k].first < y.others[k].first;
      if (x.others[k].second != y.others[k].second)
        return ValueLess(x.others[k].second, y.others[k].second);
    }
    return x.others.size() < y.others.size();
  });
  for (io::Column& column : table.columns) {
    std::visit(
        [&](auto& values) {
          auto sorted = values;
          for (std::size_t i = 0; i < order.size(); ++i) sorted[i] = values[order[i]];
          values = std::move(sorted);
        },
        column.values);
  }
}

std::vector<SummaryTable> BuildSummaries(const ExperimentSpec& experiment,
                                         const JobResultsView& results) {
  std::vector<SummaryTable> tables;
  std::set<std::string> tasks_seen;
  for (const auto& job : experiment.jobs) {
    if (tasks_seen.insert(job.task).second)
      tables.push_back(EpisodeSummary(experiment, results, job.task));
  }
  for (const std::string& task : tasks_seen) {
    const TaskKind* kind = FindTaskKind(task);
    if (kind && kind->add_summaries) kind->add_summaries(experiment, results, tables);
  }
  for (SummaryTable& table : tables) OrderGroups(table.table);
  return tables;
}

}  // namespace headstart::farm
