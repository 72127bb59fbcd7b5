// Every kind of bad input exits 2 with one message naming the file or option, the key and what is
// allowed, and leaves existing results alone.

#include <gtest/gtest.h>

#include "cli.hpp"

namespace headstart::testing {
namespace {

struct BadInput {
  std::string name;
  std::string config_text;  // written to a file; empty means no file is written
  std::string extra_args;
  std::vector<std::string> message_parts;  // each must appear in the output
};

class BadInputTest : public ::testing::TestWithParam<BadInput> {};

TEST_P(BadInputTest, ExitsTwoNamingTheProblem) {
  const BadInput& c = GetParam();
  const auto dir = FreshDir("bad_" + c.name);
  std::string args;
  if (!c.config_text.empty()) args = WriteFile(dir / "bad.ini", c.config_text);
  args += " " + c.extra_args + " --quiet --out " + (dir / "out").string();
  const CommandResult run = RunHeadstart("run " + args);
  EXPECT_EQ(run.exit_code, 2) << run.output;
  for (const auto& part : c.message_parts)
    EXPECT_NE(run.output.find(part), std::string::npos) << part << " in: " << run.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "results.h5"));
}

const std::string kOk = "[scripted]\nenabled = true\nepisodes = 1\nepisode_seconds = 1\n";

