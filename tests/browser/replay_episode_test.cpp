// Replays of real episodes in headless Chromium: a small run, then `headstart replay` of a head
// test episode and a dribble episode as pages (and as HDF5), each opened by replay_test.mjs. The
// expected frame count and last ball position come from results.h5 (physics steps of the episode;
// the head test's ball, which nothing kicks, where the row says it started, to 1 um as it settles;
// the dribble ball at the row's distance from goal B).

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "../integration/cli.hpp"
#include "io/h5.hpp"
#include "io/replay.hpp"

namespace headstart::testing {
namespace {

namespace fs = std::filesystem;

const std::string kRunIni =
    "[run]\nname = browser\nseed = 5\nseeds = 1\n"
    "[head]\nenabled = true\nagents = rl\norder = 6\nsoccer_episodes = 1\nsoccer_decisions = 3\n"
    "fixed_episodes = 1\nfixed_decisions = 3\ntest_positions = 1\ntest_decisions = 4\n"
    "[dribble]\nenabled = true\nexpert_episodes = 2\neval_episodes = 1\nepisodes = 1\nblock = 1\n"
    "episode_seconds = 20\n[sweep]\ndribble.expert = fsm\ndribble.beta = 0.5\n";

double Column(const io::H5File& results, const std::string& job, std::int64_t episode,
              const std::string& name) {
  const io::Table table = results.ReadTable("/jobs/" + job + "/episodes");
  const io::Column* column = table.Find(name);
  if (column == nullptr) ADD_FAILURE() << job << " has no column " << name;
  if (column == nullptr) return NAN;
  return std::visit(
      [&](const auto& values) -> double {
        using T = typename std::decay_t<decltype(values)>::value_type;
        if constexpr (std::is_same_v<T, std::string>)
          return NAN;
        else
          return static_cast<double>(values[static_cast<std::size_t>(episode)]);
      },
      column->values);
}

class BrowserReplay : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // Its own folder per process: ctest runs each test of this suite as a process of its own.
    dir_ = new fs::path(FreshDir("browser_replay-" + std::to_string(getpid())));
    const std::string ini = WriteFile(*dir_ / "browser.ini", kRunIni);
    const CommandResult run =
        RunHeadstart("run " + ini + " --quiet --out " + (*dir_ / "run").string());
    ASSERT_EQ(run.exit_code, 0) << run.output;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }

  // Replays the episode as a page and as HDF5 and checks the page in Chromium.
  static void CheckInBrowser(const std::string& job, std::int64_t episode, std::int64_t frames,
                             const Vec2& ball) {
    const std::string run = (*dir_ / "run").string();
    const std::string page = (*dir_ / (job + ".html")).string(),
                      h5 = (*dir_ / (job + ".h5")).string();
    const std::string args =
        "replay " + run + " --job " + job + " --episode " + std::to_string(episode);
    const CommandResult html = RunHeadstart(args + " --out " + page);
    ASSERT_EQ(html.exit_code, 0) << html.output;
    const CommandResult stored = RunHeadstart(args + " --format h5 --out " + h5);
    ASSERT_EQ(stored.exit_code, 0) << stored.output;
    const io::Replay replay = io::ReadReplayH5(h5);
    EXPECT_EQ(static_cast<std::int64_t>(replay.frames()), frames) << "frames of the stored replay";
    // 1 um: a ball nothing kicks still settles on the carpet by a few 1e-8 m.
    EXPECT_NEAR((replay.ball.back() - ball).norm(), 0.0, 1e-6) << "last ball of the stored replay";
    std::ostringstream command;
    command.precision(6);
    command << "HEADSTART_BROWSER_DRIVER=" << HEADSTART_BROWSER_DRIVER << " " << HEADSTART_NODE
            << " " << HEADSTART_SOURCE_DIR << "/tests/browser/replay_test.mjs " << page
            << " --frames " << frames << " --ball=" << std::fixed << ball.x() << "," << ball.y()
            << " --screenshot " << (*dir_ / (job + ".png")).string() << " --play-seconds 1";
    const CommandResult browser = RunCommand(command.str());
    EXPECT_EQ(browser.exit_code, 0) << browser.output;
    std::cout << browser.output;
  }

  static fs::path* dir_;
};

fs::path* BrowserReplay::dir_ = nullptr;

TEST_F(BrowserReplay, HeadTestEpisode) {
  const std::string job = "head-rl-s00";
  const io::H5File results((*dir_ / "run" / "results.h5").string(), io::H5File::Mode::kReadOnly);
  const std::int64_t episode = 2;  // soccer, fixed, then the one test position
  ASSERT_EQ(Column(results, job, episode, "soccer_play_count"), 0.0);
  // A frame per physics step and one for the start.
  const auto frames =
      static_cast<std::int64_t>(Column(results, job, episode, "physics_steps_count")) + 1;
  const Vec2 ball(Column(results, job, episode, "ball_start_x_m"),
                  Column(results, job, episode, "ball_start_y_m"));
  CheckInBrowser(job, episode, frames, ball);
}

TEST_F(BrowserReplay, DribbleEpisode) {
  const std::string job = "dribble-fsm-s00";
  const std::int64_t episode = 1;
  const fs::path run = *dir_ / "run";
  const io::H5File results((run / "results.h5").string(), io::H5File::Mode::kReadOnly);
  const double sim_seconds = Column(results, job, episode, "sim_seconds");
  const auto frames = static_cast<std::int64_t>(std::llround(sim_seconds * 240.0)) + 1;
  // results.h5 has the ball's distance to goal B's centre at the end; the stored replay says where.
  const std::string h5 = (*dir_ / "dribble-where.h5").string();
  const CommandResult stored =
      RunHeadstart("replay " + run.string() + " --job " + job + " --episode " +
                   std::to_string(episode) + " --format h5 --out " + h5);
  ASSERT_EQ(stored.exit_code, 0) << stored.output;
  const Vec2 ball = io::ReadReplayH5(h5).ball.back();
  EXPECT_NEAR((ball - Vec2(3.0, 0.0)).norm(), Column(results, job, episode, "final_ball_goal_m"),
              1e-9);
  CheckInBrowser(job, episode, frames, ball);
}

}  // namespace
}  // namespace headstart::testing
