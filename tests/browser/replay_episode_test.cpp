// Replays of real episodes in headless Chromium: a small run, then `headstart replay` of a head
// test episode, a dribble episode and a scripted episode as HDF5 and from it as a page, each
// opened by replay_test.mjs. The expected frame count and last ball position come from results.h5
// (physics steps of the episode, ball_final_x_m and ball_final_y_m), to the page's own rounding
// (its JSON holds millimetres); the head test's kidnap, resets and relocalisations, dribbling's
// memory of sightings and scripted play's decisions must show on the page.

#include <gtest/gtest.h>

#include <algorithm>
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
    "episode_seconds = 20\n[scripted]\nenabled = true\nagents = chase\nepisodes = 1\n"
    "episode_seconds = 3\n[sweep]\ndribble.expert = fsm\ndribble.beta = 0.5\n";

// The page's JSON holds positions in whole millimetres: 0.5 mm per coordinate, and a little for
// the double arithmetic.
constexpr double kPageRounding_m = 0.0005 + 1e-9;

int Count(const io::Replay& replay, const std::string& kind) {
  return static_cast<int>(std::count_if(replay.events.begin(), replay.events.end(),
                                        [&](const io::ReplayEvent& e) { return e.kind == kind; }));
}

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
    dir_ = new fs::path(FreshDir("browser_replay"));
    const std::string ini = WriteFile(*dir_ / "browser.ini", kRunIni);
    const CommandResult run =
        RunHeadstart("run " + ini + " --quiet --out " + (*dir_ / "run").string());
    ASSERT_EQ(run.exit_code, 0) << run.output;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }

  // Replays the episode as HDF5 (re-simulated, checked against results.h5), then as a page.
  static io::Replay Replay(const std::string& job, std::int64_t episode) {
    const std::string h5 = (*dir_ / (job + ".h5")).string();
    const CommandResult stored =
        RunHeadstart("replay " + (*dir_ / "run").string() + " --job " + job + " --episode " +
                     std::to_string(episode) + " --format h5 --out " + h5);
    EXPECT_EQ(stored.exit_code, 0) << stored.output;
    const CommandResult html =
        RunHeadstart("replay " + h5 + " --out " + (*dir_ / (job + ".html")).string());
    EXPECT_EQ(html.exit_code, 0) << html.output;
    return io::ReadReplayH5(h5);
  }

  // Opens the page in Chromium: frame count, the last ball (to the page's rounding) and the
  // checks in `extra` (replay_test.mjs options).
  static void CheckInBrowser(const std::string& job, std::int64_t frames, const Vec2& ball,
                             const std::string& extra) {
    std::ostringstream command;
    command.precision(9);
    command << "HEADSTART_BROWSER_DRIVER=" << HEADSTART_BROWSER_DRIVER << " " << HEADSTART_NODE
            << " " << HEADSTART_SOURCE_DIR << "/tests/browser/replay_test.mjs "
            << (*dir_ / (job + ".html")).string() << " --frames " << frames
            << " --ball=" << std::fixed << ball.x() << "," << ball.y() << " --ball-tolerance "
            << kPageRounding_m << " --screenshot " << (*dir_ / (job + ".png")).string()
            << " --play-seconds 1 " << extra;
    const CommandResult browser = RunCommand(command.str());
    EXPECT_EQ(browser.exit_code, 0) << browser.output;
    std::cout << browser.output;
  }

  static fs::path* dir_;
};

fs::path* BrowserReplay::dir_ = nullptr;

// Where results.h5 says the episode's ball ended.
Vec2 FinalBall(const io::H5File& results, const std::string& job, std::int64_t episode) {
  return {Column(results, job, episode, "ball_final_x_m"),
          Column(results, job, episode, "ball_final_y_m")};
}

