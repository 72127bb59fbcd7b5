// The replay recorder on real jobs: attaching it changes no row, and what it records is the
// episode's: a frame per physics step, one decision stream entry per decision with the chosen
// action among the allowed ones, camera frames with the filters' estimates, and a page-ready
// replay.

#include "farm/replay_recorder.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "farm/experiment.hpp"
#include "farm/job_world.hpp"
#include "farm/jobs.hpp"
#include "farm/replay.hpp"
#include "io/config.hpp"

namespace headstart::farm {
namespace {

namespace fs = std::filesystem;

ExperimentSpec Experiment(const std::string& name, const std::string& ini_text) {
  const fs::path dir = fs::path(::testing::TempDir()) /
                       ("replay_recorder_test_" + std::to_string(::getpid()) + "_" + name);
  fs::create_directories(dir);
  const std::string ini = (dir / "run.ini").string();
  std::ofstream(ini) << ini_text;
  return BuildExperiment(
      std::make_shared<const io::Config>(io::LoadConfig(ExperimentSchema(), {ini}, {})));
}

double Measurement(const tasks::EpisodeRecord& row, const std::string& name) {
  for (const auto& [n, v] : row.measurements) {
    if (n == name) return v;
  }
  ADD_FAILURE() << "no measurement " << name;
  return std::nan("");
}

// Runs episodes 0..episode of `job` twice, the second time with a recorder on the last one, and
// returns its replay after checking that both runs gave the same rows.
io::Replay RecordLast(const ExperimentSpec& experiment, const JobSpec& job, std::int64_t episode,
                      tasks::EpisodeRecord& row) {
  const std::unique_ptr<Job> plain = MakeJob(job, experiment, {});
  const std::unique_ptr<Job> watched = MakeJob(job, experiment, {});
  ReplayRecorder recorder(WorldFor(job, experiment));
  for (std::int64_t e = 0; e <= episode; ++e) {
    if (e == episode) watched->SetObserver(&recorder);
    const tasks::EpisodeRecord a = plain->RunEpisode(e), b = watched->RunEpisode(e);
    EXPECT_EQ(RowDifference(a, b), "") << job.id << " episode " << e;
    EXPECT_EQ(a.measurements.size(), b.measurements.size());
    for (std::size_t m = 0; m < std::min(a.measurements.size(), b.measurements.size()); ++m) {
      // Bit for bit (NaN, e.g. a mean of nothing, equals NaN here).
      EXPECT_EQ(a.measurements[m].first, b.measurements[m].first);
      EXPECT_EQ(std::memcmp(&a.measurements[m].second, &b.measurements[m].second, sizeof(double)),
                0)
          << job.id << " episode " << e << " " << a.measurements[m].first;
    }
    row = b;
  }
  watched->SetObserver(nullptr);
  return recorder.Take();
}

TEST(ReplayRecorder, HeadTestEpisodeHasEveryStepDecisionAndFilter) {
  const ExperimentSpec experiment =
      Experiment("head",
                 "[run]\nseed = 3\nseeds = 1\n[head]\nenabled = true\nagents = rl\norder = "
                 "6\nsoccer_episodes = 1\n"
                 "soccer_decisions = 3\nfixed_episodes = 1\nfixed_decisions = 3\ntest_positions = "
                 "1\ntest_decisions = 6\n");
  const JobSpec* job = experiment.FindJob("head-rl-s00");
  ASSERT_NE(job, nullptr);
  tasks::EpisodeRecord row;
  const io::Replay replay =
      RecordLast(experiment, *job, 2, row);  // the kidnapped-robot test episode
  ASSERT_NO_THROW(io::CheckReplay(replay));
  EXPECT_EQ(static_cast<double>(replay.frames()), Measurement(row, "physics_steps_count") + 1.0);
  EXPECT_NEAR(replay.time_s.back(), row.sim_seconds, 1e-9);
  EXPECT_EQ(replay.ball.back(),
            Vec2(Measurement(row, "ball_final_x_m"), Measurement(row, "ball_final_y_m")));
  ASSERT_EQ(replay.robots.size(), 1u);  // head-task worlds hold the humanoid alone by default
  const io::ReplayRobot& humanoid = replay.robots[0];
  EXPECT_EQ(humanoid.kind, "humanoid");
  ASSERT_EQ(humanoid.pan_rad.size(), replay.frames());
  EXPECT_NE(*std::min_element(humanoid.pan_rad.begin(), humanoid.pan_rad.end()),
            *std::max_element(humanoid.pan_rad.begin(), humanoid.pan_rad.end()))
      << "the head never turned";
  EXPECT_GT(humanoid.camera_frames.size(), 6u);
  bool pose = false, ball = false;
  for (const io::ReplayFilter& f : humanoid.filters) {
    pose = pose || (f.kind == "pose" && !f.samples.empty());
    ball = ball || (f.kind == "ball" && !f.samples.empty());
  }
  EXPECT_TRUE(pose);
  EXPECT_TRUE(ball);
  ASSERT_EQ(replay.decisions.size(), 1u);
  const io::ReplayDecisions& d = replay.decisions[0];
  EXPECT_EQ(d.robot, 0);
  ASSERT_EQ(static_cast<std::int64_t>(d.frames.size()), row.decisions);
  ASSERT_EQ(d.allowed.size(), d.frames.size());
  EXPECT_EQ(d.frames.front(), 0) << "the first decision is taken at the start";
  for (std::size_t k = 1; k < d.frames.size(); ++k)
    EXPECT_GT(d.frames[k], d.frames[k - 1]) << "decisions take time";
  double rewards = 0.0;
  for (std::size_t k = 0; k < d.frames.size(); ++k) {
    EXPECT_TRUE(d.allowed[k][static_cast<std::size_t>(d.action[k])])
        << "decision " << k << " chose a masked action";
    rewards += d.reward[k];
  }
  EXPECT_NEAR(rewards, row.return_value, 1e-9 * std::max(1.0, std::abs(row.return_value)));
  EXPECT_EQ(d.reward.back(), row.final_reward);
  EXPECT_EQ(d.q.size(), d.frames.size()) << "the RL agent's Q-values";
  // The kidnap is the start (the robot stands at the test position, lost); each relocalisation
  // (the grid's hand-off) is an event of its own.
  int relocalised = 0, kidnapped = 0, lost = 0;
  for (const io::ReplayEvent& e : replay.events) {
    relocalised += e.kind == "relocalised" ? 1 : 0;
    lost += e.kind == "lost" && e.frame == 0 ? 1 : 0;
    if (e.kind != "kidnapped") continue;
    ++kidnapped;
    EXPECT_EQ(e.frame, 0);
    EXPECT_EQ(e.robot, 0);
    EXPECT_EQ(e.text, "kidnapped to test position 0");
  }
  EXPECT_EQ(kidnapped, 1);
  EXPECT_EQ(lost, 1);
  const double handoffs = Measurement(row, "relocalisations_count");
  EXPECT_GT(handoffs, 0.0);
  EXPECT_EQ(relocalised, handoffs);
  EXPECT_NE(io::ReplayJson(replay).find("\"decisions\""), std::string::npos);
}

TEST(ReplayRecorder, DribbleEpisodeEndsWhereTheBallEnded) {
  const ExperimentSpec experiment = Experiment(
      "dribble",
      "[run]\nseed = 5\nseeds = 1\n[dribble]\nenabled = true\nagents = fsm\nexpert_episodes = 1\n"
      "eval_episodes = 1\nepisodes = 1\nblock = 1\nepisode_seconds = 8\n");
  const JobSpec* job = experiment.FindJob("dribble-fsm-s00");
  ASSERT_NE(job, nullptr);
  tasks::EpisodeRecord row;
  const io::Replay replay = RecordLast(experiment, *job, 1, row);
  ASSERT_NO_THROW(io::CheckReplay(replay));
  EXPECT_EQ(static_cast<std::int64_t>(replay.frames()), std::llround(row.sim_seconds * 240.0) + 1);
  const Vec2 goal_b(experiment.world->field.length_m / 2.0, 0.0);
  EXPECT_NEAR((replay.ball.back() - goal_b).norm(), Measurement(row, "final_ball_goal_m"), 1e-9);
  EXPECT_EQ(replay.ball.back(),
            Vec2(Measurement(row, "ball_final_x_m"), Measurement(row, "ball_final_y_m")));
  // By vision the robot keeps a memory of sightings, no filter: means only, from its start pose.
  const io::ReplayRobot& robot = replay.robots[0];
  const auto named = [&](const std::string& name) -> const io::ReplayFilter* {
    for (const io::ReplayFilter& f : robot.filters)
      if (f.name == name) return &f;
    ADD_FAILURE() << "no " << name;
    return nullptr;
  };
  ASSERT_EQ(robot.filters.size(), 3u);
  const io::ReplayFilter* dead = named("dead reckoning");
  const io::ReplayFilter* ball = named("ball memory");
  const io::ReplayFilter* goal = named("goal B memory");
  ASSERT_TRUE(dead && ball && goal);
  EXPECT_EQ(goal->kind, "goal");
  for (const io::ReplayFilter& f : robot.filters) {
    ASSERT_FALSE(f.samples.empty()) << f.name;
    for (const io::ReplayEstimate& e : f.samples) EXPECT_TRUE(std::isnan(e.cov_xx)) << f.name;
  }
  const io::ReplayEstimate& start = dead->samples.front();
  EXPECT_EQ(start.frame, 0);
  // The true pose settles by 1e-8 m while the world starts.
  EXPECT_NEAR(start.x_m, robot.poses[0].x, 1e-6) << "dead reckoning starts at the start pose";
  EXPECT_NEAR(start.y_m, robot.poses[0].y, 1e-6);
  // Remembered points were seen: mostly near the truth (the ball where it was, goal B's centre).
  const auto mostly_near = [&](const io::ReplayFilter& f, const auto& truth_at) {
    int near = 0, remembered = 0;
    for (const io::ReplayEstimate& e : f.samples) {
      if (!e.valid) continue;
      ++remembered;
      near += (Vec2(e.x_m, e.y_m) - truth_at(e.frame)).norm() < 0.5 ? 1 : 0;
    }
    EXPECT_GT(remembered, 0) << f.name;
    EXPECT_GT(near, remembered / 2) << f.name << ": " << near << " of " << remembered << " near";
  };
  mostly_near(*ball, [&](std::int64_t f) { return replay.ball[static_cast<std::size_t>(f)]; });
  mostly_near(*goal, [&](std::int64_t) { return goal_b; });
  ASSERT_EQ(replay.decisions.size(), 1u);
  EXPECT_EQ(static_cast<std::int64_t>(replay.decisions[0].frames.size()), row.decisions);
  // The FSM expert's Q-table learns from its own play (the learners' expert values).
  EXPECT_EQ(replay.decisions[0].q.size(), replay.decisions[0].frames.size());
  int goals = 0;
  for (const io::ReplayEvent& e : replay.events) goals += e.kind == "goal" ? 1 : 0;
  EXPECT_EQ(goals, row.goals);
  EXPECT_FALSE(replay.robots[0].camera_frames.empty());
}

TEST(ReplayRecorder, ScriptedRobotsDecideWhereToWalk) {
  const ExperimentSpec experiment =
      Experiment("scripted",
                 "[run]\nseed = 2\nseeds = 1\n[scripted]\nenabled = true\nagents = chase\n"
                 "episodes = 1\nepisode_seconds = 2\n");
  const JobSpec* job = experiment.FindJob("scripted-chase-s00");
  ASSERT_NE(job, nullptr);
  tasks::EpisodeRecord row;
  const io::Replay replay = RecordLast(experiment, *job, 0, row);
  ASSERT_NO_THROW(io::CheckReplay(replay));
  ASSERT_EQ(replay.decisions.size(), replay.robots.size()) << "every robot decides";
  for (const io::ReplayDecisions& d : replay.decisions) {
    EXPECT_TRUE(d.actions.empty());
    EXPECT_EQ(d.value_names, (std::vector<std::string>{"target_x_m", "target_y_m"}));
    ASSERT_EQ(static_cast<std::int64_t>(d.values.size()), row.decisions);
    ASSERT_EQ(d.frames.size(), d.values.size());
    // Chase walks at the ball's true position when it decides.
    for (std::size_t k = 0; k < d.values.size(); ++k) {
      const Vec2 ball = replay.ball[static_cast<std::size_t>(d.frames[k])];
      EXPECT_EQ(Vec2(d.values[k][0], d.values[k][1]), ball) << "decision " << k;
    }
  }
  // The JSON holds them as values, and the H5 file keeps them.
  const nlohmann::json page = nlohmann::json::parse(io::ReplayJson(replay));
  EXPECT_EQ(page["decisions"][0]["value_names"][1], "target_y_m");
  EXPECT_EQ(page["decisions"][0]["values"].size(), static_cast<std::size_t>(row.decisions));
}

TEST(ReplayRecorder, TakingWithoutAnEpisodeIsAnError) {
  ReplayRecorder recorder(std::make_shared<const sim::WorldSpec>());
  EXPECT_THROW(recorder.Take(), InternalError);
}

}  // namespace
}  // namespace headstart::farm
