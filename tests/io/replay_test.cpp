#include "io/replay.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "core/error.hpp"

namespace headstart::io {
namespace {

namespace fs = std::filesystem;

// Three frames, two robots (one with a head, camera frames, two filters; one with a grid), an
// event and two decisions.
Replay SmallReplay() {
  Replay r;
  r.title = "test replay";
  r.meta = {{"job", "dribble-fsm-s00"}, {"episode", "3"}};
  r.result = {{"return", 1.0}, {"decisions", 2.0}};
  r.camera_period_s = 1.0 / 30.0;
  r.time_s = {0.0, 1.0 / 240.0, 2.0 / 240.0};
  r.ball = {Vec2(0.1, 0.2), Vec2(0.1005, 0.2), Vec2(-2.9994, -0.0006)};
  ReplayRobot a;
  a.name = "humanoid";
  a.kind = "humanoid";
  a.camera = ReplayCamera{1.0, 0.8, 6.0, 0.42, 0.05, 0.0};
  a.poses = {{-1.0, 0.5, 0.25}, {-0.999, 0.5, 0.26}, {-0.998, 0.5, -3.1}};
  a.pan_rad = {0.0, 0.1, 0.2};
  a.tilt_rad = {0.3, 0.3, 0.31};
  a.camera_frames = {{0, {{4, 1.25, -0.5, true, false}, {0, 2.0, 1.0, false, false}}, {2}},
                     {2, {{5, 3.0, 0.1, true, true}}, {}}};
  a.filters = {{"pose filter", "pose", {{0, -1.0, 0.5, 0.2, 0.04, 0.01, 0.09, 0.01, true}}},
               {"ball filter",
                "ball",
                {{0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, false},
                 {1, 0.1, 0.2, 0.0, 0.01, -0.02, 0.16, 0.0, true}}}};
  ReplayRobot b;
  b.name = "robosapien";
  b.kind = "robosapien";
  b.poses = {{1, 1, 3.14}, {1, 1, 3.14}, {1, 1, 3.14}};
  ReplayGrid grid;
  grid.x0_m = -0.4;
  grid.y0_m = -0.2;
  grid.cell_m = 0.2;
  grid.nx = 2;
  grid.ny = 2;
  grid.frames = {0};
  grid.belief = {{0.0f, 0.5f, 0.25f, 1.0f}};
  b.grid = grid;
  r.robots = {a, b};
  r.events = {{1, 0, "filter_reset", "lost"}, {2, -1, "goal", ""}};
  ReplayDecisions d;
  d.robot = 0;
  d.actions = {"walk", "turn"};
  d.frames = {0, 2};
  d.action = {1, 0};
  d.allowed = {{true, true}, {true, false}};
  d.reward = {0.0, 1.0};
  d.q = {{0.123456789, -1.5}, {2.0, NAN}};
  d.extras = {{"1-lambda", {0.9, 0.8}}};
  r.decisions = {d};
  return r;
}

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("headstart_replay_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(Replay, JsonHoldsEveryLayerInMillimetresAndMilliradians) {
  const nlohmann::json j = nlohmann::json::parse(ReplayJson(SmallReplay()));
  EXPECT_EQ(j["format"], "headstart-replay");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["frame_count"], 3);
  EXPECT_DOUBLE_EQ(j["time_ms"][1].get<double>(), 4.167);
  EXPECT_EQ(j["ball"]["x_mm"][2], -2999);
  EXPECT_EQ(j["ball"]["y_mm"][2], -1);
  const auto& robot = j["robots"][0];
  EXPECT_EQ(robot["pose"]["phi_mrad"][2], -3100);
  EXPECT_EQ(robot["head"]["tilt_mrad"][2], 310);
  EXPECT_EQ(robot["camera"]["hfov_rad"], 1.0);
  // object, range mm, bearing mrad, flags (1 side known, 2 false positive)
  EXPECT_EQ(robot["camera_frames"]["detections"][0][0], nlohmann::json({4, 1250, -500, 1}));
  EXPECT_EQ(robot["camera_frames"]["detections"][0][1][3], 0);
  EXPECT_EQ(robot["camera_frames"]["detections"][1][0][3], 3);
  EXPECT_EQ(robot["camera_frames"]["occluded"][0], nlohmann::json({2}));
  const auto& pose = robot["filters"][0];
  EXPECT_EQ(pose["sx_mm"][0], 200);
  EXPECT_EQ(pose["sy_mm"][0], 300);
  EXPECT_EQ(pose["rho_milli"][0], 167);  // 0.01 / (0.2 * 0.3)
  EXPECT_EQ(pose["sphi_mrad"][0], 100);
  EXPECT_FALSE(pose.contains("valid"));
  EXPECT_EQ(robot["filters"][1]["valid"], nlohmann::json({0, 1}));
  EXPECT_FALSE(robot["filters"][1].contains("phi_mrad"));
  EXPECT_FALSE(j["robots"][1].contains("head"));
  // 0, 0.5, 0.25, 1 scaled to 255: bytes 0, 128, 64, 255 -> base64 "AIBA/w=="
  EXPECT_EQ(j["robots"][1]["grid"]["p"][0], "AIBA/w==");
  const auto& d = j["decisions"][0];
  EXPECT_EQ(d["allowed"][1], nlohmann::json({1, 0}));
  EXPECT_DOUBLE_EQ(d["q"][0][0].get<double>(), 0.12346);
  EXPECT_TRUE(d["q"][1][1].is_null());
  EXPECT_DOUBLE_EQ(d["extras"]["1-lambda"][1].get<double>(), 0.8);
  EXPECT_EQ(j["events"][0]["kind"], "filter_reset");
}

TEST(Replay, HtmlEmbedsTheDataAndNeedsNoNetwork) {
  Replay r = SmallReplay();
  r.title = "a </script> in a title";
  const std::string page = ReplayHtml(r);
  EXPECT_EQ(page.find("/*HEADSTART_REPLAY_DATA*/"), std::string::npos);
  EXPECT_NE(page.find("\"format\":\"headstart-replay\""), std::string::npos);
  EXPECT_NE(page.find("a <\\/script> in a title"), std::string::npos);
  EXPECT_EQ(page.find("a </script>"), std::string::npos);
  for (const char* remote : {"http://", "https://", "src=\"//"}) {
    EXPECT_EQ(page.find(remote), std::string::npos) << remote;
  }
}

TEST(Replay, H5RoundTripKeepsEveryValue) {
  const fs::path dir = TempDir("h5");
  const std::string path = (dir / "replay.h5").string();
  const Replay r = SmallReplay();
  WriteReplayH5(path, r);
  const Replay back = ReadReplayH5(path);
  EXPECT_EQ(back.title, r.title);
  EXPECT_EQ(back.meta.size(), r.meta.size());
  EXPECT_EQ(back.time_s, r.time_s);
  ASSERT_EQ(back.ball.size(), 3u);
  EXPECT_EQ(back.ball[2], r.ball[2]);
  ASSERT_EQ(back.robots.size(), 2u);
  const ReplayRobot& a = back.robots[0];
  EXPECT_EQ(a.poses[2].phi, -3.1);
  EXPECT_EQ(a.tilt_rad, r.robots[0].tilt_rad);
  ASSERT_TRUE(a.camera.has_value());
  EXPECT_EQ(a.camera->forward_m, 0.05);
  ASSERT_EQ(a.camera_frames.size(), 2u);
  EXPECT_EQ(a.camera_frames[0].detections.size(), 2u);
  EXPECT_FALSE(a.camera_frames[0].detections[1].side_known);
  EXPECT_TRUE(a.camera_frames[1].detections[0].false_positive);
  EXPECT_EQ(a.camera_frames[0].occluded, std::vector<int>({2}));
  ASSERT_EQ(a.filters.size(), 2u);
  EXPECT_EQ(a.filters[1].name, "ball filter");
  EXPECT_FALSE(a.filters[1].samples[0].valid);
  EXPECT_EQ(a.filters[1].samples[1].cov_xy, -0.02);
  EXPECT_FALSE(back.robots[1].camera.has_value());
  EXPECT_TRUE(back.robots[1].pan_rad.empty());
  ASSERT_TRUE(back.robots[1].grid.has_value());
  EXPECT_EQ(back.robots[1].grid->belief[0][3], 1.0f);
  ASSERT_EQ(back.events.size(), 2u);
  EXPECT_EQ(back.events[1].robot, -1);
  EXPECT_EQ(back.events[0].text, "lost");
  ASSERT_EQ(back.decisions.size(), 1u);
  const ReplayDecisions& d = back.decisions[0];
  EXPECT_EQ(d.actions, r.decisions[0].actions);
  EXPECT_EQ(d.action, r.decisions[0].action);
  EXPECT_EQ(d.allowed, r.decisions[0].allowed);
  EXPECT_EQ(d.q[0][0], 0.123456789);
  EXPECT_TRUE(std::isnan(d.q[1][1]));
  ASSERT_EQ(d.extras.size(), 1u);
  EXPECT_EQ(d.extras[0].first, "1-lambda");
  fs::remove_all(dir);
}

// A memory without covariance (NaN) and continuous decisions, as dribbling by vision and scripted
// play record them.
Replay MemoryReplay() {
  Replay r = SmallReplay();
  const double nan = std::nan("");
  r.robots[1].filters = {{"dead reckoning", "pose", {{0, 1.0, 1.1, 3.0, nan, nan, nan, nan, true}}},
                         {"goal B memory",
                          "goal",
                          {{0, nan, nan, 0.0, nan, nan, nan, nan, false},
                           {2, 3.0, 0.1, 0.0, nan, nan, nan, nan, true}}}};
  ReplayDecisions d;
  d.robot = 1;
  d.value_names = {"target_x_m", "target_y_m"};
  d.frames = {0, 1};
  d.values = {{0.5, -0.25}, {1.0, 2.0}};
  d.reward = {0.0, 0.0};
  r.decisions.push_back(d);
  return r;
}

TEST(Replay, MemoriesAndContinuousDecisionsInJsonAndH5) {
  const Replay r = MemoryReplay();
  const nlohmann::json j = nlohmann::json::parse(ReplayJson(r));
  const nlohmann::json& dead = j["robots"][1]["filters"][0];
  EXPECT_EQ(dead["x_mm"][0], 1000);
  EXPECT_TRUE(dead["sx_mm"][0].is_null()) << "no covariance: no sigma";
  EXPECT_TRUE(dead["sphi_mrad"][0].is_null());
  const nlohmann::json& goal = j["robots"][1]["filters"][1];
  EXPECT_EQ(goal["kind"], "goal");
  EXPECT_EQ(goal["valid"], nlohmann::json::array({0, 1}));
  const nlohmann::json& d = j["decisions"][1];
  EXPECT_EQ(d["value_names"], nlohmann::json::array({"target_x_m", "target_y_m"}));
  EXPECT_EQ(d["values"][1][1], 2.0);
  EXPECT_TRUE(d["action"].empty());

  const fs::path dir = TempDir("memory");
  const std::string path = (dir / "replay.h5").string();
  WriteReplayH5(path, r);
  const Replay back = ReadReplayH5(path);
  ASSERT_EQ(back.robots[1].filters.size(), 2u);
  EXPECT_TRUE(std::isnan(back.robots[1].filters[0].samples[0].cov_phiphi));
  EXPECT_EQ(back.robots[1].filters[1].kind, "goal");
  ASSERT_EQ(back.decisions.size(), 2u);
  EXPECT_TRUE(back.decisions[1].actions.empty());
  EXPECT_TRUE(back.decisions[1].action.empty());
  EXPECT_EQ(back.decisions[1].value_names, r.decisions[1].value_names);
  EXPECT_EQ(back.decisions[1].values, r.decisions[1].values);
  EXPECT_EQ(back.decisions[0].action, r.decisions[0].action) << "discrete ones as before";
  fs::remove_all(dir);

  Replay bad = MemoryReplay();
  bad.decisions[1].values.pop_back();
  EXPECT_THROW(ReplayJson(bad), InternalError);
  bad = MemoryReplay();
  bad.decisions[1].value_names.clear();
  EXPECT_THROW(ReplayJson(bad), InternalError) << "no action names at all";
  bad = MemoryReplay();
  bad.robots[1].filters[1].kind = "post";
  EXPECT_THROW(ReplayJson(bad), InternalError);
}

TEST(Replay, InconsistentPartsAreRefused) {
  Replay r = SmallReplay();
  r.robots[0].poses.pop_back();
  EXPECT_THROW(ReplayJson(r), InternalError);
  r = SmallReplay();
  r.decisions[0].frames = {2, 0};
  EXPECT_THROW(ReplayJson(r), InternalError);
  r = SmallReplay();
  r.robots[0].camera_frames[1].frame = 3;
  EXPECT_THROW(ReplayJson(r), InternalError);
  r = SmallReplay();
  r.decisions[0].action[0] = 2;
  EXPECT_THROW(ReplayJson(r), InternalError);
}

TEST(Replay, ReadingAnotherFileIsAnInputError) {
  const fs::path dir = TempDir("bad");
  EXPECT_THROW(ReadReplayH5((dir / "missing.h5").string()), InputError);
  fs::remove_all(dir);
}

TEST(Replay, WritesReplaceAtomicallyAndNameTheFolder) {
  const fs::path dir = TempDir("write");
  const std::string page = (dir / "episode.html").string();
  WriteReplayHtml(page, SmallReplay());
  EXPECT_GT(fs::file_size(page), 1000u);
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_EQ(entry.path().filename(), "episode.html") << "left a temporary file";
  }
  EXPECT_THROW(WriteReplayHtml((dir / "no_such_folder" / "x.html").string(), SmallReplay()),
               InputError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace headstart::io