TEST_F(BrowserReplay, HeadTestEpisode) {
  const std::string job = "head-rl-s00";
  const io::H5File results((*dir_ / "run" / "results.h5").string(), io::H5File::Mode::kReadOnly);
  const std::int64_t episode = 2;  // soccer, fixed, then the one test position
  ASSERT_EQ(Column(results, job, episode, "soccer_play_count"), 0.0);
  // A frame per physics step and one for the start.
  const auto frames =
      static_cast<std::int64_t>(Column(results, job, episode, "physics_steps_count")) + 1;
  const Vec2 ball = FinalBall(results, job, episode);
  const io::Replay replay = Replay(job, episode);
  ASSERT_EQ(static_cast<std::int64_t>(replay.frames()), frames) << "frames of the stored replay";
  EXPECT_EQ(replay.ball.back(), ball) << "the stored replay's last ball is results.h5's";
  // The kidnap is the episode's start: the robot stands at the test position, its pose filter
  // reset wide. Relocalisations add up to the row's; the row leaves the ball filter's
  // re-initialisations out of its resets, the replay has them.
  ASSERT_EQ(Count(replay, "kidnapped"), 1);
  const io::ReplayEvent& kidnap =
      *std::find_if(replay.events.begin(), replay.events.end(),
                    [](const io::ReplayEvent& e) { return e.kind == "kidnapped"; });
  EXPECT_EQ(kidnap.frame, 0);
  EXPECT_EQ(kidnap.robot, 0);
  EXPECT_EQ(kidnap.text, "kidnapped to test position 0");
  EXPECT_EQ(Count(replay, "relocalised"), Column(results, job, episode, "relocalisations_count"));
  EXPECT_GE(Count(replay, "filter_reset"), Column(results, job, episode, "filter_resets_count"));
  std::string extra =
      "--event kidnapped --event lost --estimate 'pose filter' --estimate 'ball filter'";
  if (Count(replay, "relocalised") > 0) extra += " --event relocalised";
  if (Count(replay, "filter_reset") > 0) extra += " --event filter_reset";
  CheckInBrowser(job, frames, ball, extra);
}

TEST_F(BrowserReplay, DribbleEpisode) {
  const std::string job = "dribble-fsm-s00";
  const std::int64_t episode = 1;
  const io::H5File results((*dir_ / "run" / "results.h5").string(), io::H5File::Mode::kReadOnly);
  const double sim_seconds = Column(results, job, episode, "sim_seconds");
  const auto frames = static_cast<std::int64_t>(std::llround(sim_seconds * 240.0)) + 1;
  const Vec2 ball = FinalBall(results, job, episode);
  EXPECT_NEAR((ball - Vec2(3.0, 0.0)).norm(), Column(results, job, episode, "final_ball_goal_m"),
              1e-12);
  const io::Replay replay = Replay(job, episode);
  ASSERT_EQ(static_cast<std::int64_t>(replay.frames()), frames) << "frames of the stored replay";
  EXPECT_EQ(replay.ball.back(), ball) << "the stored replay's last ball is results.h5's";
  // Dribbling by vision keeps a memory of sightings and no filter: means without covariances.
  ASSERT_EQ(replay.robots.size(), 1u);
  std::vector<std::string> names;
  for (const io::ReplayFilter& f : replay.robots[0].filters) {
    names.push_back(f.name);
    for (const io::ReplayEstimate& e : f.samples) EXPECT_TRUE(std::isnan(e.cov_xx)) << f.name;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"dead reckoning", "ball memory", "goal B memory"}));
  CheckInBrowser(job, frames, ball,
                 "--estimate 'dead reckoning:mean' --estimate 'ball memory:mean' "
                 "--estimate 'goal B memory:mean'");
}

TEST_F(BrowserReplay, ScriptedEpisode) {
  const std::string job = "scripted-chase-s00";
  const io::H5File results((*dir_ / "run" / "results.h5").string(), io::H5File::Mode::kReadOnly);
  const double sim_seconds = Column(results, job, 0, "sim_seconds");
  const auto frames = static_cast<std::int64_t>(std::llround(sim_seconds * 240.0)) + 1;
  const io::Replay replay = Replay(job, 0);
  ASSERT_EQ(static_cast<std::int64_t>(replay.frames()), frames) << "frames of the stored replay";
  // Every robot chooses a field point to walk to at every decision of the row.
  ASSERT_EQ(replay.decisions.size(), replay.robots.size());
  for (const io::ReplayDecisions& d : replay.decisions) {
    EXPECT_EQ(d.value_names, (std::vector<std::string>{"target_x_m", "target_y_m"}));
    EXPECT_EQ(static_cast<double>(d.values.size()), Column(results, job, 0, "decisions"));
  }
  // Scripted rows store no final ball: the stored replay's, which re-simulated the row.
  CheckInBrowser(job, frames, replay.ball.back(), "--decision-text target_x_m");
}

}  // namespace
}  // namespace headstart::testing
