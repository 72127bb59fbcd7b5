// The teleop session without a network: keys to actions, both pacings, the end of an episode
// handed to the sink, malformed messages, and the reproduction of a recorded episode.
#include "teleop/session.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "farm/experiment.hpp"
#include "io/config.hpp"

namespace headstart::teleop {
namespace {

using nlohmann::json;

// tests/configs/teleop.ini: episodes of 2 s at 2 decisions/s, so four decisions each.
TeleopWorld World(std::vector<std::string> sets = {}) {
  sets.push_back(std::string("run.assets=") + HEADSTART_SOURCE_DIR + "/assets");
  const io::Config config =
      io::LoadConfig(farm::ExperimentSchema(),
                     {std::string(HEADSTART_SOURCE_DIR) + "/tests/configs/teleop.ini"}, sets);
  return TeleopWorldFromConfig(config);
}

std::string Key(const std::string& key, bool down = true, bool repeat = false) {
  return json{{"type", "key"}, {"key", key}, {"down", down}, {"repeat", repeat}}.dump();
}

struct Recorder {
  std::vector<io::DemoEpisode> episodes;
  EpisodeSink Sink() {
    return [this](const io::DemoEpisode& e) {
      episodes.push_back(e);
      return static_cast<std::int64_t>(episodes.size());
    };
  }
};

TeleopSession::Options Turn() {
  TeleopSession::Options options;
  options.live_replay = false;
  return options;
}

TEST(KeyBindings, OneKeyPerActionOfTheSetAndStartOver) {
  const std::vector<KeyBinding> primitive =
      KeyBindings({"walk_slow", "walk_fast", "turn_left", "turn_right", "stop"});
  ASSERT_EQ(primitive.size(), 6u);
  EXPECT_EQ(FindBinding(primitive, "w")->index, 0);
  EXPECT_EQ(FindBinding(primitive, "r")->index, 1);
  EXPECT_EQ(FindBinding(primitive, "a")->index, 2);
  EXPECT_EQ(FindBinding(primitive, "d")->index, 3);
  EXPECT_EQ(FindBinding(primitive, "s")->index, 4);
  EXPECT_EQ(FindBinding(primitive, "x")->index, -1);
  EXPECT_EQ(FindBinding(primitive, "b"), nullptr);
  const std::vector<KeyBinding> macro =
      KeyBindings({"behind_ball", "to_goal", "turn_left", "turn_right"});
  EXPECT_EQ(FindBinding(macro, "b")->index, 0);
  EXPECT_EQ(FindBinding(macro, "g")->index, 1);
  EXPECT_EQ(FindBinding(macro, "a")->index, 2);
  EXPECT_EQ(FindBinding(macro, "w"), nullptr);
  // Keys never collide with the replay viewer's own (space, arrows, , . - + ? 1-9).
  for (const KeyBinding& b : primitive) EXPECT_TRUE(b.key.size() == 1 && std::isalpha(b.key[0]));
}

TEST(TeleopWorld, IsTheFirstDribbleJobsWorldAndItsTextRebuildsIt) {
  const TeleopWorld world = World();
  EXPECT_EQ(world.job_id, "dribble-fsm-s00");
  EXPECT_EQ(world.run_seed, 5u);
  EXPECT_EQ(world.config_text.find("[sweep]"), std::string::npos);
  const TeleopWorld again = TeleopWorldFromText(world.config_text, "test");
  EXPECT_EQ(again.config_text, world.config_text);
  EXPECT_THROW(World({"dribble.enabled=false"}), InputError);
  // The config the demonstrations are recorded for: its learners read the file this session
  // makes (teleop refused to start, reading it).
  const TeleopWorld for_learners = World({"dribble.agents=qinit,imitative", "dribble.expert=demos",
                                          "dribble.expert_file=/nonexistent/demos.h5"});
  EXPECT_EQ(for_learners.job_id, "dribble-qinit-s00");
  // The stored text is loaded as it is, through no temporary file: a TMPDIR that does not exist
  // (an internal error once, then bad input naming it) is no concern of it.
  const char* tmpdir = std::getenv("TMPDIR");
  const std::string saved = tmpdir ? tmpdir : "";
  ::setenv("TMPDIR", "/nonexistent/headstart-tmp", 1);
  EXPECT_EQ(TeleopWorldFromText(world.config_text, "test").config_text, world.config_text);
  if (tmpdir) {
    ::setenv("TMPDIR", saved.c_str(), 1);
  } else {
    ::unsetenv("TMPDIR");
  }
  // A stored text that does not load names where it came from.
  try {
    (void)TeleopWorldFromText("[run]\nnosuch = 1\n", "demos.h5");
    ADD_FAILURE() << "an unknown key was accepted";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("demos.h5 (its config):2"), std::string::npos)
        << error.what();
  }
  EXPECT_THROW(ParsePacing("fast"), InputError);
}

TEST(TeleopSession, TurnPacingTakesOneDecisionPerPressAndRecordsTheEpisodeAtItsEnd) {
  Recorder sink;
  TeleopSession session(World(), Turn(), sink.Sink());
  EXPECT_EQ(session.episode(), 0);
  std::vector<json> out = session.Handle(Key("w"));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0]["type"], "state");
  EXPECT_EQ(out[0]["decision"], 1);
  // Releases and auto-repeats take no decision.
  EXPECT_TRUE(session.Handle(Key("w", false)).empty());
  EXPECT_TRUE(session.Handle(Key("w", true, true)).empty());
  EXPECT_EQ(session.decisions(), 1);
  // Ticks belong to real time.
  EXPECT_TRUE(session.Tick().empty());
  session.Handle(Key("a"));
  session.Handle(Key("r"));
  EXPECT_TRUE(sink.episodes.empty());
  out = session.Handle(Key("d"));  // the fourth decision ends the 2 s episode
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0]["type"], "episode_end");
  EXPECT_EQ(out[0]["decisions"], 4);
  EXPECT_EQ(out[0]["truncated"], true);
  EXPECT_EQ(out[0]["recorded"], true);
  EXPECT_EQ(out[1]["type"], "state");
  EXPECT_EQ(out[1]["episode"], 1);
  EXPECT_EQ(out[1]["decision"], 0);
  ASSERT_EQ(sink.episodes.size(), 1u);
  const io::DemoEpisode& e = sink.episodes[0];
  EXPECT_EQ(e.action, (std::vector<std::int64_t>{0, 2, 1, 3}));
  EXPECT_EQ(e.pacing, "turn");
  EXPECT_EQ(e.run_seed, 5);
  EXPECT_EQ(e.seed_index, 0);
  EXPECT_EQ(e.episode, 0);
  ASSERT_EQ(e.decisions(), 4u);
  EXPECT_EQ(e.truncated, (std::vector<std::uint8_t>{0, 0, 0, 1}));
  EXPECT_EQ(e.terminal, (std::vector<std::uint8_t>{0, 0, 0, 0}));
  EXPECT_EQ(e.observation.size(), 4u);
  EXPECT_EQ(session.recorded(), 1);
  EXPECT_EQ(session.episode(), 1);
  ASSERT_EQ(session.summaries().size(), 1u);
  EXPECT_EQ(session.summaries()[0].decisions, 4);
}

