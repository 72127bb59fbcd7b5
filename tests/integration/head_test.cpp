// The head-actuation protocol end to end on a reduced config: every /summary table, the per-job
// curves and weights, and the report beside the paper's numbers.

#include <gtest/gtest.h>

#include <filesystem>

#include "cli.hpp"
#include "io/h5.hpp"

namespace headstart::testing {
namespace {

namespace fs = std::filesystem;

TEST(HeadIntegration, ReducedProtocolWritesEverySummaryTable) {
  const fs::path out = FreshDir("head");
  const std::string sets =
      " --set run.seeds=2 --set head.order=8 --set head.soccer_episodes=1 --set "
      "head.soccer_decisions=6"
      " --set head.fixed_episodes=2 --set head.fixed_decisions=4 --set head.test_positions=3"
      " --set head.test_decisions=5 --set head.wundt_calibrate=true --set "
      "head.calibration_decisions=8";
  const CommandResult run =
      RunHeadstart("run " + Config("head_actuation.ini") + sets + " --quiet --out " + out.string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  io::H5File file((out / "results.h5").string(), io::H5File::Mode::kReadOnly);
  EXPECT_EQ(file.Children("/jobs").size(), 12u);  // 6 agents x 2 seeds
  for (const char* table :
       {"/summary/head_episodes", "/summary/head_table2", "/summary/head_curve"}) {
    EXPECT_TRUE(file.Exists(table)) << table;
  }
  EXPECT_EQ(file.ReadTable("/summary/head_table2").rows(), 6u);
  EXPECT_EQ(file.ReadTable("/summary/head_curve").rows(), 6u * 5u);
  const Eigen::MatrixXd curves = file.ReadMatrix("/jobs/head-rl-s00/curves/reward");
  EXPECT_EQ(curves.rows(), 3);
  EXPECT_EQ(curves.cols(), 5);
  EXPECT_TRUE(file.Exists("/jobs/head-rl-s00/fourier/weights"));
  EXPECT_EQ(file.ReadMatrix("/jobs/head-rl-s00/fourier/coefficients").rows(), 10 * 8 + 1);
  EXPECT_EQ(std::get<std::string>(file.GetAttribute("/jobs/head-rl-s00/fourier", "actions")),
            "post1,post2,post3,post4,ball");
  EXPECT_NE(std::get<std::string>(file.GetAttribute("/jobs/head-rl-s00/fourier", "state_encoding"))
                .find("priority_ball"),
            std::string::npos);
  EXPECT_TRUE(file.Exists("/jobs/head-combined-s01/novelty/weights"));
  EXPECT_EQ(std::get<std::int64_t>(
                file.GetAttribute("/jobs/head-combined-s01/novelty", "wundt_calibrated")),
            1);
  EXPECT_FALSE(file.Exists("/jobs/head-uniform-s00/novelty"));
  // The farm-side baselines learn nothing, say why they cannot be exported, and export refuses
  // them.
  for (const char* job : {"head-rules-s00", "head-infogain-s01"}) {
    const std::string group = std::string("/jobs/") + job;
    EXPECT_FALSE(file.Exists(group + "/fourier")) << job;
    EXPECT_EQ(file.ReadMatrix(group + "/curves/reward").cols(), 5) << job;
    const CommandResult exported =
        RunHeadstart("export " + (out / "results.h5").string() + " --job " + job + " --out " +
                     (out / "x.policy").string());
    EXPECT_EQ(exported.exit_code, 2) << exported.output;
    EXPECT_NE(exported.output.find("cannot be exported"), std::string::npos) << exported.output;
    EXPECT_NE(exported.output.find("farm-side baseline"), std::string::npos) << exported.output;
    EXPECT_FALSE(fs::exists(out / "x.policy"));
  }

  // Fig. 2 as PNG and PDF, from the stored summary.
  const CommandResult plot = RunCommand("/usr/bin/python3 " + std::string(HEADSTART_SOURCE_DIR) +
                                        "/tools/plot_head.py " + out.string());
  EXPECT_EQ(plot.exit_code, 0) << plot.output;
  EXPECT_GT(fs::file_size(out / "head_fig2.png"), 10000u);
  EXPECT_GT(fs::file_size(out / "head_fig2.pdf"), 5000u);
  // Bad input to the plot tools is exit 2 with one message, as for the farm's commands.
  for (const char* tool : {"plot_head.py", "plot_dribble.py", "plot_difficulty.py"}) {
    const CommandResult bad = RunCommand("/usr/bin/python3 " + std::string(HEADSTART_SOURCE_DIR) +
                                         "/tools/" + tool + " " + (out / "none").string());
    EXPECT_EQ(bad.exit_code, 2) << tool << ": " << bad.output;
    EXPECT_NE(
        bad.output.find("error: " + (out / "none" / "results.h5").string() + ": no such file"),
        std::string::npos)
        << bad.output;
  }
  const CommandResult report = RunHeadstart("report " + out.string());
  ASSERT_EQ(report.exit_code, 0) << report.output;
  EXPECT_NE(report.output.find("Table 2"), std::string::npos) << report.output;
  EXPECT_NE(report.output.find("paper_actions"), std::string::npos) << report.output;
  EXPECT_NE(report.output.find("Fig. 2"), std::string::npos) << report.output;
}

}  // namespace
}  // namespace headstart::testing
