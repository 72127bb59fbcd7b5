// An integration run of a reduced dribble config produces every report table.

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "cli.hpp"
#include "io/h5.hpp"

namespace headstart::testing {
namespace {

namespace fs = std::filesystem;

// A summary table's row index of each group.
std::map<std::string, std::size_t> RowOfGroup(const std::vector<std::string>& groups) {
  std::map<std::string, std::size_t> row_of;
  for (std::size_t r = 0; r < groups.size(); ++r) row_of[groups[r]] = r;
  return row_of;
}

TEST(DribbleIntegration, ReducedConfigWritesEveryTable) {
  const fs::path out = FreshDir("dribble");
  const CommandResult run = RunHeadstart(
      "run " + Config("dribble_imitation.ini") +
      " --set run.seeds=2 --set dribble.expert_episodes=6 --set dribble.eval_episodes=4"
      " --set dribble.episodes=6 --set dribble.block=3 --set dribble.episode_seconds=8 --out " +
      out.string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("dribble: learners"), std::string::npos) << run.output;
  io::H5File file((out / "results.h5").string(), io::H5File::Mode::kReadOnly);
  for (const char* table :
       {"dribble_episodes", "dribble_experts", "dribble_learners", "dribble_curve"}) {
    ASSERT_TRUE(file.Exists(std::string("/summary/") + table)) << table;
  }
  const io::Table learners = file.ReadTable("/summary/dribble_learners");
  // scratch (one job, a row per expert it is compared with) and qinit per expert, imitative per
  // expert and beta.
  EXPECT_EQ(learners.rows(), 2u * 2u + 2u * 3u);
  for (const char* column :
       {"episodes_to_80pct_expert_mean", "episodes_to_80pct_expert_ci95", "final_goal_rate_mean_lo",
        "expert_goal_rate_mean", "surpassed_expert_mean", "auc_mean", "final_goal_rate_iqm_hi"}) {
    EXPECT_NE(learners.Find(column), nullptr) << column;
  }
  // Shares and rates keep their intervals inside [0, 1] (Wilson, bootstrap).
  for (const char* figure : {"reached_80pct", "surpassed_expert", "final_goal_rate", "auc"}) {
    const auto& lo =
        std::get<std::vector<double>>(learners.Find(std::string(figure) + "_mean_lo")->values);
    const auto& hi =
        std::get<std::vector<double>>(learners.Find(std::string(figure) + "_mean_hi")->values);
    for (std::size_t r = 0; r < lo.size(); ++r) {
      EXPECT_GE(lo[r], 0.0) << figure;
      EXPECT_LE(hi[r], 1.0) << figure;
      EXPECT_LE(lo[r], hi[r]) << figure;
    }
  }
  // Every expert is measured three ways on the same learners' starts: its own behaviour, the
  // greedy policy of the Qhat it hands over (the RL expert's behaviour is that policy), uniform
  // play; the learners' table compares against the first two.
  for (const char* column : {"episodes_to_80pct_qhat_mean", "qhat_goal_rate_mean",
                             "surpassed_qhat_mean", "surpassed_qhat_mean_lo"}) {
    EXPECT_NE(learners.Find(column), nullptr) << column;
  }
  const io::Table experts = file.ReadTable("/summary/dribble_experts");
  ASSERT_NE(experts.Find("random_goal_rate_mean"), nullptr);
  const auto& expert_group = std::get<std::vector<std::string>>(experts.Find("group")->values);
  const auto& behaviour = std::get<std::vector<double>>(experts.Find("goal_rate_mean")->values);
  const auto& qhat = std::get<std::vector<double>>(experts.Find("qhat_goal_rate_mean")->values);
  const auto& random = std::get<std::vector<double>>(experts.Find("random_goal_rate_mean")->values);
  for (std::size_t r = 0; r < expert_group.size(); ++r) {
    const std::string agent = expert_group[r];
    double qhat_goals = 0.0, random_goals = 0.0;
    for (const char* seed : {"s00", "s01"}) {
      const io::Table episodes =
          file.ReadTable("/jobs/dribble-" + agent + "-" + seed + "/episodes");
      const auto& phase = std::get<std::vector<std::string>>(episodes.Find("phase")->values);
      const auto& goals = std::get<std::vector<std::int64_t>>(episodes.Find("goals")->values);
      std::map<std::string, int> count;
      for (std::size_t i = 0; i < phase.size(); ++i) {
        ++count[phase[i]];
        if (phase[i] == "test_qhat") qhat_goals += static_cast<double>(goals[i] > 0);
        if (phase[i] == "test_random") random_goals += static_cast<double>(goals[i] > 0);
      }
      EXPECT_EQ(count["train"], 6) << agent;
      EXPECT_EQ(count["test"], 4) << agent;
      EXPECT_EQ(count["test_random"], 4) << agent;
      EXPECT_EQ(count["test_qhat"], agent == "fsm" ? 4 : 0) << agent;
    }
    EXPECT_DOUBLE_EQ(random[r], random_goals / 8.0) << agent;
    if (agent == "fsm") {
      EXPECT_DOUBLE_EQ(qhat[r], qhat_goals / 8.0);
    } else {
      EXPECT_DOUBLE_EQ(qhat[r], behaviour[r]) << agent;
    }
  }
  // Ordered by expert, then learner (config order), then beta.
  const auto& groups = std::get<std::vector<std::string>>(learners.Find("group")->values);
  const std::vector<std::string> expected_head = {"scratch dribble.expert=fsm",
                                                  "qinit dribble.expert=fsm",
                                                  "imitative dribble.beta=0.25 dribble.expert=fsm"};
  for (std::size_t r = 0; r < expected_head.size(); ++r)
    EXPECT_EQ(groups[r], expected_head[r]) << r;
  // One scratch run per seed, a row per expert: the same learner figures, each expert's rate.
  const auto& final_rate =
      std::get<std::vector<double>>(learners.Find("final_goal_rate_mean")->values);
  const auto& learner_expert_rate =
      std::get<std::vector<double>>(learners.Find("expert_goal_rate_mean")->values);
  std::map<std::string, std::size_t> row_of = RowOfGroup(groups);
  ASSERT_TRUE(row_of.count("scratch dribble.expert=rl"));
  EXPECT_DOUBLE_EQ(final_rate[row_of["scratch dribble.expert=fsm"]],
                   final_rate[row_of["scratch dribble.expert=rl"]]);
  for (std::size_t r = 0; r < expert_group.size(); ++r) {
    EXPECT_DOUBLE_EQ(learner_expert_rate[row_of["scratch dribble.expert=" + expert_group[r]]],
                     behaviour[r])
        << expert_group[r];
    EXPECT_DOUBLE_EQ(learner_expert_rate[row_of["qinit dribble.expert=" + expert_group[r]]],
                     behaviour[r])
        << expert_group[r];
  }
  EXPECT_TRUE(file.Exists("/jobs/dribble-scratch-s00/episodes"));
  const io::Table curve = file.ReadTable("/summary/dribble_curve");
  EXPECT_EQ(curve.rows(), (2u + 9u) * 2u);  // every group (one scratch) x 2 blocks
  // The learning curves as PNG and PDF, from the stored summary.
  const CommandResult plot = RunCommand("/usr/bin/python3 " + std::string(HEADSTART_SOURCE_DIR) +
                                        "/tools/plot_dribble.py " + out.string());
  EXPECT_EQ(plot.exit_code, 0) << plot.output;
  EXPECT_GT(fs::file_size(out / "dribble_curves.png"), 10000u);
  EXPECT_GT(fs::file_size(out / "dribble_curves.pdf"), 5000u);
  // The expert's table and counts, with the encoding and actions a robot needs.
  ASSERT_TRUE(file.Exists("/jobs/dribble-fsm-s00/q/q"));
  const Eigen::MatrixXd q = file.ReadMatrix("/jobs/dribble-fsm-s00/q/q");
  EXPECT_EQ(q.cols(), 5);
  EXPECT_EQ(file.ReadInts("/jobs/dribble-fsm-s00/q/visits").size(),
            static_cast<std::size_t>(q.rows()));
  EXPECT_EQ(std::get<std::string>(file.GetAttribute("/jobs/dribble-fsm-s00/q", "actions")),
            "walk_slow,walk_fast,turn_left,turn_right,stop");

  // A learner of a later run takes that expert from the file by path and job id.
  const fs::path again = FreshDir("dribble_file_expert");
  const std::string ini =
      WriteFile(again / "file.ini",
                "[dribble]\nenabled = true\nagents = imitative\nexpert = file\nstarts = easy\n"
                "episodes = 3\nepisode_seconds = 5\n");
  const std::string expert_file = " --set dribble.expert_file=" + (out / "results.h5").string();
  const CommandResult from_file = RunHeadstart(
      "run " + ini + expert_file + " --set dribble.expert_job=dribble-fsm-s00 --quiet --out " +
      (again / "run").string());
  ASSERT_EQ(from_file.exit_code, 0) << from_file.output;
  const CommandResult bad =
      RunHeadstart("run " + ini + expert_file + " --set dribble.expert_job=nope --quiet --out " +
                   (again / "bad").string());
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("dribble.expert_job"), std::string::npos) << bad.output;
}

// Scratch is compared with each expert the other learners of its point read: under a sweep of
// dribble.expert_robot, with the other robot's expert too, labelled as those learners are.
TEST(DribbleIntegration, ScratchIsComparedWithEveryExpertItsPointsLearnersRead) {
  const fs::path out = FreshDir("dribble_transfer");
  const CommandResult run = RunHeadstart(
      "run " + Config("transfer.ini") +
      " --set run.seeds=2 --set dribble.agents=rl,scratch,imitative --set sweep.dribble.beta=0.5"
      " --set dribble.expert_episodes=3 --set dribble.eval_episodes=2 --set dribble.episodes=4"
      " --set dribble.block=2 --set dribble.episode_seconds=6 --quiet --out " +
      out.string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  io::H5File file((out / "results.h5").string(), io::H5File::Mode::kReadOnly);
  const io::Table learners = file.ReadTable("/summary/dribble_learners");
  const auto& groups = std::get<std::vector<std::string>>(learners.Find("group")->values);
  const auto& expert =
      std::get<std::vector<double>>(learners.Find("expert_goal_rate_mean")->values);
  const auto& final_rate =
      std::get<std::vector<double>>(learners.Find("final_goal_rate_mean")->values);
  std::map<std::string, std::size_t> row_of = RowOfGroup(groups);
  for (const char* robot : {"robosapien", "humanoid"}) {
    for (const char* which : {"same", "other"}) {
      const std::string point =
          std::string(" dribble.expert_robot=") + which + " dribble.robot=" + robot;
      ASSERT_TRUE(row_of.count("scratch" + point)) << point;
      const std::size_t imitative = row_of.at("imitative dribble.beta=0.5" + point);
      EXPECT_DOUBLE_EQ(expert[row_of["scratch" + point]], expert[imitative]) << point;
    }
    // One scratch run per robot behind both rows.
    EXPECT_DOUBLE_EQ(
        final_rate[row_of[std::string("scratch dribble.expert_robot=same dribble.robot=") + robot]],
        final_rate[row_of[std::string("scratch dribble.expert_robot=other dribble.robot=") +
                          robot]]);
  }
}

}  // namespace
}  // namespace headstart::testing
