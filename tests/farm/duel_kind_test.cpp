// The duel farm kind: experts first and learners depending on their seed's expert, and a job saved
// after an episode, restored and continued equal to an uninterrupted run (both learners' tables).

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "farm/experiment.hpp"
#include "farm/jobs.hpp"
#include "io/config.hpp"

namespace headstart::farm {
namespace {

namespace fs = std::filesystem;

ExperimentSpec Build(const std::string& text, const std::vector<std::string>& sets = {}) {
  const fs::path path = fs::path(::testing::TempDir()) / "duel_kind.ini";
  std::ofstream(path) << text;
  auto config =
      std::make_shared<const io::Config>(io::LoadConfig(ExperimentSchema(), {path.string()}, sets));
  return BuildExperiment(config);
}

const std::string kBase =
    "[run]\nseeds = 2\n[duel]\nenabled = true\nepisode_seconds = 6\nexpert_episodes = 2\n"
    "eval_episodes = 1\nepisodes = 3\nblock = 2\n";

TEST(DuelExpand, ExpertsFirstLearnersDependOnTheirSeedsExpert) {
  const ExperimentSpec spec = Build(kBase + "expert = rl\n[sweep]\nduel.episodes = 3, 4\n");
  // fsm and rl once per seed (they do not read duel.episodes), four learners x 2 sweep points.
  ASSERT_EQ(spec.jobs.size(), 2u * (2u + 4u * 2u));
  EXPECT_EQ(spec.jobs[0].id, "duel-fsm-s00");
  EXPECT_EQ(spec.jobs[3].id, "duel-rl-s01");
  const JobSpec* selfplay = spec.FindJob("duel-selfplay-episodes4-s01");
  ASSERT_NE(selfplay, nullptr);
  EXPECT_EQ(selfplay->depends_on, (std::vector<std::string>{"duel-rl-s01"}));
  EXPECT_EQ(selfplay->episodes, 4 + 1);
  EXPECT_EQ(selfplay->robot, "robosapien,robosapien");
}

TEST(DuelJob, SaveLoadThenNextEpisodeEqualsAnUninterruptedRun) {
  const ExperimentSpec spec = Build(
      kBase + "agents = fsm, imitative_vs_scratch\nopponent_robot = humanoid\n", {"run.seeds=1"});
  ASSERT_EQ(spec.jobs.size(), 2u);
  auto expert = MakeJob(spec.jobs[0], spec, {});
  JobResults expert_results;
  for (std::int64_t e = 0; e < spec.jobs[0].episodes; ++e)
    expert_results.episodes.push_back(expert->RunEpisode(e));
  expert->CollectResults(expert_results);
  const FinishedJobs finished = {{spec.jobs[0].id, &expert_results}};

  const JobSpec& job = spec.jobs[1];
  auto whole = MakeJob(job, spec, finished);
  std::vector<tasks::EpisodeRecord> uninterrupted;
  for (std::int64_t e = 0; e < job.episodes; ++e) uninterrupted.push_back(whole->RunEpisode(e));
  auto first = MakeJob(job, spec, finished);
  first->RunEpisode(0);
  JobState state;
  first->SaveState(state);
  auto resumed = MakeJob(job, spec, finished);
  resumed->LoadState(state);
  for (std::int64_t e = 1; e < job.episodes; ++e) {
    const tasks::EpisodeRecord r = resumed->RunEpisode(e);
    EXPECT_EQ(r.decisions, uninterrupted[e].decisions) << e;
    EXPECT_EQ(r.return_value, uninterrupted[e].return_value) << e;
    EXPECT_EQ(r.measurements, uninterrupted[e].measurements) << e;
  }
  JobState a, b;
  whole->SaveState(a);
  resumed->SaveState(b);
  ASSERT_EQ(a.matrices.size(), b.matrices.size());
  for (std::size_t i = 0; i < a.matrices.size(); ++i)
    EXPECT_EQ(a.matrices[i].second, b.matrices[i].second);
  EXPECT_THROW(resumed->LoadState(JobState{}), InputError);
}

}  // namespace
}  // namespace headstart::farm
