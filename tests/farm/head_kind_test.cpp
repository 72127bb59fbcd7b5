// The head task kind: job expansion, paired kidnapped positions, resumable job state, summaries.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "farm/jobs.hpp"
#include "farm/summary.hpp"
#include "farm/task_kinds.hpp"

namespace headstart::farm {
namespace {

// A reduced protocol: small basis, few and short episodes.
constexpr const char* kReduced =
    "[run]\nseeds = 2\n[head]\nenabled = true\nagents = uniform, rl, combined\norder = 5\n"
    "soccer_episodes = 1\nsoccer_decisions = 4\nfixed_episodes = 2\nfixed_decisions = 3\n"
    "test_positions = 3\ntest_decisions = 4\n";

ExperimentSpec Build(const std::string& text, const std::vector<std::string>& sets = {}) {
  // ctest runs each test in its own process, in parallel: one file per process.
  const auto path = std::filesystem::temp_directory_path() /
                    ("headstart_head_kind_test_" + std::to_string(getpid()) + ".ini");
  std::ofstream(path) << text;
  std::vector<std::string> all = sets;
  all.push_back(std::string("run.assets=") + HEADSTART_SOURCE_DIR + "/assets");
  struct Remove {  // however the load ends
    const std::filesystem::path& path;
    ~Remove() {
      std::error_code ignored;
      std::filesystem::remove(path, ignored);
    }
  } remove{path};
  return BuildExperiment(
      std::make_shared<const io::Config>(io::LoadConfig(ExperimentSchema(), {path.string()}, all)));
}

double Measurement(const tasks::EpisodeRecord& r, const std::string& name) {
  for (const auto& [n, v] : r.measurements)
    if (n == name) return v;
  ADD_FAILURE() << "no measurement " << name;
  return std::nan("");
}

void ExpectSameRecord(const tasks::EpisodeRecord& a, const tasks::EpisodeRecord& b) {
  EXPECT_EQ(a.decisions, b.decisions);
  EXPECT_EQ(a.return_value, b.return_value);
  EXPECT_EQ(a.final_reward, b.final_reward);
  EXPECT_EQ(a.sim_seconds, b.sim_seconds);
  ASSERT_EQ(a.measurements.size(), b.measurements.size());
  for (std::size_t i = 0; i < a.measurements.size(); ++i) {
    EXPECT_EQ(a.measurements[i].first, b.measurements[i].first);
    // NaN (no novelty model) compares unequal to itself.
    if (!std::isnan(a.measurements[i].second) || !std::isnan(b.measurements[i].second)) {
      EXPECT_EQ(a.measurements[i].second, b.measurements[i].second) << a.measurements[i].first;
    }
  }
}

TEST(HeadKind, ExpandsAgentsTimesSeeds) {
  const ExperimentSpec spec = Build(kReduced);
  ASSERT_EQ(spec.jobs.size(), 6u);
  EXPECT_EQ(spec.jobs[0].id, "head-uniform-s00");
  EXPECT_EQ(spec.jobs[0].episodes, 1 + 2 + 3);
  EXPECT_EQ(spec.jobs[0].robot, "humanoid");
}

TEST(HeadKind, BadAgentAndBadWundtNameTheKey) {
  try {
    Build(kReduced, {"head.agents=uniform,greedy"});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("head.agents"), std::string::npos) << e.what();
  }
  // Refused when the config is read (or, at the latest, when the job is made).
  try {
    const ExperimentSpec spec = Build(kReduced, {"head.wundt_n1=300"});
    MakeJob(spec.jobs[4], spec, {});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("head.wundt_n2"), std::string::npos) << e.what();
  }
}

TEST(HeadKind, KidnappedTestGivesEveryAgentOfASeedTheSamePositions) {
  const ExperimentSpec spec = Build(kReduced);
  const std::int64_t first_test = 3;
  std::map<std::string, std::vector<tasks::EpisodeRecord>> tests;
  for (const JobSpec& job : spec.jobs) {
    auto run = MakeJob(job, spec, {});
    for (std::int64_t e = 0; e < job.episodes; ++e) {
      tasks::EpisodeRecord r = run->RunEpisode(e);
      if (e >= first_test) {
        EXPECT_EQ(r.phase, "test");
        tests[job.id].push_back(r);
      }
    }
  }
  for (const char* name :
       {"start_x_m", "start_y_m", "start_phi_rad", "ball_start_x_m", "ball_start_y_m"}) {
    for (std::size_t p = 0; p < 3; ++p) {
      const double u = Measurement(tests["head-uniform-s00"][p], name);
      EXPECT_EQ(Measurement(tests["head-rl-s00"][p], name), u) << name;
      EXPECT_EQ(Measurement(tests["head-combined-s00"][p], name), u) << name;
      EXPECT_EQ(Measurement(tests["head-rl-s01"][p], name),
                Measurement(tests["head-uniform-s01"][p], name));
    }
  }
  EXPECT_NE(Measurement(tests["head-uniform-s00"][0], "start_x_m"),
            Measurement(tests["head-uniform-s01"][0], "start_x_m"));
}