TEST(TeleopSession, RealTimeActsWithTheHeldKeyEveryTickAndStopsWhenReleased) {
  Recorder sink;
  TeleopSession::Options options = Turn();
  options.pacing = Pacing::kRealtime;
  options.first_episode = 7;  // a continued file
  options.recorded = 7;
  TeleopSession session(World(), options, sink.Sink());
  EXPECT_DOUBLE_EQ(session.decision_period_s(), 0.5);
  EXPECT_TRUE(session.Handle(Key("r")).empty());  // held: no decision until the tick
  EXPECT_EQ(session.decisions(), 0);
  ASSERT_EQ(session.Tick().size(), 1u);
  session.Tick();
  EXPECT_TRUE(session.Handle(Key("a", false)).empty());  // not the held key: still held
  session.Handle(Key("r", false));
  session.Tick();
  EXPECT_TRUE(sink.episodes.empty());
  session.Handle(Key("a"));
  // The page went away: nothing stays held, and its episode is dropped, so that the next page
  // starts it over rather than finishing another driver's demonstration.
  session.Disconnected();
  EXPECT_EQ(session.decisions(), 0);
  EXPECT_EQ(session.episode(), 7);
  // A page open but idle records nothing: the episode waits for its first key (it recorded an
  // episode of stops every episode_seconds).
  for (int k = 0; k < 10; ++k) EXPECT_TRUE(session.Tick().empty());
  EXPECT_EQ(session.decisions(), 0);
  EXPECT_TRUE(sink.episodes.empty());
  // Once driven, a released key is a stop the driver chose, and the clock runs on.
  session.Handle(Key("r"));
  session.Tick();
  session.Handle(Key("r", false));
  for (int k = 0; k < 3; ++k) session.Tick();
  ASSERT_EQ(sink.episodes.size(), 1u);
  EXPECT_EQ(sink.episodes[0].action, (std::vector<std::int64_t>{1, 4, 4, 4}));
  EXPECT_EQ(sink.episodes[0].pacing, "realtime");
  EXPECT_EQ(sink.episodes[0].episode, 7);
  EXPECT_EQ(session.episode(), 8);
}

