// Demonstrations outside a run: the header a config gives, the CSV import's encoding and action
// check, the scripted driver's recording (valid, deterministic, consistent with the task), and the
// demonstrations expert (offline Q-learning over the file's transitions, chat = visit counts,
// errors naming the key and the file).

#include "farm/demos.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "farm/demos_expert.hpp"
#include "farm/dribble_config.hpp"
#include "farm/experiment.hpp"
#include "io/config.hpp"
#include "tasks/dribble.hpp"

namespace headstart::farm {
namespace {

namespace fs = std::filesystem;

class DemosTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("headstart_farm_demos_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  io::Config Load(const std::string& text, const std::vector<std::string>& sets = {}) {
    const std::string ini = Path("c.ini");
    std::ofstream(ini) << text;
    return io::LoadConfig(ExperimentSchema(), {ini}, sets);
  }
  fs::path dir_;
};

const std::string kConfig =
    "[run]\nseed = 5\n[dribble]\nenabled = true\nagents = imitative\nexpert = demos\n"
    "starts = easy\nepisode_seconds = 6\ngamma = 0.9\n";

TEST_F(DemosTest, HeaderDescribesTheConfigsEncodingAndActions) {
  const io::Config c = Load(kConfig);
  const io::DemoHeader h = DemoHeaderFor(c, "import");
  const tasks::DribbleSpec spec = DribbleSpecFromConfig(c);
  EXPECT_EQ(h.encoding, tasks::DribbleEncoding(spec).Text());
  EXPECT_EQ(h.states, tasks::DribbleEncoding(spec).states());
  EXPECT_EQ(h.actions, tasks::DribbleActionNames(spec));
  EXPECT_EQ(h.robot, "robosapien");
  EXPECT_EQ(h.source, "import");
  EXPECT_EQ(h.config, c.ToIni());
  // A sweep that changes the encoding is refused; one that does not (beta) is fine.
  EXPECT_NO_THROW(DemoHeaderFor(Load(kConfig + "[sweep]\ndribble.beta = 0.25, 1\n"), "import"));
  try {
    DemoHeaderFor(Load(kConfig + "[sweep]\ndribble.actions = primitive, macro\n"), "import");
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("[sweep] dribble.actions = macro"), std::string::npos)
        << e.what();
  }
}

TEST_F(DemosTest, ImportEncodesObservationsAndRefusesUnknownActions) {
  const io::Config c = Load(kConfig);
  const tasks::DribbleEncoding encoding(DribbleSpecFromConfig(c));
  const double nan = std::nan("");
  io::DemoCsvEpisode in;
  in.label = 4;
  in.decisions.push_back({2, {0.5, 0.1, 2.0, -0.3}, "walk_fast", 0.0, false, false});
  in.decisions.push_back({3, {nan, nan, 2.0, -0.3}, "turn_left", 1.0, true, false});
  in.goal = true;
  const io::DemoFile demos = ImportDemos(c, "log.csv", {in});
  ASSERT_EQ(demos.episodes.size(), 1u);
  const io::DemoEpisode& e = demos.episodes[0];
  tasks::DribbleObservation seen;
  seen.ball_range_m = 0.5;
  seen.ball_bearing_rad = 0.1;
  seen.goal_range_m = 2.0;
  seen.goal_bearing_rad = -0.3;
  tasks::DribbleObservation lost = seen;
  lost.ball_range_m = lost.ball_bearing_rad = nan;
  EXPECT_EQ(e.state, (std::vector<std::int64_t>{encoding.Encode(seen), encoding.Encode(lost)}));
  EXPECT_NE(e.state[0], e.state[1]);
  EXPECT_EQ(e.action, (std::vector<std::int64_t>{1, 2}));  // walk_fast, turn_left
  EXPECT_EQ(e.goals, 1);
  EXPECT_EQ(e.final_state, e.state.back());  // no final observation row
  EXPECT_EQ(e.run_seed, -1);
  EXPECT_EQ(e.pacing, "import");
  EXPECT_EQ(demos.header.source, "import");
  in.final_observation = std::array<double, 4>{0.5, 0.1, 2.0, -0.3};
  EXPECT_EQ(ImportDemos(c, "log.csv", {in}).episodes[0].final_state, encoding.Encode(seen));
  in.decisions[1].action = "kick";
  try {
    ImportDemos(c, "log.csv", {in});
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("log.csv:3: column action: 'kick' is not an action"),
              std::string::npos)
        << error.what();
  }
}