INSTANTIATE_TEST_SUITE_P(
    Cases, BadInputTest,
    ::testing::Values(
        BadInput{"unknown_key", kOk + "episdoes = 3\n", "", {"bad.ini", "scripted.episdoes"}},
        BadInput{"unknown_section", kOk + "[nope]\nx = 1\n", "", {"bad.ini", "nope"}},
        BadInput{"wrong_type",
                 "[scripted]\nenabled = true\nepisodes = many\n",
                 "",
                 {"bad.ini", "scripted.episodes"}},
        BadInput{"not_integral",
                 "[scripted]\nenabled = true\nepisodes = 1.5\n",
                 "",
                 {"bad.ini", "scripted.episodes"}},
        BadInput{"nan", kOk + "[physics]\nhz = nan\n", "", {"bad.ini", "physics.hz"}},
        BadInput{"inf", kOk + "[physics]\nhz = inf\n", "", {"bad.ini", "physics.hz"}},
        BadInput{"negative_count", kOk + "[run]\nseeds = -1\n", "", {"bad.ini", "run.seeds"}},
        BadInput{
            "out_of_range", kOk + "[physics]\nhz = 1e9\n", "", {"bad.ini", "physics.hz", "10000"}},
        // A scripted robot decides at a camera frame: faster than the cameras is refused.
        BadInput{"scripted_rate_above_camera",
                 kOk + "decision_hz = 60\n",
                 "",
                 {"bad.ini", "scripted.decision_hz", "0.1 .. 30"}},
        // At 100 Hz physics a camera frame is 4 steps: 25 Hz.
        BadInput{"scripted_rate_above_frames",
                 kOk + "decision_hz = 30\n[physics]\nhz = 100\n",
                 "",
                 {"bad.ini:5", "scripted.decision_hz", "cameras' 25 Hz", "allowed 0.1 .. 25"}},
        // A decision of 120 steps is no whole number of 48-step controller updates.
        BadInput{"macro_rate_not_dividing_decisions",
                 "[dribble]\nenabled = true\nactions = macro\nmacro_hz = 5\n",
                 "",
                 {"bad.ini:4", "dribble.macro_hz = 5", "does not divide", "4 Hz (60 steps)"}},
        BadInput{"bad_agent",
                 "[scripted]\nenabled = true\nagents = chase, dance\n",
                 "",
                 {"scripted.agents", "dance", "wander"}},
        BadInput{"repeated_agent",
                 "[scripted]\nenabled = true\nagents = chase, wander, chase\n",
                 "",
                 {"bad.ini", "scripted.agents", "'chase' twice"}},
        BadInput{"repeated_agent_set",
                 kOk,
                 "--set head.enabled=true --set head.agents=rl,rl",
                 {"--set", "head.agents", "'rl' twice"}},
        BadInput{"duel_with_dribble_axis",
                 "[duel]\nenabled = true\n[sweep]\ndribble.beta = 0.25, 0.5\n",
                 "",
                 {"bad.ini:4: [sweep] dribble.beta", "duel jobs read the [dribble] keys"}},
        // A value of a [sweep] list that the world refuses names the list's file and line.
        BadInput{
            "swept_value_refused_by_the_world",
            kOk + "[sweep]\nfield.goal_width = 1.5, 3.9\n",
            "",
            {"bad.ini:6: field.goal_width = 3.9 (", "bad.ini:6) plus two posts", "does not fit"}},
        // A wrong assets folder names run.assets and the URDF key that led into it.
        BadInput{"missing_assets",
                 kOk,
                 "--set run.assets=/nonexistent",
                 {"--set: humanoid.urdf = robots/kidsize.urdf in run.assets = /nonexistent (--set)",
                  "cannot open humanoid URDF file"}},
        BadInput{"rate_above_physics",
                 "[dribble]\nenabled = true\n",
                 "--set physics.hz=30 --set dribble.decision_hz=60 --set dribble.episode_seconds=2",
                 {"--set: dribble.decision_hz = 60 (--set) exceeds physics.hz = 30 (--set)",
                  "the nearest 30 Hz (1 step)"}},
        BadInput{"rate_not_whole_steps",
                 "[dribble]\nenabled = true\ndecision_hz = 7\n[physics]\nhz = 100\n",
                 "",
                 {"bad.ini:3: dribble.decision_hz = 7", "physics.hz = 100", "bad.ini:5",
                  "7.14285714286 Hz (14 steps) and 6.66666666667 Hz (15 steps)"}},
        BadInput{"macro_rate_not_whole_steps",
                 "[duel]\nenabled = true\n[dribble]\nactions = macro\nmacro_hz = 100\n",
                 "",
                 {"bad.ini:5: dribble.macro_hz = 100", "physics.hz = 240 (default)",
                  "120 Hz (2 steps) and 80 Hz (3 steps)"}},
        BadInput{"bad_set", kOk, "--set physics.hz", {"physics.hz"}},
        BadInput{"set_unknown", kOk, "--set physics.hzz=3", {"physics.hzz"}},
        BadInput{"missing_file", "", "/nonexistent/x.ini", {"/nonexistent/x.ini"}},
        BadInput{"bad_threads", kOk, "--threads -3", {"--threads"}},
        // Not a number: Boost's message, then what the option takes (its range).
        BadInput{"threads_not_a_number", kOk, "--threads abc", {"'abc'", "--threads", "0 .. 1024"}},
        BadInput{"missing_urdf",
                 kOk + "[humanoid]\nurdf = /nonexistent/robot.urdf\n",
                 "",
                 {"/nonexistent/robot.urdf"}},
        BadInput{"no_task", "[run]\nseeds = 2\n", "", {"scripted.enabled"}},
        BadInput{"extra_robot_fractional_team",
                 kOk,
                 "--set 'robots.extra=robosapien 1 1 0 1.5'",
                 {"robots.extra lists 'robosapien 1 1 0 1.5'", "team '1.5' is not 0 or 1"}},
        BadInput{"device_config", "", "/dev/zero", {"/dev/zero", "not a regular file"}},
        BadInput{"swept_seed", kOk, "--set sweep.run.seed=1,2", {"sweep.run.seed cannot be swept"}},
        BadInput{"record_no_job",
                 kOk,
                 "--record 'scripted-chse-*:0'",
                 {"--record scripted-chse-*:0", "matches no job", "scripted-chase-s00"}},
        BadInput{"record_no_episode",
                 kOk,
                 "--record 'scripted-chase-s00:5'",
                 {"--record scripted-chase-s00:5", "the longest has 1 episode, 0..0"}},
        // One listed episode that exists does not let another that does not pass.
        BadInput{"record_one_episode_missing",
                 kOk,
                 "--record 'scripted-*:0,7-9'",
                 {"--record scripted-*:0,7-9", "has episode 7-9", "0..0"}}),
    [](const ::testing::TestParamInfo<BadInput>& param_info) { return param_info.param.name; });

