// What replays read from a finished run: the stored row of an episode (with errors naming the job
// or the episode range), a dependency's results rebuilt from results.h5 so that a learner made
// from them plays exactly as one made from the expert in memory, the row comparison, and the
// --record spec.

#include "farm/replay.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "farm/experiment.hpp"
#include "farm/jobs.hpp"
#include "farm/results_file.hpp"
#include "io/config.hpp"

namespace headstart::farm {
namespace {

namespace fs = std::filesystem;

struct SmallRun {
  ExperimentSpec spec;
  std::vector<JobResults> results;
  std::string results_path;
};

// A dribble run: per seed an FSM expert and its learners, 2 + 2 episodes each, written as
// results.h5.
SmallRun MakeSmallRun(const std::string& name) {
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("replay_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string ini = (dir / "run.ini").string();
  std::ofstream(ini)
      << "[run]\nseeds = 1\n[dribble]\nenabled = true\nepisode_seconds = 3\nexpert_episodes = 2\n"
         "eval_episodes = 1\nepisodes = 2\nblock = 1\nstarts = easy\n[sweep]\ndribble.expert = "
         "fsm\n";
  SmallRun run;
  run.spec = BuildExperiment(
      std::make_shared<const io::Config>(io::LoadConfig(ExperimentSchema(), {ini}, {})));
  FinishedJobs finished;
  run.results.reserve(run.spec.jobs.size());
  for (const JobSpec& job : run.spec.jobs) {
    FinishedJobs deps;
    for (const auto& dep : job.depends_on) deps[dep] = finished.at(dep);
    auto made = MakeJob(job, run.spec, deps);
    JobResults r;
    for (std::int64_t e = 0; e < job.episodes; ++e) r.episodes.push_back(made->RunEpisode(e));
    made->CollectResults(r);
    run.results.push_back(std::move(r));
    finished[job.id] = &run.results.back();
  }
  run.results_path = (dir / "results.h5").string();
  WriteResultsFile(run.results_path, run.spec, run.results,
                   std::vector<JobTiming>(run.results.size()),
                   RunTiming{"2026-01-01T00:00:00Z", 1.0, 1});
  return run;
}

TEST(Replay, StoredEpisodeIsTheRowAndNamesWhatIsMissing) {
  const SmallRun run = MakeSmallRun("rows");
  const io::H5File file(run.results_path, io::H5File::Mode::kReadOnly);
  const JobSpec& job = run.spec.jobs.front();
  const tasks::EpisodeRecord row = StoredEpisode(file, job.id, 1);
  EXPECT_EQ(row.episode, 1);
  EXPECT_EQ(row.decisions, run.results.front().episodes[1].decisions);
  EXPECT_EQ(row.return_value, run.results.front().episodes[1].return_value);
  try {
    StoredEpisode(file, "dribble-nobody-s00", 0);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no job 'dribble-nobody-s00'"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find(job.id), std::string::npos) << e.what();
  }
  try {
    StoredEpisode(file, job.id, job.episodes);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("episodes 0.." + std::to_string(job.episodes - 1)),
              std::string::npos)
        << e.what();
  }
}

TEST(Replay, LearnerFromStoredExpertPlaysAsFromTheExpertInMemory) {
  const SmallRun run = MakeSmallRun("deps");
  const io::H5File file(run.results_path, io::H5File::Mode::kReadOnly);
  int learners = 0;
  for (std::size_t i = 0; i < run.spec.jobs.size(); ++i) {
    const JobSpec& job = run.spec.jobs[i];
    if (job.depends_on.empty()) continue;
    ++learners;
    JobResults stored_dep = StoredJobResults(file, job.depends_on.front());
    FinishedJobs deps{{job.depends_on.front(), &stored_dep}};
    auto replayed = MakeJob(job, run.spec, deps);
    for (std::int64_t e = 0; e < job.episodes; ++e) {
      const tasks::EpisodeRecord row = replayed->RunEpisode(e);
      EXPECT_EQ(RowDifference(run.results[i].episodes[static_cast<std::size_t>(e)], row), "")
          << job.id << " episode " << e;
    }
  }
  EXPECT_GT(learners, 0);
}

TEST(Replay, RowDifferenceShowsBothRows) {
  tasks::EpisodeRecord a;
  a.decisions = 12;
  a.return_value = 1.0;
  a.goals = 1;
  a.final_reward = 1.0;
  tasks::EpisodeRecord b = a;
  EXPECT_EQ(RowDifference(a, b), "");
  a.final_reward = b.final_reward = std::nan("");
  EXPECT_EQ(RowDifference(a, b), "");
  b.return_value = std::nextafter(1.0, 2.0);
  const std::string text = RowDifference(a, b);
  EXPECT_NE(text.find("stored (results.h5): decisions 12"), std::string::npos) << text;
  EXPECT_NE(text.find("return 1.0000000000000002 *"), std::string::npos) << text;
  EXPECT_EQ(text.find("goals 1 *"), std::string::npos) << text;
}

TEST(Replay, RecordSpecParsesPatternsAndEpisodes) {
  const RecordSpec spec = ParseRecordSpec("dribble-fsm-*:0,5,10-12,last");
  EXPECT_TRUE(spec.MatchesJob("dribble-fsm-s03"));
  EXPECT_FALSE(spec.MatchesJob("dribble-rl-s03"));
  for (std::int64_t e : {0, 5, 10, 11, 12, 99}) EXPECT_TRUE(spec.Records(e, 100)) << e;
  for (std::int64_t e : {1, 4, 9, 13, 98}) EXPECT_FALSE(spec.Records(e, 100)) << e;
  EXPECT_TRUE(ParseRecordSpec("*:all").Records(7, 8));
  for (const char* bad : {"dribble", "dribble:", ":3", "x:3-1", "x:a", "x:-2", "x:1,,"}) {
    EXPECT_THROW(ParseRecordSpec(bad), InputError) << bad;
  }
  EXPECT_EQ(ReplayPath("runs/a", "head-rl-s00", 4, "html"), "runs/a/replays/head-rl-s00-e4.html");
}

TEST(Replay, RunFolderNeedsConfigAndResults) {
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("replay_test_folder_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  EXPECT_THROW(OpenFinishedRun(dir.string()), InputError);
  fs::create_directories(dir);
  EXPECT_THROW(OpenFinishedRun(dir.string()), InputError);
  std::ofstream(dir / "config.ini") << "[run]\n";
  try {
    OpenFinishedRun(dir.string());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no results.h5"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace headstart::farm