TEST_F(DemosTest, ScriptedRecordingIsValidDeterministicAndReplaysTheTask) {
  const io::Config c = Load(kConfig);
  ScriptedDemoOptions options;
  options.episodes = 3;
  const io::DemoFile a = RecordScriptedDemos(c, options);
  ASSERT_EQ(a.episodes.size(), 3u);
  const std::string path = Path("demos.h5");
  io::WriteDemoFile(path, a);  // validates
  const io::DemoFile b = io::ReadDemoFile(path);
  ASSERT_EQ(b.episodes.size(), 3u);
  const tasks::DribbleEncoding encoding(DribbleSpecFromConfig(c));
  for (std::size_t i = 0; i < 3; ++i) {
    const io::DemoEpisode& e = b.episodes[i];
    EXPECT_EQ(e.run_seed, 5);
    EXPECT_EQ(e.episode, static_cast<std::int64_t>(i));
    EXPECT_EQ(e.pacing, "scripted");
    EXPECT_EQ(e.terminal.back() + e.truncated.back(), 1) << "an episode ends one way";
    // Every state is the encoding of the observation recorded with it.
    for (std::size_t r = 0; r < e.decisions(); ++r) {
      tasks::DribbleObservation o;
      o.ball_range_m = e.observation[r][0];
      o.ball_bearing_rad = e.observation[r][1];
      o.goal_range_m = e.observation[r][2];
      o.goal_bearing_rad = e.observation[r][3];
      EXPECT_EQ(e.state[r], encoding.Encode(o)) << i << " " << r;
    }
  }
  // The same config and options give the same decisions.
  const io::DemoFile again = RecordScriptedDemos(c, options);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(again.episodes[i].action, a.episodes[i].action);
    EXPECT_EQ(again.episodes[i].state, a.episodes[i].state);
    EXPECT_EQ(again.episodes[i].reward, a.episodes[i].reward);
  }
  options.driver = "joystick";
  EXPECT_THROW(RecordScriptedDemos(c, options), InputError);
}

