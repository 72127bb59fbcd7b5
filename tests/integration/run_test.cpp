// Runs the executable on small configs and reads back the results.h5 it wrote.

#include <gtest/gtest.h>

#include <cmath>
#include <ctime>
#include <filesystem>
#include <set>
#include <sstream>

#include "cli.hpp"
#include "io/h5.hpp"

namespace headstart::testing {
namespace {

namespace fs = std::filesystem;

TEST(RunIntegration, SmokeConfigWritesEveryJobWithItsEpisodes) {
  const fs::path out = FreshDir("smoke");
  const CommandResult run =
      RunHeadstart("run " + Config("smoke.ini") + " --quiet --out " + out.string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  ASSERT_TRUE(fs::exists(out / "config.ini"));
  io::H5File file((out / "results.h5").string(), io::H5File::Mode::kReadOnly);
  EXPECT_EQ(std::get<std::int64_t>(file.GetAttribute("/", "format_version")), 1);
  const auto jobs = file.Children("/jobs");
  ASSERT_EQ(jobs.size(), 4u);  // chase and wander x 2 seeds
  for (const auto& job : jobs) {
    const std::string group = "/jobs/" + job;
    EXPECT_EQ(std::get<std::string>(file.GetAttribute(group, "task")), "scripted");
    const io::Table episodes = file.ReadTable(group + "/episodes");
    ASSERT_EQ(episodes.rows(), 3u) << job;
    const auto& sim_seconds = std::get<std::vector<double>>(episodes.Find("sim_seconds")->values);
    for (double s : sim_seconds) EXPECT_NEAR(s, 10.0, 0.25);
    // The robots really walked: every episode moves each robot a plausible distance.
    const auto& walked =
        std::get<std::vector<double>>(episodes.Find("robosapien_walked_m")->values);
    for (double w : walked) {
      EXPECT_GT(w, 0.2) << job;
      EXPECT_LT(w, 10.0 * 0.5) << job;  // no faster than 0.5 m/s
    }
    const auto& diverged = std::get<std::vector<double>>(episodes.Find("diverged_count")->values);
    for (double d : diverged) EXPECT_EQ(d, 0.0);
    // Cameras and filters ran: eq. 2 stays in [0, 1] and the humanoid's pose filter tracks the
    // truth (it starts at the true pose and sees posts while it walks).
    const auto& reward =
        std::get<std::vector<double>>(episodes.Find("localisation_reward")->values);
    const auto& pose_error = std::get<std::vector<double>>(episodes.Find("pose_error_m")->values);
    const auto& detections =
        std::get<std::vector<double>>(episodes.Find("detections_per_frame")->values);
    for (std::size_t e = 0; e < reward.size(); ++e) {
      EXPECT_GE(reward[e], 0.0);
      EXPECT_LE(reward[e], 1.0);
      EXPECT_LT(pose_error[e], 0.5) << job;
      EXPECT_GT(detections[e], 0.0) << job;
    }
  }
  EXPECT_TRUE(file.Exists("/summary/scripted_episodes"));
  EXPECT_EQ(file.ReadTable("/summary/scripted_episodes").rows(), 2u);
}

TEST(RunIntegration, ResultsAreIdenticalForOneAndTwoThreads) {
  const fs::path out = FreshDir("threads");
  const std::string config = Config("smoke.ini") + " --set scripted.episodes=2 --quiet";
  ASSERT_EQ(RunHeadstart("run " + config + " --threads 1 --out " + (out / "t1").string()).exit_code,
            0);
  ASSERT_EQ(RunHeadstart("run " + config + " --threads 2 --out " + (out / "t2").string()).exit_code,
            0);
  // h5diff compares every object and attribute; wall-clock figures live under timing groups.
  std::string excludes = " --exclude-path /timing";
  io::H5File file((out / "t1/results.h5").string(), io::H5File::Mode::kReadOnly);
  for (const auto& job : file.Children("/jobs"))
    excludes += " --exclude-path /jobs/" + job + "/timing";
  const CommandResult diff =
      RunCommand("h5diff -r" + excludes + " " + (out / "t1/results.h5").string() + " " +
                 (out / "t2/results.h5").string());
  EXPECT_EQ(diff.exit_code, 0) << diff.output;
}

TEST(RunIntegration, AFinishedRunIsNeverOverwritten) {
  const fs::path out = FreshDir("no_overwrite");
  const std::string args = Config("smoke.ini") +
                           " --set run.seeds=1 --set scripted.episodes=1 --quiet --out " +
                           out.string();
  ASSERT_EQ(RunHeadstart("run " + args).exit_code, 0);
  const auto before = fs::last_write_time(out / "results.h5");
  const CommandResult again = RunHeadstart("run " + args);
  EXPECT_EQ(again.exit_code, 2) << again.output;
  EXPECT_NE(again.output.find("results.h5"), std::string::npos) << again.output;
  EXPECT_EQ(fs::last_write_time(out / "results.h5"), before);
}

// Runs started together without --out (a shell loop, or at once) each get a folder of their own:
// the default name has one-second resolution, so the later ones get -2, -3.
TEST(RunIntegration, RunsStartedTogetherGetFoldersOfTheirOwn) {
  const fs::path dir = FreshDir("default_out");
  const std::string run = HeadstartExecutable() + " run " + Config("smoke.ini") +
                          " --set scripted.episodes=1 --set scripted.episode_seconds=1 --set "
                          "run.seeds=1 --quiet --threads 1";
  const CommandResult together = RunCommand("cd " + dir.string() + " && (" + run + " & " + run +
                                            " & " + run + " & wait) && " + run);
  EXPECT_EQ(together.exit_code, 0) << together.output;
  int finished = 0;
  for (const auto& entry : fs::directory_iterator(dir / "runs")) {
    EXPECT_EQ(entry.path().filename().string().rfind("smoke-", 0), 0u) << entry.path();
    finished += fs::exists(entry.path() / "results.h5") ? 1 : 0;
  }
  EXPECT_EQ(finished, 4) << together.output;

  // Deterministically: the names of this second and the next ten are taken, so the run takes -2.
  const fs::path taken = FreshDir("default_out_taken");
  const std::time_t now = std::time(nullptr);
  for (std::time_t t = now; t <= now + 10; ++t) {
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", std::gmtime(&t));
    fs::create_directories(taken / "runs" / ("smoke-" + std::string(stamp)));
  }
  const CommandResult second = RunCommand("cd " + taken.string() + " && " + run);
  EXPECT_EQ(second.exit_code, 0) << second.output;
  int suffixed = 0;
  for (const auto& entry : fs::directory_iterator(taken / "runs")) {
    const std::string name = entry.path().filename().string();
    if (fs::exists(entry.path() / "results.h5")) {
      EXPECT_EQ(name.substr(name.size() - 2), "-2") << name;
      ++suffixed;
    }
  }
  EXPECT_EQ(suffixed, 1) << second.output;
}

// man headstart covers every command `headstart --help` lists (lines "  NAME ..." under
// "commands:").
TEST(RunIntegration, TheManPageHasASectionPerCommand) {
  const CommandResult help = RunHeadstart("--help");
  const CommandResult man = RunHeadstart("--man");
  ASSERT_EQ(man.exit_code, 0) << man.output;
  std::istringstream lines(help.output.substr(help.output.find("commands:")));
  std::set<std::string> commands;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("  ", 0) != 0 || line.size() < 3 || line[2] == ' ') continue;
    const std::string name = line.substr(2, line.find(' ', 2) - 2);
    if (name != "headstart") commands.insert(name);
  }
  EXPECT_GE(commands.size(), 8u) << help.output;
  for (const std::string& name : commands)
    EXPECT_NE(man.output.find(".SS " + name + "\n"), std::string::npos) << name;
}

TEST(RunIntegration, DryRunListsJobsAndRunsNothing) {
  const fs::path out = FreshDir("dry");
  const CommandResult run =
      RunHeadstart("run " + Config("smoke.ini") + " --dry-run --out " + (out / "x").string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("scripted-chase-s00"), std::string::npos) << run.output;
  EXPECT_FALSE(fs::exists(out / "x"));
}

// The dry run times one episode per task; Ctrl-C used to wait for that episode's end (the stop flag
// a run checks between episodes) and then exit 0 as if done.
TEST(RunIntegration, ADryRunStopsAtOnceOnCtrlC) {
  const std::string command = HeadstartExecutable() + " run " + Config("smoke.ini") +
                              " --set scripted.episode_seconds=3600 --dry-run";
  for (const char* signal : {"INT", "TERM"}) {
    const CommandResult run =
        RunCommand("bash -c '" + command + " > /dev/null & pid=$!; sleep 0.5; kill -" + signal +
                   " $pid; wait $pid; echo rc=$?'");
    // The documented exit code, not a death by the signal (143 for SIGTERM).
    EXPECT_NE(run.output.find("rc=130"), std::string::npos) << signal << ": " << run.output;
    EXPECT_NE(run.output.find("dry run interrupted"), std::string::npos) << run.output;
  }
}

TEST(RunIntegration, DryRunEstimatesTheResultsFileSize) {
  const fs::path out = FreshDir("dry_size");
  const std::string config = std::string(HEADSTART_SOURCE_DIR) + "/tests/configs/pinned.ini";
  const CommandResult dry =
      RunHeadstart("run " + config + " --dry-run --out " + (out / "run").string());
  ASSERT_EQ(dry.exit_code, 0) << dry.output;
  const std::string marker = "results.h5 about ";
  const std::size_t at = dry.output.find(marker);
  ASSERT_NE(at, std::string::npos) << dry.output;
  const double estimated_mb = std::stod(dry.output.substr(at + marker.size()));
  const CommandResult run =
      RunHeadstart("run " + config + " --quiet --out " + (out / "run").string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const double actual_mb = static_cast<double>(fs::file_size(out / "run" / "results.h5")) / 1e6;
  // Every task's jobs: an estimate within 30 % of the file the run writes.
  EXPECT_NEAR(estimated_mb, actual_mb, 0.3 * actual_mb) << dry.output;
}

TEST(RunIntegration, HelpListsConfigKeysBySection) {
  const CommandResult help = RunHeadstart("run --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("physics.hz"), std::string::npos);
  EXPECT_NE(help.output.find("[scripted]"), std::string::npos) << help.output;
  EXPECT_EQ(RunHeadstart("--version").exit_code, 0);
}

TEST(RunIntegration, ThreeRobotsOnTheFieldGivePerRobotColumns) {
  const fs::path out = FreshDir("three_robots");
  const CommandResult run =
      RunHeadstart("run " + std::string(HEADSTART_SOURCE_DIR) +
                   "/tests/configs/three_robots.ini --quiet --out " + out.string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  io::H5File file((out / "results.h5").string(), io::H5File::Mode::kReadOnly);
  const io::Table episodes = file.ReadTable("/jobs/scripted-chase-s00/episodes");
  ASSERT_EQ(episodes.rows(), 1u);
  // Every robot walks at the ball and keeps its own belief.
  for (const char* column : {"humanoid_walked_m", "robosapien_walked_m", "robosapien2_walked_m"}) {
    ASSERT_NE(episodes.Find(column), nullptr) << column;
    EXPECT_GT(std::get<std::vector<double>>(episodes.Find(column)->values)[0], 0.1) << column;
  }
  for (const char* column :
       {"robosapien_grid_error_m", "robosapien2_grid_error_m", "robosapien2_grid_entropy_nats"}) {
    ASSERT_NE(episodes.Find(column), nullptr) << column;
    const double value = std::get<std::vector<double>>(episodes.Find(column)->values)[0];
    EXPECT_TRUE(std::isfinite(value)) << column;
    EXPECT_GE(value, 0.0) << column;
  }
}

TEST(RunIntegration, BadExtraRobotIsReportedWithItsKey) {
  const fs::path out = FreshDir("bad_extra");
  const CommandResult run =
      RunHeadstart("run " + Config("smoke.ini") +
                   " --set 'robots.extra=robosapien 1 2' --quiet --out " + out.string());
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find("robots.extra"), std::string::npos) << run.output;
  EXPECT_FALSE(fs::exists(out / "results.h5"));
}

}  // namespace
}  // namespace headstart::testing