TEST(HeadKind, SaveLoadThenNextEpisodeEqualsTheUninterruptedRun) {
  const ExperimentSpec spec =
      Build(kReduced, {"head.wundt_calibrate=true", "head.calibration_decisions=6"});
  for (const std::size_t index : {std::size_t{2}, std::size_t{4}}) {  // rl and combined, seed 0
    const JobSpec& job = spec.jobs[index];
    auto whole = MakeJob(job, spec, {});
    auto first = MakeJob(job, spec, {});
    std::vector<tasks::EpisodeRecord> reference;
    for (std::int64_t e = 0; e < job.episodes; ++e) reference.push_back(whole->RunEpisode(e));
    // Interrupt after the training and one test position (mid-curve).
    const std::int64_t stop = 4;
    for (std::int64_t e = 0; e < stop; ++e) first->RunEpisode(e);
    JobState state;
    first->SaveState(state);
    auto resumed = MakeJob(job, spec, {});
    resumed->LoadState(state);
    for (std::int64_t e = stop; e < job.episodes; ++e)
      ExpectSameRecord(resumed->RunEpisode(e), reference[static_cast<std::size_t>(e)]);
    JobResults a, b;
    whole->CollectResults(a);
    resumed->CollectResults(b);
    ASSERT_EQ(a.matrices.size(), b.matrices.size());
    for (std::size_t m = 0; m < a.matrices.size(); ++m) {
      EXPECT_EQ(a.matrices[m].first, b.matrices[m].first);
      EXPECT_TRUE(a.matrices[m].second == b.matrices[m].second)
          << a.matrices[m].first << " of " << job.id;
    }
  }
  // A state that does not fit is refused.
  auto rl = MakeJob(spec.jobs[2], spec, {});
  EXPECT_THROW(rl->LoadState(JobState{}), InputError);
}