TEST(TeleopSession, RealTimeWithMacroActionsWaitsForAKey) {
  Recorder sink;
  TeleopSession::Options options = Turn();
  options.pacing = Pacing::kRealtime;
  TeleopSession session(World({"dribble.actions=macro"}), options, sink.Sink());
  EXPECT_TRUE(session.Tick().empty());  // no stop in the macro set
  EXPECT_EQ(session.decisions(), 0);
  session.Handle(Key("g"));
  session.Tick();
  EXPECT_EQ(session.decisions(), 1);
}

TEST(TeleopSession, StartOverDropsTheEpisodeInProgress) {
  Recorder sink;
  TeleopSession session(World(), Turn(), sink.Sink());
  session.Handle(Key("w"));
  session.Handle(Key("w"));
  const std::vector<json> out = session.Handle(Key("x"));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0]["decision"], 0);
  EXPECT_EQ(out[0]["episode"], 0);
  for (const char* k : {"s", "s", "s", "s"}) session.Handle(Key(k));
  ASSERT_EQ(sink.episodes.size(), 1u);
  EXPECT_EQ(sink.episodes[0].action, (std::vector<std::int64_t>{4, 4, 4, 4}));
  EXPECT_EQ(sink.episodes[0].episode, 0);
}

TEST(TeleopSession, MalformedMessagesGetOneErrorEachAndChangeNothing) {
  Recorder sink;
  TeleopSession session(World(), Turn(), sink.Sink());
  for (const std::string& bad :
       {std::string("garbage"), std::string(""), std::string("[1,2]"), std::string("{\"type\":5}"),
        std::string("{\"type\":\"jump\"}"), std::string("{\"type\":\"key\"}"),
        std::string("{\"type\":\"key\",\"key\":7}"), Key("z"), Key("\xc3\xa9"),
        std::string("{\"type\":\"key\",\"key\":\"\xff\xfe\"}"),
        std::string("{\"type\":\"key\",\"key\":\"w\",\"down\":\"yes\"}"),
        std::string("{\"type\":\"key\",\"key\":\"w\"") /* truncated */,
        // A misspelt release read as the default press walked; a repeated field took its last.
        std::string("{\"type\":\"key\",\"key\":\"w\",\"dwon\":false}"),
        std::string("{\"type\":\"key\",\"key\":\"w\",\"Down\":false}"),
        std::string("{\"type\":\"key\",\"key\":\"w\",\"down\":false,\"down\":true}")}) {
    const std::vector<json> out = session.Handle(bad);
    ASSERT_EQ(out.size(), 1u) << bad;
    EXPECT_EQ(out[0]["type"], "error") << bad;
    EXPECT_FALSE(out[0]["message"].get<std::string>().empty());
    EXPECT_NO_THROW(out[0].dump());  // the message is valid UTF-8 JSON whatever the input was
  }
  EXPECT_EQ(session.decisions(), 0);
  EXPECT_TRUE(sink.episodes.empty());
}