// An empty --out is refused, not read as no --out (which would write runs/NAME-TIME instead).
TEST(BadInput, AnEmptyOptionIsRefused) {
  const auto dir = FreshDir("bad_empty_out");
  const std::string ini = WriteFile(dir / "ok.ini", kOk);
  const CommandResult run = RunCommand("cd " + dir.string() + " && " + HeadstartExecutable() +
                                       " run " + ini + " --quiet --out ''");
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find("--out is empty"), std::string::npos) << run.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "runs"));
  const CommandResult inspect = RunHeadstart("inspect ''");
  EXPECT_EQ(inspect.exit_code, 2) << inspect.output;
  EXPECT_NE(inspect.output.find("the file argument is empty"), std::string::npos) << inspect.output;
}

// The dry run refuses what the run would refuse in its --out, and a shard is not started where it
// could not be merged: beside a finished run, or beside shards of another split.
TEST(BadInput, TheDryRunAndShardsCheckTheOutFolder) {
  const auto dir = FreshDir("bad_out_folder");
  const std::string ini = WriteFile(dir / "ok.ini", kOk);
  // Each of these runs into `out` exits 2 with `message`.
  const auto refused = [&](const std::string& out, const std::vector<std::string>& extras,
                           const std::string& message) {
    for (const std::string& extra : extras) {
      const CommandResult run = RunHeadstart("run " + ini + extra + " --quiet --out " + out);
      EXPECT_EQ(run.exit_code, 2) << extra << ": " << run.output;
      EXPECT_NE(run.output.find(message), std::string::npos) << run.output;
    }
  };
  const std::string finished = (dir / "finished").string();
  ASSERT_EQ(RunHeadstart("run " + ini + " --quiet --out " + finished).exit_code, 0);
  refused(finished, {" --dry-run", " --shard 1/2", " --shard 2/2 --dry-run"},
          "a finished run is already there");
  EXPECT_FALSE(std::filesystem::exists(dir / "finished" / "shard-1-of-2"));
  // An unfinished run of one process (its config.ini and checkpoints, no results.h5 yet): a shard
  // there would strand its checkpoints and leave its resume to report the shards' results.
  const std::string unfinished = (dir / "unfinished").string();
  std::filesystem::copy(finished, unfinished, std::filesystem::copy_options::recursive);
  std::filesystem::remove(dir / "unfinished" / "results.h5");
  refused(unfinished, {" --shard 1/2", " --shard 2/2 --dry-run"},
          "an unfinished run of one process is there");
  EXPECT_FALSE(std::filesystem::exists(dir / "unfinished" / "shard-1-of-2"));
  const std::string split = (dir / "split").string();
  ASSERT_EQ(RunHeadstart("run " + ini + " --shard 1/2 --quiet --out " + split).exit_code, 0);
  refused(split, {" --shard 1/3", " --shard 3/3 --dry-run"},
          "split 2 ways is there; give --shard K/2");
  // A dry run of shard 1 (tools/slurm/submit's pre-flight) also checks the other shards of its
  // split that are there: shard 2 of another config would be refused on its node.
  const std::string half = (dir / "half").string();
  ASSERT_EQ(RunHeadstart("run " + ini + " --shard 2/2 --quiet --out " + half).exit_code, 0);
  const CommandResult other = RunHeadstart("run " + ini +
                                           " --set scripted.episodes=2 --shard 1/2 "
                                           "--resume-if-present --dry-run --out " +
                                           half);
  EXPECT_EQ(other.exit_code, 2) << other.output;
  EXPECT_NE(other.output.find("shard-2-of-2"), std::string::npos) << other.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "half" / "shard-1-of-2"));
  // An --out that is a file is refused by the dry run as by the run.
  const std::string file = WriteFile(dir / "a_file", "x");
  const CommandResult on_file = RunHeadstart("run " + ini + " --dry-run --out " + file);
  EXPECT_EQ(on_file.exit_code, 2) << on_file.output;
  EXPECT_NE(on_file.output.find("not a folder"), std::string::npos) << on_file.output;
  // The other shard of the same split runs, and a dry run of a resume there passes.
  EXPECT_EQ(RunHeadstart("run " + ini + " --shard 2/2 --quiet --out " + split).exit_code, 0);
  EXPECT_EQ(RunHeadstart("run " + ini + " --shard 2/2 --resume --dry-run --out " + split).exit_code,
            0);
}

