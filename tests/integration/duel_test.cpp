// An integration run of a tiny duel config: every pairing's jobs, the per-episode columns and the
// report tables in results.h5, the same file for one and two threads, a learner's table
// exportable like every Q-table, and an episode replayable.

#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include "cli.hpp"
#include "io/h5.hpp"

namespace headstart::testing {
namespace {

namespace fs = std::filesystem;

std::string TinyDuel() {
  return Config("duel.ini") +
         " --set run.seeds=2 --set duel.expert_episodes=3 --set duel.eval_episodes=2 --set "
         "duel.episodes=4"
         " --set duel.block=2 --set duel.episode_seconds=12 --set duel.cross_episodes=1 --quiet";
}

const std::vector<double>& Doubles(const io::Table& table, const std::string& column) {
  const io::Column* c = table.Find(column);
  EXPECT_NE(c, nullptr) << column;
  static const std::vector<double> none;
  return c ? std::get<std::vector<double>>(c->values) : none;
}

TEST(DuelIntegration, TinyRunWritesEpisodesTablesAndRepeatsOnAnyThreadCount) {
  const fs::path out = FreshDir("duel");
  const CommandResult one =
      RunHeadstart("run " + TinyDuel() + " --threads 1 --out " + (out / "t1").string());
  ASSERT_EQ(one.exit_code, 0) << one.output;
  const CommandResult two =
      RunHeadstart("run " + TinyDuel() + " --threads 2 --out " + (out / "t2").string());
  ASSERT_EQ(two.exit_code, 0) << two.output;

  io::H5File file((out / "t1/results.h5").string(), io::H5File::Mode::kReadOnly);
  const std::vector<std::string> jobs = file.Children("/jobs");
  EXPECT_EQ(jobs.size(), 2u * 6u);  // six pairings, two seeds
  for (const char* table :
       {"duel_episodes", "duel_experts", "duel_learners", "duel_cross", "duel_curve"}) {
    EXPECT_TRUE(file.Exists(std::string("/summary/") + table)) << table;
  }
  // A table with IQM columns says what they are in its title (the report prints the title).
  int with_iqm = 0;
  for (const std::string& table : file.Children("/summary")) {
    bool iqm = false;
    for (const io::Column& column : file.ReadTable("/summary/" + table).columns)
      iqm = iqm || column.name.find("_iqm") != std::string::npos;
    const auto title = std::get<std::string>(file.GetAttribute("/summary/" + table, "title"));
    if (iqm) {
      ++with_iqm;
      EXPECT_NE(title.find("IQM: interquartile mean"), std::string::npos) << table;
    }
  }
  EXPECT_GE(with_iqm, 3);  // experts, learners, cross
  double contacts = 0.0;
  for (const std::string& job : jobs) {
    const io::Table episodes = file.ReadTable("/jobs/" + job + "/episodes");
    const bool expert = job.find("duel-fsm") == 0 || job.find("duel-rl") == 0;
    EXPECT_EQ(episodes.rows(), expert ? 5u : 6u + 2u) << job;  // learners: 1 per expert
    const auto& win = Doubles(episodes, "win_count");
    const auto& loss = Doubles(episodes, "loss_count");
    const auto& draw = Doubles(episodes, "draw_count");
    const auto& goals = std::get<std::vector<std::int64_t>>(episodes.Find("goals")->values);
    const auto& seconds = Doubles(episodes, "sim_seconds");
    const auto& own = Doubles(episodes, "robosapien_possession_s");
    const auto& other = Doubles(episodes, "robosapien2_possession_s");
    const auto& touch = Doubles(episodes, "robot_contact_s");
    for (std::size_t r = 0; r < win.size(); ++r) {
      EXPECT_EQ(win[r] + loss[r] + draw[r], 1.0) << job << " row " << r;
      EXPECT_EQ(static_cast<double>(goals[r]), win[r]) << job;
      EXPECT_LE(own[r] + other[r], seconds[r] + 1e-9) << job;
      EXPECT_LE(touch[r], seconds[r] + 1e-9) << job;
      EXPECT_LE(seconds[r], 12.0 + 1e-9) << job;
    }
    for (const double c : Doubles(episodes, "robot_contact_count")) contacts += c;
    for (const char* column : {"ball_progress_a_m", "ball_progress_b_m", "diverged_count",
                               "robosapien_opponent_seen_fraction", "robosapien_expert_weight_mean",
                               "robosapien2_expert_weight_mean"}) {
      EXPECT_NE(episodes.Find(column), nullptr) << job << " " << column;
    }
    // Greedy tests after training, against the fixed expert; then learners meet each expert.
    const auto& phase = std::get<std::vector<std::string>>(episodes.Find("phase")->values);
    if (expert) {
      EXPECT_EQ(phase.back(), "test") << job;
    } else {
      EXPECT_EQ(std::vector<std::string>(phase.end() - 4, phase.end()),
                (std::vector<std::string>{"test", "test", "cross_fsm", "cross_rl"}))
          << job;
    }
  }
  EXPECT_GT(contacts, 0.0);  // robots racing for one ball meet

  // Imitative learners lean on the expert: their expert weight is above zero while learning.
  const io::Table imitative = file.ReadTable("/jobs/duel-imitative-s00/episodes");
  EXPECT_GT(Doubles(imitative, "robosapien_expert_weight_mean").front(), 0.0);
  EXPECT_EQ(std::get<std::string>(file.GetAttribute("/jobs/duel-imitative-s00", "expert")),
            "duel-fsm-s00");

  const io::Table learners = file.ReadTable("/summary/duel_learners");
  EXPECT_EQ(learners.rows(), 4u);
  for (const char* figure :
       {"test_win_rate", "test_draw_rate", "test_loss_rate", "final_train_win_rate"}) {
    const auto& lo = Doubles(learners, std::string(figure) + "_mean_lo");
    const auto& hi = Doubles(learners, std::string(figure) + "_mean_hi");
    for (std::size_t r = 0; r < lo.size(); ++r) {
      EXPECT_GE(lo[r], 0.0) << figure;
      EXPECT_LE(hi[r], 1.0) << figure;
    }
  }
  EXPECT_NE(learners.Find("episodes_to_50pct_win_mean"), nullptr);
  // The expert's win rate reaches the learners' table from the expert job (read back).
  for (const double rate : Doubles(learners, "expert_win_rate_mean")) {
    EXPECT_GE(rate, 0.0);
    EXPECT_LE(rate, 1.0);
  }
  EXPECT_NE(learners.Find("reached_50pct_win_mean_lo"), nullptr);
  EXPECT_EQ(file.ReadTable("/summary/duel_curve").rows(), 6u * 2u);  // every group x 2 blocks
  EXPECT_EQ(file.ReadTable("/summary/duel_experts").rows(), 2u);

  // Thread count changes nothing: h5diff of everything but the wall-clock groups.
  std::string excludes = " --exclude-path /timing";
  for (const auto& job : jobs) excludes += " --exclude-path /jobs/" + job + "/timing";
  const CommandResult diff =
      RunCommand("h5diff -r" + excludes + " " + (out / "t1/results.h5").string() + " " +
                 (out / "t2/results.h5").string());
  EXPECT_EQ(diff.exit_code, 0) << diff.output;

  // A duel Q-table exports like every tabular job's.
  const fs::path policy = out / "duel.policy";
  const CommandResult exported = RunHeadstart("export " + (out / "t1/results.h5").string() +
                                              " --job duel-selfplay-s01 --out " + policy.string());
  ASSERT_EQ(exported.exit_code, 0) << exported.output;
  const CommandResult inspect = RunHeadstart("inspect " + policy.string());
  EXPECT_EQ(inspect.exit_code, 0) << inspect.output;
  EXPECT_NE(inspect.output.find("opponent_distance"), std::string::npos) << inspect.output;

  // Replayable: the re-simulated rows equal the stored ones, and the page holds both robots.
  const fs::path page = out / "duel.html";
  const CommandResult replay =
      RunHeadstart("replay " + (out / "t1").string() +
                   " --job duel-imitative-s00 --episode 1 --out " + page.string());
  ASSERT_EQ(replay.exit_code, 0) << replay.output;
  EXPECT_GT(fs::file_size(page), 10000u);
}

TEST(DuelIntegration, ADribbleRlExpertFromAFileIsTheFixedOpponentAndTheImitatedOne) {
  const fs::path out = FreshDir("duel_file_expert");
  // The dribble task's RL expert, trained in the duel config's own dribble settings.
  const CommandResult dribble = RunHeadstart(
      "run " + Config("duel.ini") +
      " --set run.seeds=1 --set duel.enabled=false --set dribble.enabled=true"
      " --set dribble.agents=rl --set dribble.expert_episodes=3 --set dribble.eval_episodes=1"
      " --set dribble.episode_seconds=6 --quiet --out " +
      (out / "dribble").string());
  ASSERT_EQ(dribble.exit_code, 0) << dribble.output;
  const std::string expert =
      " --set duel.expert=file --set duel.expert_file=" + (out / "dribble/results.h5").string() +
      " --set duel.expert_job=dribble-rl-s00";
  const CommandResult duel = RunHeadstart(
      "run " + TinyDuel() + " --set run.seeds=1 --set duel.agents=fsm,scratch,imitative" + expert +
      " --out " + (out / "duel").string());
  ASSERT_EQ(duel.exit_code, 0) << duel.output;
  io::H5File file((out / "duel/results.h5").string(), io::H5File::Mode::kReadOnly);
  EXPECT_EQ(std::get<std::string>(file.GetAttribute("/jobs/duel-imitative-s00", "expert")),
            (out / "dribble/results.h5").string() + ":dribble-rl-s00");
  const io::Table learners = file.ReadTable("/summary/duel_learners");
  for (const std::string& opponent :
       std::get<std::vector<std::string>>(learners.Find("opponent")->values)) {
    EXPECT_EQ(opponent, "file");
  }
  // The imitative learner mixes with the spread dribble table: its expert weight is not zero.
  const io::Table imitative = file.ReadTable("/jobs/duel-imitative-s00/episodes");
  EXPECT_GT(Doubles(imitative, "robosapien_expert_weight_mean").front(), 0.0);
  // The cross-table plays the file's expert and the run's FSM expert job.
  const io::Table cross = file.ReadTable("/summary/duel_cross");
  const auto& opponents = std::get<std::vector<std::string>>(cross.Find("opponent")->values);
  EXPECT_EQ(std::set<std::string>(opponents.begin(), opponents.end()),
            (std::set<std::string>{"file", "fsm"}));
  // A dribble table of another encoding is refused before anything runs, naming the key.
  const CommandResult bad =
      RunHeadstart("run " + TinyDuel() + " --set run.seeds=1 --set duel.agents=scratch" + expert +
                   " --set dribble.ball_distance_edges=0,0.5,20 --out " + (out / "bad").string());
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("duel.expert_job"), std::string::npos) << bad.output;
  EXPECT_NE(bad.output.find("neither this duel's nor its dribble part's"), std::string::npos)
      << bad.output;
  EXPECT_FALSE(fs::exists(out / "bad/results.h5"));
}

TEST(DuelIntegration, AMissingExpertNamesTheKey) {
  const fs::path out = FreshDir("duel_bad");
  const CommandResult bad =
      RunHeadstart("run " + TinyDuel() + " --set duel.agents=scratch --out " + out.string());
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("duel.expert"), std::string::npos) << bad.output;
}

}  // namespace
}  // namespace headstart::testing
