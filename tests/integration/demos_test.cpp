// Demonstrations end to end: `headstart demos record` and `demos import` write a demos.h5, a run
// with dribble.expert = demos learns from it and reports the demonstrations' own goal rate, and
// bad input (an unknown action, a non-finite value, a missing column, a demos file of another
// encoding or a damaged one) exits 2 naming what is wrong and writes nothing.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "cli.hpp"
#include "io/demo_file.hpp"
#include "io/h5.hpp"

namespace headstart::testing {
namespace {

namespace fs = std::filesystem;

const std::string kTiny =
    "[run]\nseeds = 2\n[dribble]\nenabled = true\nagents = scratch, qinit, imitative\n"
    "expert = demos\nstarts = easy\nepisodes = 4\nblock = 2\nepisode_seconds = 6\n";

TEST(DemosIntegration, RecordedDemonstrationsAreAnExpert) {
  const fs::path dir = FreshDir("demos_record");
  const std::string ini = WriteFile(dir / "tiny.ini", kTiny);
  const fs::path demos = dir / "demos.h5";
  const CommandResult record = RunHeadstart("demos record --driver fsm --config " + ini +
                                            " --episodes 4 --out " + demos.string());
  ASSERT_EQ(record.exit_code, 0) << record.output;
  EXPECT_NE(record.output.find("4 episodes"), std::string::npos) << record.output;
  const io::DemoFile file = io::ReadDemoFile(demos.string());
  ASSERT_EQ(file.episodes.size(), 4u);
  EXPECT_EQ(file.header.source, "scripted");
  double goals = 0;
  for (const auto& e : file.episodes) goals += static_cast<double>(e.goals);
  // An --out in a folder that is not there is refused before anything is recorded.
  const CommandResult no_folder =
      RunHeadstart("demos record --driver fsm --config " + ini + " --episodes 4 --out " +
                   (dir / "missing" / "demos.h5").string());
  EXPECT_EQ(no_folder.exit_code, 2) << no_folder.output;
  EXPECT_NE(no_folder.output.find("no such folder " + (dir / "missing").string()),
            std::string::npos)
      << no_folder.output;
  EXPECT_EQ(no_folder.output.find("episodes"), std::string::npos) << no_folder.output;
  // An existing --out is never replaced.
  const std::string before = ReadBytes(demos);
  const CommandResult again =
      RunHeadstart("demos record --config " + ini + " --out " + demos.string());
  EXPECT_EQ(again.exit_code, 2) << again.output;
  EXPECT_EQ(ReadBytes(demos), before);

  const fs::path out = dir / "run";
  const CommandResult run =
      RunHeadstart("run " + ini + " --set dribble.expert_file=" + demos.string() +
                   " --quiet --out " + out.string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  io::H5File results((out / "results.h5").string(), io::H5File::Mode::kReadOnly);
  const io::Table experts = results.ReadTable("/summary/dribble_experts");
  ASSERT_EQ(experts.rows(), 1u);
  EXPECT_EQ(std::get<std::vector<std::string>>(experts.Find("group")->values)[0], "demos");
  EXPECT_EQ(std::get<std::vector<std::int64_t>>(experts.Find("seeds")->values)[0], 4);
  EXPECT_DOUBLE_EQ(std::get<std::vector<double>>(experts.Find("goal_rate_mean")->values)[0],
                   goals / 4.0);
  const io::Table learners = results.ReadTable("/summary/dribble_learners");
  ASSERT_EQ(learners.rows(), 3u);
  for (const double rate :
       std::get<std::vector<double>>(learners.Find("expert_goal_rate_mean")->values)) {
    EXPECT_DOUBLE_EQ(rate, goals / 4.0);
  }
  // The imitative learner read the demonstrations' table: the expert's weight is not zero.
  const auto& groups = std::get<std::vector<std::string>>(learners.Find("group")->values);
  const auto& weight =
      std::get<std::vector<double>>(learners.Find("expert_weight_final_mean")->values);
  for (std::size_t r = 0; r < groups.size(); ++r) {
    if (groups[r] == "imitative") {
      EXPECT_GT(weight[r], 0.0);
    }
  }

  // The demonstrations are an input of the run: recorded in its provenance, and a resume after
  // they were replaced is refused (it would mix two experts' results) until they are restored.
  EXPECT_NE(ReadBytes(out / "provenance.txt").find("file expert "), std::string::npos);
  const fs::path other = dir / "other.h5";
  ASSERT_EQ(RunHeadstart("demos record --driver fsm --config " + ini + " --episodes 3 --out " +
                         other.string())
                .exit_code,
            0);
  fs::remove(out / "results.h5");  // as if the run had been stopped before its end
  fs::copy_file(demos, dir / "kept.h5");
  fs::copy_file(other, demos, fs::copy_options::overwrite_existing);
  const std::string resume = "run " + ini + " --set dribble.expert_file=" + demos.string() +
                             " --quiet --resume --out " + out.string();
  const CommandResult changed = RunHeadstart(resume);
  EXPECT_EQ(changed.exit_code, 2) << changed.output;
  EXPECT_NE(changed.output.find("expert files have changed"), std::string::npos) << changed.output;
  EXPECT_FALSE(fs::exists(out / "results.h5"));
  fs::copy_file(dir / "kept.h5", demos, fs::copy_options::overwrite_existing);
  const CommandResult restored = RunHeadstart(resume);
  EXPECT_EQ(restored.exit_code, 0) << restored.output;
  EXPECT_EQ(std::get<std::string>(results.GetAttribute("/jobs/dribble-imitative-s00", "expert")),
            "demos:" + demos.string());
}

TEST(DemosIntegration, ShippedDemonstrationsFitTheShippedConfig) {
  const fs::path dir = FreshDir("demos_shipped");
  const std::string shipped = std::string(HEADSTART_SOURCE_DIR) + "/assets/demos/fsm_robosapien.h5";
  const CommandResult inspect = RunHeadstart("demos inspect " + shipped);
  ASSERT_EQ(inspect.exit_code, 0) << inspect.output;
  EXPECT_NE(inspect.output.find("source scripted"), std::string::npos) << inspect.output;
  // From a folder other than the repository's: the config's relative expert_file is found in
  // the assets folder.
  const CommandResult run = RunCommand(
      "cd " + dir.string() + " && " + HeadstartExecutable() + " run " + Config("demos.ini") +
      " --set run.seeds=1 --set dribble.expert_episodes=2 --set dribble.eval_episodes=2"
      " --set dribble.episodes=2 --set dribble.block=2 --set dribble.episode_seconds=4"
      " --set sweep.dribble.beta=0.5 --quiet --out run");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  io::H5File results((dir / "run" / "results.h5").string(), io::H5File::Mode::kReadOnly);
  const auto groups = std::get<std::vector<std::string>>(
      results.ReadTable("/summary/dribble_experts").Find("group")->values);
  EXPECT_EQ(groups, (std::vector<std::string>{"fsm", "demos"}));
  EXPECT_EQ(std::get<std::string>(results.GetAttribute(
                "/jobs/dribble-imitative-beta=0.5-expert=demos-s00", "expert")),
            "demos:" + shipped);
}

TEST(DemosIntegration, BadDemosFilesExitTwoAndWriteNoResults) {
  const fs::path dir = FreshDir("demos_bad");
  const std::string ini = WriteFile(dir / "tiny.ini", kTiny);
  const fs::path other = dir / "other.h5";
  ASSERT_EQ(RunHeadstart("demos record --config " + ini +
                         " --set dribble.ball_distance_edges=0,0.5,20 --episodes 1 --out " +
                         other.string())
                .exit_code,
            0);
  // Recorded with the macro actions: a learner of the primitive ones cannot read it.
  const fs::path macro = dir / "macro.h5";
  ASSERT_EQ(RunHeadstart("demos record --config " + ini + " --set dribble.actions=macro " +
                         "--episodes 1 --out " + macro.string())
                .exit_code,
            0);
  const std::string bytes = ReadBytes(other);
  const fs::path truncated = dir / "truncated.h5";
  std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  const std::pair<fs::path, std::string> cases[] = {
      {other, "attribute encoding differs"},
      {macro, "attribute actions"},
      {truncated, "truncated"},
      {dir / "missing.h5", "no such file"},
  };
  for (const auto& [file, expected] : cases) {
    const fs::path out = dir / ("run_" + file.stem().string());
    const CommandResult run =
        RunHeadstart("run " + ini + " --set dribble.expert_file=" + file.string() +
                     " --quiet --out " + out.string());
    EXPECT_EQ(run.exit_code, 2) << run.output;
    EXPECT_NE(run.output.find("dribble.expert_file = " + file.string()), std::string::npos)
        << run.output;
    EXPECT_NE(run.output.find(expected), std::string::npos) << run.output;
    EXPECT_FALSE(fs::exists(out / "results.h5")) << file;
  }
  // A damaged demos.h5 in teleop's folder: refused before anything is served, left as it was.
  const fs::path teleop_dir = dir / "teleop";
  fs::create_directories(teleop_dir);
  fs::copy_file(truncated, teleop_dir / "demos.h5");
  const CommandResult teleop =
      RunHeadstart("teleop " + std::string(HEADSTART_SOURCE_DIR) + "/tests/configs/teleop.ini" +
                   " --out " + teleop_dir.string() + " --port 0");
  EXPECT_EQ(teleop.exit_code, 2) << teleop.output;
  EXPECT_NE(teleop.output.find((teleop_dir / "demos.h5").string()), std::string::npos)
      << teleop.output;
  EXPECT_EQ(ReadBytes(teleop_dir / "demos.h5"), bytes.substr(0, bytes.size() / 2));
}

const std::string kCsvHeader =
    "episode,ball_range_m,ball_bearing_rad,goal_range_m,goal_bearing_rad,action,reward,terminal,"
    "truncated,goal\n";

// A teleop whose port is taken exits 2 naming it and leaves no folder of its own behind; a folder
// that was there before keeps what it held.
TEST(DemosIntegration, TeleopOnATakenPortLeavesNoFolder) {
  const int taken = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(taken, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  ASSERT_EQ(::bind(taken, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  ASSERT_EQ(::listen(taken, 1), 0);
  socklen_t length = sizeof address;
  ASSERT_EQ(::getsockname(taken, reinterpret_cast<sockaddr*>(&address), &length), 0);
  const std::string port = std::to_string(ntohs(address.sin_port));
  const std::string config = std::string(HEADSTART_SOURCE_DIR) + "/tests/configs/teleop.ini";

  const fs::path dir = FreshDir("teleop_port");
  const CommandResult fresh = RunHeadstart("teleop " + config + " --out " +
                                           (dir / "new" / "demos").string() + " --port " + port);
  EXPECT_EQ(fresh.exit_code, 2) << fresh.output;
  EXPECT_NE(fresh.output.find("--port " + port), std::string::npos) << fresh.output;
  EXPECT_FALSE(fs::exists(dir / "new")) << fresh.output;

  // A config without a dribble job: says that dribble.enabled was never set.
  const CommandResult no_job =
      RunHeadstart("teleop " + std::string(HEADSTART_SOURCE_DIR) + "/configs/smoke.ini --out " +
                   (dir / "none").string() + " --port 0");
  EXPECT_EQ(no_job.exit_code, 2) << no_job.output;
  EXPECT_NE(no_job.output.find("dribble.enabled is not set (default false): the config makes no "
                               "dribble job"),
            std::string::npos)
      << no_job.output;
  EXPECT_FALSE(fs::exists(dir / "none"));

  const fs::path kept = dir / "kept";
  fs::create_directories(kept);
  WriteFile(kept / "notes.txt", "mine\n");
  const CommandResult existing =
      RunHeadstart("teleop " + config + " --out " + kept.string() + " --port " + port);
  EXPECT_EQ(existing.exit_code, 2) << existing.output;
  EXPECT_EQ(ReadBytes(kept / "notes.txt"), "mine\n");
  ::close(taken);
}

// A session stopped before it recorded anything left DEMO_DIR behind holding only its lock file;
// a folder that was there before keeps its lock file and the user's files.
TEST(DemosIntegration, TeleopThatRecordedNothingLeavesNoFolder) {
  const std::string config = std::string(HEADSTART_SOURCE_DIR) + "/tests/configs/teleop.ini";
  const fs::path dir = FreshDir("teleop_idle");
  for (const fs::path& out : {dir / "new" / "demos", dir / "kept"}) {
    // A closed terminal's hangup, which often arrives twice; SIGTERM for the kept folder.
    std::string stop = "kill -HUP $pid; kill -HUP $pid";
    if (out == dir / "kept") {
      fs::create_directories(out);
      WriteFile(out / "notes.txt", "mine\n");
      stop = "kill -TERM $pid";
    }
    // Stopped once the URL is printed (the signals are caught by then), polled for at most 30 s.
    const fs::path log = dir / "teleop.out";
    const CommandResult run = RunCommand(
        "bash -c '" + HeadstartExecutable() + " teleop " + config + " --out " + out.string() +
        " --port 0 > " + log.string() + " 2>&1 & pid=$!; for i in $(seq 600); do grep -q " +
        "^http:// " + log.string() + " && break; sleep 0.05; done; " + stop + "; wait $pid; " +
        "echo rc=$?; cat " + log.string() + "'");
    EXPECT_NE(run.output.find("rc=0"), std::string::npos) << run.output;
    EXPECT_NE(run.output.find("http://127.0.0.1:"), std::string::npos) << run.output;
  }
  EXPECT_FALSE(fs::exists(dir / "new")) << "the folders teleop made";
  EXPECT_EQ(ReadBytes(dir / "kept" / "notes.txt"), "mine\n");
}

TEST(DemosIntegration, ImportWritesAFileOnlyFromAValidLog) {
  const fs::path dir = FreshDir("demos_import");
  const std::string ini = WriteFile(dir / "tiny.ini", kTiny);
  const std::string good = WriteFile(dir / "good.csv", kCsvHeader +
                                                           "0,0.8,0.1,2.5,0.05,walk_fast,0,0,0,0\n"
                                                           "0,0.3,0.0,1.9,0.02,walk_fast,1,1,0,1\n"
                                                           "1,,,3.0,1.2,turn_left,0,0,1,0\n"
                                                           "1,0.7,0.4,3.0,0.9,,,,,\n");
  const fs::path out = dir / "imported.h5";
  const CommandResult import =
      RunHeadstart("demos import " + good + " --config " + ini + " --out " + out.string());
  ASSERT_EQ(import.exit_code, 0) << import.output;
  const io::DemoFile demos = io::ReadDemoFile(out.string());
  ASSERT_EQ(demos.episodes.size(), 2u);
  EXPECT_EQ(demos.header.source, "import");
  EXPECT_EQ(demos.episodes[0].decisions(), 2u);
  EXPECT_EQ(demos.episodes[0].goals, 1);
  EXPECT_EQ(demos.episodes[1].action, (std::vector<std::int64_t>{2}));  // turn_left
  // The imported file is an expert too.
  const CommandResult run =
      RunHeadstart("run " + ini + " --set dribble.expert_file=" + out.string() +
                   " --set run.seeds=1 --quiet --out " + (dir / "run").string());
  EXPECT_EQ(run.exit_code, 0) << run.output;
  // A log has no episode key: replaying it is the user's mistake (exit 2), not an internal error.
  const CommandResult replay = RunHeadstart("replay " + out.string() + " --episode 0 --out " +
                                            (dir / "imported.html").string());
  EXPECT_EQ(replay.exit_code, 2) << replay.output;
  EXPECT_NE(replay.output.find("episode 0 (import) has no episode key"), std::string::npos)
      << replay.output;
  EXPECT_FALSE(fs::exists(dir / "imported.html"));
  // Rewards too large to sum make the expert's values diverge: the message names them as well as
  // dribble.gamma (it blamed only the discount).
  const std::string huge =
      WriteFile(dir / "huge.csv", kCsvHeader +
                                      "0,0.8,0.1,2.5,0.05,walk_fast,1e308,0,0,0\n"
                                      "0,0.3,0.0,1.9,0.02,walk_fast,1e308,0,1,0\n");
  ASSERT_EQ(RunHeadstart("demos import " + huge + " --config " + ini + " --out " +
                         (dir / "huge.h5").string())
                .exit_code,
            0);
  const CommandResult diverged =
      RunHeadstart("run " + ini + " --set dribble.expert_file=" + (dir / "huge.h5").string() +
                   " --set run.seeds=1 --quiet --out " + (dir / "huge_run").string());
  EXPECT_EQ(diverged.exit_code, 2) << diverged.output;
  EXPECT_NE(diverged.output.find("the demonstrations' largest |reward| is 1e+308"),
            std::string::npos)
      << diverged.output;

  const std::string row = "0,0.8,0.1,2.5,0.05,walk_fast,0,0,0,0\n";
  const std::pair<std::string, std::string> bad[] = {
      {kCsvHeader + row + "0,0.8,0.1,2.5,0.05,kick,0,0,0,0\n",
       ":3: column action: 'kick' is not an action"},
      {kCsvHeader + row + "0,0.8,inf,2.5,0.05,stop,0,0,0,0\n",
       ":3: column ball_bearing_rad: 'inf' is not finite"},
      {kCsvHeader + "0,0.8,0.1,2.5,0.05,stop,nan,0,0,0\n",
       ":2: column reward: 'nan' is not finite"},
      {"episode,ball_range_m,ball_bearing_rad,goal_range_m,action,reward,terminal,truncated,goal\n"
       "0,1,0,1,stop,0,0,0,0\n",
       ":1: column goal_bearing_rad: missing from the header"},
  };
  int k = 0;
  for (const auto& [text, expected] : bad) {
    const std::string csv = WriteFile(dir / ("bad" + std::to_string(k) + ".csv"), text);
    const fs::path target = dir / ("bad" + std::to_string(k++) + ".h5");
    const CommandResult result =
        RunHeadstart("demos import " + csv + " --config " + ini + " --out " + target.string());
    EXPECT_EQ(result.exit_code, 2) << result.output;
    EXPECT_NE(result.output.find(csv), std::string::npos) << result.output;
    EXPECT_NE(result.output.find(expected), std::string::npos) << result.output;
    EXPECT_FALSE(fs::exists(target)) << result.output;
  }
  // Nothing else appeared beside the files written above (no temporary left behind).
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
  }
  // A config that does not load, and a missing --out, exit 2 too.
  EXPECT_EQ(RunHeadstart("demos import " + good + " --config " + (dir / "none.ini").string() +
                         " --out " + (dir / "x.h5").string())
                .exit_code,
            2);
  EXPECT_EQ(RunHeadstart("demos import " + good + " --config " + ini).exit_code, 2);
  EXPECT_EQ(RunHeadstart("demos frobnicate").exit_code, 2);
  EXPECT_FALSE(fs::exists(dir / "x.h5"));
}

}  // namespace
}  // namespace headstart::testing