TEST_F(DemosTest, ExpertIsOfflineQLearningOverTheFilesTransitions) {
  const io::Config c = Load(kConfig);
  const tasks::DribbleEncoding encoding(DribbleSpecFromConfig(c));
  const std::vector<std::string> actions = tasks::DribbleActionNames(DribbleSpecFromConfig(c));
  // Two episodes on states 3 -> 7 -> 9: one scores, one is truncated into final_state 3.
  io::DemoFile demos;
  demos.header = DemoHeaderFor(c, "import");
  const auto episode = [](std::vector<std::int64_t> states, std::vector<std::int64_t> acts,
                          std::vector<double> rewards, bool goal, std::int64_t final_state) {
    io::DemoEpisode e;
    e.pacing = "import";
    e.goals = goal ? 1 : 0;
    e.final_state = final_state;
    e.wall_time_utc = "2026-12-16T19:00:00Z";
    for (std::size_t i = 0; i < states.size(); ++i) {
      e.observation.push_back({1.0, 0.0, 2.0, 0.0});
      e.state.push_back(states[i]);
      e.action.push_back(acts[i]);
      e.reward.push_back(rewards[i]);
      e.terminal.push_back(goal && i + 1 == states.size());
      e.truncated.push_back(!goal && i + 1 == states.size());
    }
    return e;
  };
  demos.episodes.push_back(episode({3, 7, 9}, {1, 1, 0}, {0.0, 0.0, 1.0}, true, 9));
  demos.episodes.push_back(episode({3, 7}, {2, 1}, {0.0, 0.5}, false, 3));
  const std::string path = Path("expert.h5");
  io::WriteDemoFile(path, demos);
  const DemosExpert expert =
      DemosExpertFromConfig(Load(kConfig, {"dribble.expert_file=" + path}), encoding, actions);
  // gamma 0.9: Q(9,0) = 1; Q(7,1) = mean(0 + 0.9 Q(9,0), 0.5 + 0.9 V(3)); Q(3,1) = 0.9 V(7);
  // Q(3,2) = 0.9 V(7); V(3) = max(Q(3,1), Q(3,2)), V(7) = Q(7,1): the fixed point of
  // Q71 = (0.9 + 0.5 + 0.81 Q71) / 2, Q71 = 1.4 / 1.19.
  const double q71 = 1.4 / 1.19;
  const learn::ExpertSnapshot& s = *expert.snapshot;
  EXPECT_NEAR(s.Value(9, 0), 1.0, 1e-8);
  EXPECT_NEAR(s.Value(7, 1), q71, 1e-8);
  EXPECT_NEAR(s.Value(3, 1), 0.9 * q71, 1e-8);
  EXPECT_NEAR(s.Value(3, 2), 0.9 * q71, 1e-8);
  EXPECT_EQ(s.Value(3, 0), 0.0);  // never demonstrated
  EXPECT_EQ(s.StateVisits(3), 2);
  EXPECT_EQ(s.StateVisits(7), 2);
  EXPECT_EQ(s.StateVisits(9), 1);
  EXPECT_EQ(s.StateVisits(0), 0);
  EXPECT_EQ(expert.goal_rate, 0.5);
  EXPECT_EQ(expert.episodes, 2);
  EXPECT_GT(expert.sweeps, 1);
  // Another encoding, action set or state count: an InputError naming the key and the file.
  const std::vector<std::string> learner_sets[] = {{"dribble.ball_distance_edges=0,0.5,20"},
                                                   {"dribble.actions=macro"}};
  for (const auto& sets : learner_sets) {
    std::vector<std::string> all = sets;
    all.push_back("dribble.expert_file=" + path);
    const io::Config other = Load(kConfig, all);
    const tasks::DribbleSpec spec = DribbleSpecFromConfig(other);
    try {
      DemosExpertFromConfig(other, tasks::DribbleEncoding(spec), tasks::DribbleActionNames(spec));
      ADD_FAILURE() << "expected InputError for " << sets[0];
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find("dribble.expert_file = " + path), std::string::npos) << message;
      EXPECT_NE(message.find(sets[0].find("actions") != std::string::npos ? "attribute actions"
                                                                          : "attribute encoding"),
                std::string::npos)
          << message;
    }
  }
  EXPECT_THROW(DemosExpertFromConfig(Load(kConfig), encoding, actions), InputError);  // no file
}

TEST(DemoTransitionsTest, ChainRowsAndBootstrapTruncations) {
  io::DemoFile demos;
  io::DemoEpisode e;
  e.state = {4, 5, 6};
  e.action = {0, 1, 2};
  e.reward = {0.0, 0.5, 1.0};
  e.terminal = {0, 0, 0};
  e.truncated = {0, 0, 1};
  e.final_state = 8;
  demos.episodes.push_back(e);
  e.terminal = {0, 0, 1};
  e.truncated = {0, 0, 0};
  demos.episodes.push_back(e);
  const std::vector<learn::Transition> t = DemoTransitions(demos);
  ASSERT_EQ(t.size(), 6u);
  EXPECT_EQ(t[0].next_state, 5);
  EXPECT_EQ(t[1].next_state, 6);
  EXPECT_EQ(t[2].next_state, 8);
  EXPECT_FALSE(t[2].terminal);
  EXPECT_TRUE(t[5].terminal);
  EXPECT_EQ(t[4].reward, 0.5);
  EXPECT_EQ(t[4].action, 1);
}

}  // namespace
}  // namespace headstart::farm
