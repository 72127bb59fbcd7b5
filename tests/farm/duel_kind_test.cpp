// The duel farm kind: experts first and learners depending on their seed's expert, and a job saved
// after an episode, restored and continued equal to an uninterrupted run (both learners' tables).

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "farm/experiment.hpp"
#include "farm/jobs.hpp"
#include "farm/summary.hpp"
#include "io/config.hpp"
#include "process_dir.hpp"

namespace headstart::farm {
namespace {

namespace fs = std::filesystem;

ExperimentSpec Build(const std::string& text, const std::vector<std::string>& sets = {}) {
  const fs::path path = ProcessDir() / "duel_kind.ini";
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
  const JobSpec* selfplay = spec.FindJob("duel-selfplay-episodes=4-s01");
  ASSERT_NE(selfplay, nullptr);
  EXPECT_EQ(selfplay->depends_on, (std::vector<std::string>{"duel-rl-s01"}));
  EXPECT_EQ(selfplay->episodes, 4 + 1);
  EXPECT_EQ(selfplay->robot, "robosapien,robosapien");
}

// The duel's robots decide at dribble.decision_hz: a rate above physics.hz is refused naming both.
TEST(DuelRates, ARateAbovePhysicsIsRefusedNamingBothOrigins) {
  try {
    Build(kBase + "[physics]\nhz = 30\n", {"dribble.decision_hz=60"});
    FAIL() << "60 Hz decisions at 30 Hz physics were accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    const std::string path = (ProcessDir() / "duel_kind.ini").string();
    EXPECT_EQ(
        m.rfind("--set: dribble.decision_hz = 60 (--set) exceeds physics.hz = 30 (" + path + ":11)",
                0),
        0u)
        << m;
  }
  EXPECT_NO_THROW(Build(kBase + "[physics]\nhz = 30\n", {"dribble.decision_hz=30"}));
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

TEST(DuelJob, CrossTablePlaysEveryExpertOnTheTestStartsAndIsSummarised) {
  const ExperimentSpec spec =
      Build(kBase + "agents = fsm, rl, scratch\ncross_episodes = 2\n", {"run.seeds=1"});
  ASSERT_EQ(spec.jobs.size(), 3u);
  const JobSpec& learner = spec.jobs[2];
  EXPECT_EQ(learner.depends_on, (std::vector<std::string>{"duel-fsm-s00", "duel-rl-s00"}));
  EXPECT_EQ(learner.episodes, 3 + 1 + 2 * 2);  // training, test, 2 per expert
  std::vector<JobResults> results(spec.jobs.size());
  FinishedJobs finished;
  for (std::size_t i = 0; i < spec.jobs.size(); ++i) {
    auto job = MakeJob(spec.jobs[i], spec, finished);
    for (std::int64_t e = 0; e < spec.jobs[i].episodes; ++e)
      results[i].episodes.push_back(job->RunEpisode(e));
    job->CollectResults(results[i]);
    finished[spec.jobs[i].id] = &results[i];
  }
  const std::vector<tasks::EpisodeRecord>& episodes = results[2].episodes;
  ASSERT_EQ(episodes.size(), 8u);
  std::vector<std::string> phases;
  for (std::size_t e = 0; e < episodes.size(); ++e) {
    EXPECT_EQ(episodes[e].episode, static_cast<std::int64_t>(e));
    phases.push_back(episodes[e].phase);
  }
  EXPECT_EQ(phases, (std::vector<std::string>{"train", "train", "train", "test", "cross_fsm",
                                              "cross_fsm", "cross_rl", "cross_rl"}));
  // Against the FSM (the learners' fixed expert) on test start 0: the test episode again.
  EXPECT_EQ(episodes[4].decisions, episodes[3].decisions);
  EXPECT_EQ(episodes[4].return_value, episodes[3].return_value);
  EXPECT_EQ(episodes[4].measurements, episodes[3].measurements);

  // Without duel.cross_episodes nothing changes: one dependency, the same episodes.
  const ExperimentSpec plain = Build(kBase + "agents = fsm, rl, scratch\n", {"run.seeds=1"});
  EXPECT_EQ(plain.jobs[2].depends_on, (std::vector<std::string>{"duel-fsm-s00"}));
  EXPECT_EQ(plain.jobs[2].episodes, 3 + 1);
  auto again = MakeJob(plain.jobs[2], plain, finished);
  for (std::int64_t e = 0; e < plain.jobs[2].episodes; ++e) {
    const tasks::EpisodeRecord r = again->RunEpisode(e);
    EXPECT_EQ(r.measurements, episodes[static_cast<std::size_t>(e)].measurements) << e;
  }

  const std::vector<SummaryTable> tables = BuildSummaries(spec, results);
  const SummaryTable* cross = nullptr;
  for (const auto& t : tables)
    if (t.name == "duel_cross") cross = &t;
  ASSERT_NE(cross, nullptr);
  ASSERT_EQ(cross->table.rows(), 2u);
  EXPECT_EQ(std::get<std::vector<std::string>>(cross->table.Find("opponent")->values),
            (std::vector<std::string>{"fsm", "rl"}));
  const auto& win = std::get<std::vector<double>>(cross->table.Find("win_rate_mean")->values);
  const auto won = [](const tasks::EpisodeRecord& r) {
    for (const auto& [name, value] : r.measurements)
      if (name == "win_count") return value > 0 ? 1.0 : 0.0;
    ADD_FAILURE() << "no win_count";
    return 0.0;
  };
  EXPECT_DOUBLE_EQ(win[0], 0.5 * (won(episodes[4]) + won(episodes[5])));
  EXPECT_DOUBLE_EQ(win[1], 0.5 * (won(episodes[6]) + won(episodes[7])));

  // duel_episodes averages the train and test episodes only: the cross-table's are against other
  // opponents (one seed, so the mean over seeds is the job's mean).
  const SummaryTable* per_episode = nullptr;
  for (const auto& t : tables)
    if (t.name == "duel_episodes") per_episode = &t;
  ASSERT_NE(per_episode, nullptr);
  EXPECT_NE(per_episode->title.find("not the cross-table's"), std::string::npos);
  const auto& groups = std::get<std::vector<std::string>>(per_episode->table.Find("group")->values);
  const auto row = std::find(groups.begin(), groups.end(), "scratch") - groups.begin();
  ASSERT_LT(static_cast<std::size_t>(row), groups.size());
  const auto& decisions =
      std::get<std::vector<double>>(per_episode->table.Find("decisions_mean")->values);
  double own = 0.0;
  for (std::size_t e = 0; e < 4; ++e) own += static_cast<double>(episodes[e].decisions);
  EXPECT_DOUBLE_EQ(decisions[static_cast<std::size_t>(row)], own / 4.0);
}

}  // namespace
}  // namespace headstart::farm