TEST(HeadKind, SummariesHoldTable2AndTheCurve) {
  const ExperimentSpec spec = Build(kReduced);
  std::vector<JobResults> results(spec.jobs.size());
  for (std::size_t i = 0; i < spec.jobs.size(); ++i) {
    auto run = MakeJob(spec.jobs[i], spec, {});
    for (std::int64_t e = 0; e < spec.jobs[i].episodes; ++e)
      results[i].episodes.push_back(run->RunEpisode(e));
    run->CollectResults(results[i]);
  }
  // Curves are complete, weights are there for learners only.
  const auto find = [](const JobResults& r, const std::string& name) -> const Eigen::MatrixXd* {
    for (const auto& [n, m] : r.matrices)
      if (n == name) return &m;
    return nullptr;
  };
  ASSERT_NE(find(results[0], "curves/reward"), nullptr);
  EXPECT_EQ(find(results[0], "curves/reward")->rows(), 3);
  EXPECT_EQ(find(results[0], "curves/reward")->cols(), 4);
  EXPECT_FALSE(find(results[0], "curves/reward")->array().isNaN().any());
  EXPECT_EQ(find(results[0], "fourier/weights"), nullptr);
  ASSERT_NE(find(results[2], "fourier/weights"), nullptr);
  EXPECT_EQ(find(results[2], "fourier/weights")->cols(), 10 * 5 + 1);
  EXPECT_EQ(find(results[2], "novelty/weights"), nullptr);
  EXPECT_NE(find(results[4], "novelty/weights"), nullptr);

  const std::vector<SummaryTable> tables = BuildSummaries(spec, results);
  const SummaryTable* table2 = nullptr;
  const SummaryTable* curve = nullptr;
  for (const auto& t : tables) {
    if (t.name == "head_table2") table2 = &t;
    if (t.name == "head_curve") curve = &t;
  }
  ASSERT_NE(table2, nullptr);
  ASSERT_NE(curve, nullptr);
  EXPECT_EQ(table2->table.rows(), 3u);
  EXPECT_EQ(curve->table.rows(), 3u * 4u);
  const auto& improvement = std::get<std::vector<double>>(
      table2->table.Find("improvement_over_uniform_pct_mean")->values);
  EXPECT_TRUE(std::isnan(improvement[0]));  // uniform against itself
  EXPECT_TRUE(std::isfinite(improvement[1]));
  const auto& paper =
      std::get<std::vector<std::string>>(table2->table.Find("paper_actions")->values);
  EXPECT_EQ(paper[1], "3");
  // The curve's means are the means over seeds of each job's mean over positions.
  const auto& means = std::get<std::vector<double>>(curve->table.Find("reward_mean")->values);
  const double expected = 0.5 * (find(results[0], "curves/reward")->col(0).mean() +
                                 find(results[1], "curves/reward")->col(0).mean());
  EXPECT_NEAR(means[0], expected, 1e-12);
  // R is in [0, 1], and so is its interval (a bootstrap one), around the mean.
  const auto& lo = std::get<std::vector<double>>(curve->table.Find("reward_mean_lo")->values);
  const auto& hi = std::get<std::vector<double>>(curve->table.Find("reward_mean_hi")->values);
  for (std::size_t row = 0; row < means.size(); ++row) {
    EXPECT_LE(0.0, lo[row]);
    EXPECT_LE(lo[row], means[row]);
    EXPECT_LE(means[row], hi[row]);
    EXPECT_LE(hi[row], 1.0);
  }

  // Both readings of Table 2's cases: R > 0.8 after any of actions 1-4, and after action 4.
  const auto& within =
      std::get<std::vector<double>>(table2->table.Find("cases_r08_within4_mean")->values);
  const auto& at4 = std::get<std::vector<double>>(table2->table.Find("cases_r08_at4_mean")->values);
  for (std::size_t row = 0; row < 3; ++row) {
    double expected_at4 = 0.0, expected_within = 0.0;
    for (const std::size_t job : {2 * row, 2 * row + 1}) {
      const Eigen::MatrixXd& c = *find(results[job], "curves/reward");
      expected_at4 += 0.5 * static_cast<double>((c.col(3).array() > 0.8).count());
      expected_within +=
          0.5 * static_cast<double>((c.leftCols(4).rowwise().maxCoeff().array() > 0.8).count());
    }
    EXPECT_DOUBLE_EQ(at4[row], expected_at4) << row;
    EXPECT_DOUBLE_EQ(within[row], expected_within) << row;
    EXPECT_LE(at4[row], within[row]);
  }

  // The novelty table: rows for the agent with a novelty model only (combined), per phase, each
  // the mean over seeds of the job's mean over the phase's episodes.
  const SummaryTable* novelty = nullptr;
  for (const auto& t : tables)
    if (t.name == "head_novelty") novelty = &t;
  ASSERT_NE(novelty, nullptr);
  ASSERT_EQ(novelty->table.rows(), 2u);
  const auto& phase = std::get<std::vector<std::string>>(novelty->table.Find("phase")->values);
  EXPECT_EQ(phase, (std::vector<std::string>{"train", "test"}));
  const auto& median =
      std::get<std::vector<double>>(novelty->table.Find("novelty_p50_mean")->values);
  double expected_test_median = 0.0;
  for (const std::size_t job : {4u, 5u}) {
    double sum = 0.0;
    int count = 0;
    for (const tasks::EpisodeRecord& e : results[job].episodes) {
      if (e.phase != "test") continue;
      sum += Measurement(e, "novelty_p50");
      ++count;
      EXPECT_LE(Measurement(e, "novelty_p05"), Measurement(e, "novelty_p50"));
      EXPECT_LE(Measurement(e, "novelty_p50"), Measurement(e, "novelty_p95"));
      const double below = Measurement(e, "novelty_below_n1_fraction");
      EXPECT_TRUE(below >= 0.0 && below <= 1.0);
    }
    ASSERT_GT(count, 0);
    expected_test_median += 0.5 * sum / count;
  }
  EXPECT_NEAR(median[1], expected_test_median, 1e-9);
}

TEST(HeadKind, FixedPositionStartsAreLostByDefaultOrLocalisedByKey) {
  // The first fixed-position episode (after the one soccer episode) of the same seed and world
  // noise: a robot told where it stands localises better over the episode than one carried there.
  const ExperimentSpec lost = Build(kReduced);
  const ExperimentSpec told = Build(kReduced, {"head.fixed_start=localised"});
  EXPECT_EQ(lost.jobs[0].config->GetString("head.fixed_start"), "lost");
  for (const std::size_t job : {0u, 1u}) {  // uniform, two seeds
    auto a = MakeJob(lost.jobs[job], lost, {});
    auto b = MakeJob(told.jobs[job], told, {});
    const tasks::EpisodeRecord soccer_a = a->RunEpisode(0), soccer_b = b->RunEpisode(0);
    ExpectSameRecord(soccer_a, soccer_b);  // soccer play does not read the key
    const tasks::EpisodeRecord fixed_a = a->RunEpisode(1), fixed_b = b->RunEpisode(1);
    EXPECT_LT(fixed_a.mean_reward, fixed_b.mean_reward) << job;
  }
}

}  // namespace
}  // namespace headstart::farm
