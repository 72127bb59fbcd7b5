// results.h5 as written from jobs loaded on demand (a run folder's checkpoints, a merge's shards):
// each job is loaded once, and the summaries equal those written from results held in memory.

#include "farm/results_file.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "farm/experiment.hpp"
#include "farm/jobs.hpp"
#include "io/config.hpp"
#include "io/h5.hpp"

namespace headstart::farm {
namespace {

namespace fs = std::filesystem;

// Every task, a few short episodes per job (tests/configs/pinned.ini in miniature).
ExperimentSpec SmallExperiment(const fs::path& dir) {
  const std::string ini = (dir / "run.ini").string();
  std::ofstream(ini)
      << "[run]\nseeds = 2\n"
         "[scripted]\nenabled = true\nagents = chase\nepisodes = 1\nepisode_seconds = 2\n"
         "[head]\nenabled = true\nagents = uniform, rl\nsoccer_episodes = 1\n"
         "soccer_decisions = 3\nfixed_episodes = 1\nfixed_decisions = 2\n"
         "test_positions = 2\ntest_decisions = 2\n"
         "[dribble]\nenabled = true\nagents = fsm, imitative\nexpert_episodes = 2\n"
         "eval_episodes = 1\nepisodes = 2\nblock = 1\nepisode_seconds = 3\n";
  return BuildExperiment(
      std::make_shared<const io::Config>(io::LoadConfig(ExperimentSchema(), {ini}, {})));
}

std::vector<JobResults> RunJobs(const ExperimentSpec& spec) {
  std::vector<JobResults> results;
  results.reserve(spec.jobs.size());  // FinishedJobs points into it
  FinishedJobs finished;
  for (const JobSpec& job : spec.jobs) {
    FinishedJobs deps;
    for (const auto& dep : job.depends_on) deps[dep] = finished.at(dep);
    auto made = MakeJob(job, spec, deps);
    JobResults r;
    for (std::int64_t e = 0; e < job.episodes; ++e) r.episodes.push_back(made->RunEpisode(e));
    made->CollectResults(r);
    results.push_back(std::move(r));
    finished[job.id] = &results.back();
  }
  return results;
}

TEST(ResultsFile, JobsLoadedOnDemandAreLoadedOnceAndGiveTheSameSummaries) {
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("results_file_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const ExperimentSpec spec = SmallExperiment(dir);
  const std::vector<JobResults> results = RunJobs(spec);
  const std::vector<JobTiming> timing(results.size());
  const RunTiming run_timing{"2026-01-01T00:00:00Z", 1.0, 1};

  const std::string in_memory = (dir / "in_memory.h5").string();
  WriteResultsFile(in_memory, spec, results, timing, run_timing);
  std::vector<int> loads(results.size(), 0);
  const JobResultsView on_demand(results.size(), [&](std::size_t i) {
    ++loads[i];
    return results[i];
  });
  const std::string loaded = (dir / "on_demand.h5").string();
  WriteResultsFile(loaded, spec, on_demand, timing, run_timing);

  for (std::size_t i = 0; i < loads.size(); ++i) EXPECT_EQ(loads[i], 1) << spec.jobs[i].id;
  const io::H5File a(in_memory, io::H5File::Mode::kReadOnly);
  const io::H5File b(loaded, io::H5File::Mode::kReadOnly);
  const std::vector<std::string> tables = a.Children("/summary");
  EXPECT_EQ(tables, b.Children("/summary"));
  // The head curve reads a job matrix and the dribble tables attributes: both must be kept.
  EXPECT_NE(std::find(tables.begin(), tables.end(), "head_curve"), tables.end());
  EXPECT_NE(std::find(tables.begin(), tables.end(), "dribble_learners"), tables.end());
  for (const std::string& name : tables) {
    const io::Table ta = a.ReadTable("/summary/" + name), tb = b.ReadTable("/summary/" + name);
    ASSERT_EQ(ta.columns.size(), tb.columns.size()) << name;
    ASSERT_GT(ta.rows(), 0u) << name;
    for (std::size_t c = 0; c < ta.columns.size(); ++c) {
      EXPECT_EQ(ta.columns[c].name, tb.columns[c].name) << name;
      // NaN marks "no value": equal when both are NaN, otherwise bit for bit.
      if (const auto* da = std::get_if<std::vector<double>>(&ta.columns[c].values)) {
        const auto& db = std::get<std::vector<double>>(tb.columns[c].values);
        ASSERT_EQ(da->size(), db.size());
        for (std::size_t r = 0; r < da->size(); ++r) {
          EXPECT_TRUE(((*da)[r] == db[r]) || (std::isnan((*da)[r]) && std::isnan(db[r])))
              << name << "." << ta.columns[c].name << "[" << r << "]";
        }
      } else {
        EXPECT_EQ(ta.columns[c].values, tb.columns[c].values) << name << "." << ta.columns[c].name;
      }
    }
  }
}

}  // namespace
}  // namespace headstart::farm
