// `headstart replay` end to end on one small run of all three tasks: replaying every episode of
// every job reproduces every stored row; a tampered row exits 1 showing both rows; a missing run,
// job or episode and a config that no longer validates exit 2 and leave the run folder as it was.

#include "io/replay.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>

#include "cli.hpp"
#include "io/h5.hpp"

namespace headstart::testing {
namespace {

namespace fs = std::filesystem;

// Head (two agents), dribbling (the FSM expert and its learners) and scripted play, one seed.
const std::string kRunIni =
    "[run]\nname = replay\nseed = 11\nseeds = 1\n"
    "[head]\nenabled = true\nagents = rl, combined\norder = 6\nsoccer_episodes = "
    "1\nsoccer_decisions = 4\n"
    "fixed_episodes = 1\nfixed_decisions = 3\ntest_positions = 2\ntest_decisions = 3\n"
    "[dribble]\nenabled = true\nexpert_episodes = 3\neval_episodes = 2\nepisodes = 3\nblock = 3\n"
    "episode_seconds = 6\n[sweep]\ndribble.expert = fsm\ndribble.beta = 0.5\n"
    "[scripted]\nenabled = true\nagents = chase\nepisodes = 2\nepisode_seconds = 3\n";

class ReplayIntegration : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // Its own folder per process: ctest runs each test of this suite as a process of its own.
    dir_ = new fs::path(FreshDir("replay"));
    const std::string ini = WriteFile(*dir_ / "replay.ini", kRunIni);
    const CommandResult run =
        RunHeadstart("run " + ini + " --quiet --out " + (*dir_ / "run").string());
    ASSERT_EQ(run.exit_code, 0) << run.output;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  static std::string RunDir() { return (*dir_ / "run").string(); }
  static std::map<std::string, std::int64_t> JobEpisodes() {
    const io::H5File file(RunDir() + "/results.h5", io::H5File::Mode::kReadOnly);
    std::map<std::string, std::int64_t> jobs;
    for (const std::string& job : file.Children("/jobs")) {
      jobs[job] = static_cast<std::int64_t>(file.ReadTable("/jobs/" + job + "/episodes").rows());
    }
    return jobs;
  }
  // Every file of the run folder with its size and modification time.
  static std::map<std::string, std::pair<std::uintmax_t, fs::file_time_type>> Listing() {
    std::map<std::string, std::pair<std::uintmax_t, fs::file_time_type>> files;
    for (const auto& entry : fs::recursive_directory_iterator(RunDir())) {
      files[entry.path().string()] = {entry.is_regular_file() ? entry.file_size() : 0,
                                      entry.last_write_time()};
    }
    return files;
  }
  static fs::path* dir_;
};

fs::path* ReplayIntegration::dir_ = nullptr;

TEST_F(ReplayIntegration, EveryEpisodeOfEveryJobReproducesItsStoredRow) {
  const auto jobs = JobEpisodes();
  ASSERT_GE(jobs.size(),
            6u);  // head rl, combined; dribble fsm, scratch, qinit, imitative; scripted
  int replays = 0;
  for (const auto& [job, episodes] : jobs) {
    ASSERT_GT(episodes, 0) << job;
    // Each episode on its own: a replay re-runs the job from episode 0 (learners learn).
    for (std::int64_t e = 0; e < episodes; ++e) {
      const std::string out = (*dir_ / (job + "-" + std::to_string(e) + ".h5")).string();
      const CommandResult r = RunHeadstart("replay " + RunDir() + " --job " + job + " --episode " +
                                           std::to_string(e) + " --format h5 --out " + out);
      ASSERT_EQ(r.exit_code, 0) << job << " episode " << e << ":\n" << r.output;
      EXPECT_NE(r.output.find("every row equals results.h5"), std::string::npos) << r.output;
      ++replays;
    }
  }
  EXPECT_GT(replays, 20);
}

TEST_F(ReplayIntegration, RecordingWhileRunningChangesNoResultAndEqualsTheReplay) {
  const fs::path recorded = *dir_ / "recorded";
  fs::remove_all(recorded);
  const CommandResult run = RunHeadstart(
      "run " + (*dir_ / "replay.ini").string() +
      " --record 'dribble-fsm-*:1' --record 'head-rl-s00:last' --quiet --out " + recorded.string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  // The whole results file is the unrecorded run's (h5diff; wall-clock figures and the writing
  // process's provenance aside).
  std::string excludes = " --exclude-path /timing --exclude-path /provenance";
  for (const auto& [job, episodes] : JobEpisodes())
    excludes += " --exclude-path /jobs/" + job + "/timing";
  const CommandResult diff = RunCommand("h5diff -r" + excludes + " " + RunDir() + "/results.h5 " +
                                        recorded.string() + "/results.h5");
  EXPECT_EQ(diff.exit_code, 0) << diff.output;
  const fs::path stored = recorded / "replays" / "dribble-fsm-s00-e1.h5";
  ASSERT_TRUE(fs::exists(stored));
  EXPECT_TRUE(
      fs::exists(recorded / "replays" /
                 ("head-rl-s00-e" + std::to_string(JobEpisodes().at("head-rl-s00") - 1) + ".h5")));
  EXPECT_EQ(std::distance(fs::directory_iterator(recorded / "replays"), fs::directory_iterator{}),
            2);
  const std::string again = (*dir_ / "again.h5").string();
  const CommandResult replay = RunHeadstart(
      "replay " + RunDir() + " --job dribble-fsm-s00 --episode 1 --format h5 --out " + again);
  ASSERT_EQ(replay.exit_code, 0) << replay.output;
  const io::Replay a = io::ReadReplayH5(stored.string()), b = io::ReadReplayH5(again);
  EXPECT_EQ(a.time_s, b.time_s);
  EXPECT_EQ(a.ball, b.ball);
  ASSERT_EQ(a.robots.size(), 1u);
  ASSERT_EQ(b.robots.size(), 1u);
  EXPECT_EQ(a.robots[0].camera_frames.size(), b.robots[0].camera_frames.size());
  for (std::size_t i = 0; i < a.robots[0].poses.size(); ++i) {
    ASSERT_EQ(a.robots[0].poses[i].x, b.robots[0].poses[i].x) << i;
    ASSERT_EQ(a.robots[0].poses[i].phi, b.robots[0].poses[i].phi) << i;
  }
  // The stored replay turns into a page.
  const CommandResult page =
      RunHeadstart("replay " + stored.string() + " --out " + (*dir_ / "stored.html").string());
  EXPECT_EQ(page.exit_code, 0) << page.output;
  EXPECT_GT(fs::file_size(*dir_ / "stored.html"), 10000u);
}

TEST_F(ReplayIntegration, ATamperedRowExitsOneShowingBothRows) {
  const fs::path copy = *dir_ / "tampered";
  fs::remove_all(copy);
  fs::create_directories(copy);
  fs::copy(RunDir() + "/config.ini", copy / "config.ini");
  fs::copy(RunDir() + "/results.h5", copy / "results.h5");
  {
    io::H5File file((copy / "results.h5").string(), io::H5File::Mode::kReadWrite);
    io::Table table = file.ReadTable("/jobs/dribble-fsm-s00/episodes");
    for (io::Column& column : table.columns) {
      if (column.name == "return") std::get<std::vector<double>>(column.values)[1] += 0.5;
    }
    file.WriteTable("/jobs/dribble-fsm-s00/episodes", table);
    file.Close();
  }
  const CommandResult r =
      RunHeadstart("replay " + copy.string() + " --job dribble-fsm-s00 --episode 2");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("episode 1 does not reproduce"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("stored (results.h5): decisions"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("replayed:"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(copy / "replays"))
      << "a replay of an episode that does not reproduce was written";
}

TEST_F(ReplayIntegration, BadInputExitsTwoAndWritesNothingInTheRun) {
  const auto before = Listing();
  const std::string run = RunDir();
  const struct {
    std::string args, message;
  } cases[] = {
      {"replay " + run + "-missing --job dribble-fsm-s00 --episode 0", "no such run folder"},
      // A missing or damaged demos file is named, not taken for a run or a stored replay.
      {"replay " + run + "-missing/demos.h5 --episode 0 --out x.html",
       run + "-missing/demos.h5: no such run folder or file"},
      {"replay " + run + "/config.ini --episode 0 --out x.html",
       run + "/config.ini: cannot open HDF5 file"},
      {"replay " + run + " --job dribble-nobody-s00 --episode 0", "no job 'dribble-nobody-s00'"},
      {"replay " + run + " --job dribble-fsm-s00 --episode 99", "has no episode 99"},
      {"replay " + run + " --job dribble-fsm-s00 --episode -1", "--episode -1"},
      {"replay " + run + " --job dribble-fsm-s00", "needs --episode"},
      {"replay " + run + " --episode 0", "needs --job"},
      {"replay " + run + " --job dribble-fsm-s00 --episode 0 --format pdf", "--format pdf"},
      // An output that would destroy the run's own files, or a device node it would replace.
      {"replay " + run + " --job dribble-fsm-s00 --episode 0 --out " + run + "/results.h5",
       "an input of this command"},
      {"replay " + run + " --job dribble-fsm-s00 --episode 0 --out " + run + "/./config.ini",
       "an input of this command"},
      {"replay " + run + " --job dribble-fsm-s00 --episode 0 --out /dev/null",
       "/dev/null: not a regular file"},
      {"replay " + run + "/results.h5 --job dribble-fsm-s00 --episode 0", "give the run's folder"},
      // HDF5 bytes in an .html file, or a page in an .h5.
      {"replay " + run + " --job dribble-fsm-s00 --episode 0 --format h5 --out " + run + "/x.html",
       "--out " + run + "/x.html and --format h5 disagree"},
      {"replay " + run + " --job dribble-fsm-s00 --episode 0 --format html --out " + run + "/x.h5",
       "give --format h5"},
  };
  for (const auto& c : cases) {
    const CommandResult r = RunHeadstart(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << "\n" << r.output;
  }
  EXPECT_EQ(Listing(), before);

  // Without --format, an --out ending in .h5 means HDF5.
  const fs::path implied = *dir_ / "implied.h5";
  const CommandResult h5 = RunHeadstart(
      "replay " + run + " --job dribble-fsm-s00 --episode 0 --out " + implied.string());
  EXPECT_EQ(h5.exit_code, 0) << h5.output;
  const fs::path page = *dir_ / "implied.html";  // it is a stored replay: it becomes a page
  EXPECT_EQ(RunHeadstart("replay " + implied.string() + " --out " + page.string()).exit_code, 0);
  EXPECT_EQ(ReadBytes(page).rfind("<!DOCTYPE html>", 0), 0u);
  // Options a stored replay or a demonstrations file cannot use are refused, not ignored.
  const std::string demos = std::string(HEADSTART_SOURCE_DIR) + "/assets/demos/fsm_robosapien.h5";
  const fs::path unused = *dir_ / "unused.html";
  const struct {
    std::string args, message;
  } ignored[] = {
      {"replay " + implied.string() + " --format h5 --out " + unused.string(),
       "--format h5: a stored replay is HDF5 already"},
      {"replay " + implied.string() + " --episode 7 --out " + unused.string(),
       "--episode 7: a stored replay holds one episode"},
      {"replay " + demos + " --episode 0 --job dribble-fsm-s00 --out " + unused.string(),
       "--job dribble-fsm-s00: a demonstrations file holds one job's episodes"},
  };
  for (const auto& c : ignored) {
    const CommandResult r = RunHeadstart(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << "\n" << r.output;
  }
  EXPECT_FALSE(fs::exists(unused));

  // A config that no longer validates (here: a key this headstart does not know).
  const fs::path copy = *dir_ / "stale";
  fs::remove_all(copy);
  fs::create_directories(copy);
  fs::copy(RunDir() + "/results.h5", copy / "results.h5");
  std::ifstream in(RunDir() + "/config.ini");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  WriteFile(copy / "config.ini", text + "\n[dribble]\nbeta_typo = 3\n");
  const CommandResult r =
      RunHeadstart("replay " + copy.string() + " --job dribble-fsm-s00 --episode 0");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("beta_typo"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("no longer validates"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(copy / "replays"));

  // The default output's folder is a file: refused before the re-simulation, exit 2.
  const fs::path blocked = *dir_ / "blocked";
  fs::remove_all(blocked);
  fs::create_directories(blocked);
  fs::copy(RunDir() + "/config.ini", blocked / "config.ini");
  fs::copy(RunDir() + "/results.h5", blocked / "results.h5");
  WriteFile(blocked / "replays", "not a folder");
  const CommandResult b =
      RunHeadstart("replay " + blocked.string() + " --job dribble-fsm-s00 --episode 1");
  EXPECT_EQ(b.exit_code, 2) << b.output;
  EXPECT_NE(b.output.find((blocked / "replays").string() + " is not a folder"), std::string::npos)
      << b.output;
  EXPECT_EQ(b.output.find("replayed"), std::string::npos) << b.output;
}

}  // namespace
}  // namespace headstart::testing