// A message that mentions a key left at its default (here in the hint "dribble.*_edges and
// dribble.goal_distance_edges must match") is not prefixed with "default (key = ...)", which
// would send the reader to a key nobody set.
TEST(BadInput, AKeyMentionedInAHintIsNotBlamed) {
  const auto dir = FreshDir("bad_hint_origin");
  const std::string ini = WriteFile(dir / "bad.ini",
                                    "[dribble]\nenabled = true\nagents = imitative\n"
                                    "expert = demos\nexpert_file = demos/fsm_robosapien.h5\n"
                                    "ball_distance_edges = 0, 0.5, 20\n");
  const CommandResult run = RunHeadstart("run " + ini + " --dry-run");
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find("bad.ini:5: dribble.expert_file"), std::string::npos) << run.output;
  EXPECT_EQ(run.output.find("default ("), std::string::npos) << run.output;
}

// A field smaller than every task's episode starts need is refused like any other bad input: exit
// 2 naming the key, its origin and what is allowed, before the output folder exists (not an
// internal error from a start sampler after config.ini and jobs/ were written, which a rerun then
// took for an unfinished run). Runs, dry runs and recordings of demonstrations alike.
TEST(BadInput, ATooSmallFieldIsRefusedBeforeAnyOutputExists) {
  const auto dir = FreshDir("bad_small_field");
  const std::string duel =
      WriteFile(dir / "duel.ini", "[duel]\nenabled = true\nepisodes = 1\n[field]\nlength = 1.9\n");
  const std::string demos = WriteFile(dir / "demos.ini", "[dribble]\nenabled = true\n");
  struct Case {
    std::string args;
    std::filesystem::path out;
    std::vector<std::string> message_parts;
  };
  const std::vector<Case> cases = {
      {"run " + Config("smoke.ini") +
           " --set field.length=1 --set field.width=1 --set field.goal_width=0.2 --quiet",
       dir / "scripted",
       {"--set field.length=1", "field.length = 1 is out of range", "allowed 2 .. 30 (m)"}},
      {"run " + Config("smoke.ini") +
           " --set head.enabled=true --set field.width=1.4 --set field.goal_width=0.2 --quiet",
       dir / "head",
       {"--set field.width=1.4", "field.width = 1.4 is out of range", "allowed 1.5 .. 20 (m)"}},
      {"run " + Config("smoke.ini") + " --set dribble.enabled=true --set field.width=1 --dry-run",
       dir / "dry",
       {"--set field.width=1", "field.width = 1 is out of range"}},
      {"run " + duel + " --quiet", dir / "duel", {"duel.ini:5", "field.length = 1.9"}},
      {"demos record --driver fsm --config " + demos + " --episodes 2 --set field.length=1.5",
       dir / "demos.h5",
       {"--set field.length=1.5", "field.length = 1.5 is out of range"}}};
  for (const Case& c : cases) {
    const CommandResult run = RunHeadstart(c.args + " --out " + c.out.string());
    EXPECT_EQ(run.exit_code, 2) << c.args << ": " << run.output;
    for (const auto& part : c.message_parts)
      EXPECT_NE(run.output.find(part), std::string::npos) << part << " in: " << run.output;
    EXPECT_EQ(run.output.find("internal error"), std::string::npos) << run.output;
    EXPECT_FALSE(std::filesystem::exists(c.out)) << c.args;
  }
}

}  // namespace
}  // namespace headstart::testing