TEST(TeleopSession, AnEpisodeTheSinkRefusesIsReportedAndTheSessionGoesOn) {
  int calls = 0;
  TeleopSession session(World(), Turn(), [&](const io::DemoEpisode&) -> std::int64_t {
    ++calls;
    throw InputError("disk full");
  });
  std::vector<json> out;
  for (const char* k : {"w", "w", "w", "w"}) out = session.Handle(Key(k));
  EXPECT_EQ(calls, 1);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0]["recorded"], false);
  EXPECT_EQ(out[1]["type"], "error");
  EXPECT_NE(out[1]["message"].get<std::string>().find("disk full"), std::string::npos);
  EXPECT_EQ(session.recorded(), 0);
  EXPECT_EQ(session.episode(), 1);
}

TEST(TeleopSession, TheLivePageGetsTheEpisodeSoFarAsAReplay) {
  Recorder sink;
  TeleopSession::Options options = Turn();
  options.live_replay = true;
  TeleopSession session(World(), options, sink.Sink());
  const json hello = session.Hello();
  EXPECT_EQ(hello["pacing"], "turn");
  EXPECT_EQ(hello["actions"].size(), 5u);
  EXPECT_EQ(hello["state"]["replay"]["format"], "headstart-replay");
  const json state = session.Handle(Key("w")).at(0);
  const json& replay = state["replay"];
  // 0.5 s of physics at 240 Hz after the start frame, and the one decision taken.
  EXPECT_EQ(replay["frame_count"], 121);
  ASSERT_EQ(replay["decisions"].size(), 1u);
  EXPECT_EQ(replay["decisions"][0]["action"], json::array({0}));
}

TEST(ReproduceDemoEpisode, ARecordedEpisodeReproducesAndATamperedOneDoesNot) {
  Recorder sink;
  const TeleopWorld world = World();
  TeleopSession session(world, Turn(), sink.Sink());
  for (const char* k : {"w", "r", "r", "a"}) session.Handle(Key(k));
  ASSERT_EQ(sink.episodes.size(), 1u);
  const io::DemoEpisode& demo = sink.episodes[0];
  // From the stored text, as a reader of demos.h5 rebuilds it.
  const TeleopWorld stored = TeleopWorldFromText(world.config_text, "test");
  const Reproduction ok = ReproduceDemoEpisode(stored, demo, true);
  EXPECT_EQ(ok.difference, "");
  ASSERT_TRUE(ok.replay.has_value());
  EXPECT_EQ(ok.replay->decisions.at(0).action, (std::vector<int>{0, 1, 1, 2}));

  io::DemoEpisode action = demo;
  action.action[1] = 2;  // turn_left instead of walk_fast: the later rows differ
  EXPECT_NE(ReproduceDemoEpisode(stored, action).difference, "");
  io::DemoEpisode reward = demo;
  reward.reward[2] += 1e-12;
  EXPECT_NE(ReproduceDemoEpisode(stored, reward).difference.find("reward"), std::string::npos);
  io::DemoEpisode state = demo;
  state.state[0] = (state.state[0] + 1) % 10;
  EXPECT_NE(ReproduceDemoEpisode(stored, state).difference.find("state"), std::string::npos);
  io::DemoEpisode shorter = demo;
  shorter.action.pop_back();
  shorter.observation.pop_back();
  shorter.state.pop_back();
  shorter.reward.pop_back();
  shorter.terminal.pop_back();
  shorter.truncated.pop_back();
  EXPECT_NE(ReproduceDemoEpisode(stored, shorter).difference.find("goes on"), std::string::npos);
  io::DemoEpisode other = demo;
  other.episode = 1;  // another start
  EXPECT_NE(ReproduceDemoEpisode(stored, other).difference, "");
  io::DemoEpisode imported = demo;
  imported.run_seed = imported.seed_index = imported.episode = -1;
  EXPECT_NE(ReproduceDemoEpisode(stored, imported).difference, "");
}

}  // namespace
}  // namespace headstart::teleop
