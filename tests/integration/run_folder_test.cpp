// Run folders under concurrent and interrupted use: a second run or a resume of a folder in use is
// refused naming the holder's pid; temporaries of a killed process go on resume; a second stop
// signal still prints how to resume; SIGUSR1 stops like SIGTERM; over-long paths exit 2.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "cli.hpp"
#include "farm/runner.hpp"
#include "io/h5.hpp"

namespace headstart::testing {
namespace {

namespace fs = std::filesystem;

// Long enough to be caught mid-run on any machine, short enough for CI.
std::string Args(int episodes = 6) {
  return Config("smoke.ini") + " --set scripted.episodes=" + std::to_string(episodes) +
         " --set scripted.episode_seconds=4 --set checkpoint.episodes=1 --quiet --threads 1";
}

CommandResult CompareResults(const fs::path& a, const fs::path& b) {
  std::string excludes = " --exclude-path /timing";
  io::H5File file(a.string(), io::H5File::Mode::kReadOnly);
  for (const auto& job : file.Children("/jobs"))
    excludes += " --exclude-path /jobs/" + job + "/timing";
  return RunCommand("h5diff -q" + excludes + " " + a.string() + " " + b.string());
}

// Shell lines that start a run into `out` in the background ($pid) and wait until it has begun.
std::string StartInBackground(const fs::path& out, const std::string& args = Args()) {
  return HeadstartExecutable() + " run " + args + " --out " + out.string() + " > " +
         (out.string() + ".log") + " 2>&1 & pid=$!; for i in $(seq 1 600); do [ -e " +
         (out / "config.ini").string() + " ] && break; sleep 0.05; done; ";
}

// Starts the run in the background, sends it `signals` (shell commands naming $pid) 0.1 s in and
// waits: the output ends with rc=EXIT; the run's stderr is in OUT.log.
CommandResult SignalWhileRunning(const fs::path& out, const std::string& args,
                                 const std::string& signals, const std::string& before = "") {
  return RunCommand("bash -c '" + before + StartInBackground(out, args) + "sleep 0.1; " + signals +
                    "; wait $pid; echo rc=$?'");
}

int ExitCodeIn(const std::string& output, const std::string& tag) {
  const auto at = output.rfind(tag + "=");
  return at == std::string::npos ? -1 : std::stoi(output.substr(at + tag.size() + 1));
}

TEST(RunFolderLock, ASecondRunAndAResumeOfAFolderInUseAreRefused) {
  const fs::path out = FreshDir("lock") / "run";
  // Long enough that the first run is still going while the other two start.
  const std::string args = Args(40);
  const std::string second =
      HeadstartExecutable() + " run " + args + " --set run.seed=4242 --out " + out.string();
  const CommandResult run = RunCommand(
      "bash -c '" + StartInBackground(out, args) + second + "; echo second=$?; " + second +
      " --resume; echo resume=$?; echo holder=$pid; kill -TERM $pid; wait $pid; echo first=$?'");
  EXPECT_EQ(ExitCodeIn(run.output, "second"), 2) << run.output;
  EXPECT_EQ(ExitCodeIn(run.output, "resume"), 2) << run.output;
  const std::string holder = "pid " + std::to_string(ExitCodeIn(run.output, "holder"));
  EXPECT_NE(run.output.find("in use by another headstart process (" + holder), std::string::npos)
      << run.output;
  const int first = ExitCodeIn(run.output, "first");
  EXPECT_TRUE(first == 130 || first == 0) << run.output;
  // The refused runs changed nothing: config.ini is still the first run's.
  const std::string text = ReadBytes(out / "config.ini");
  EXPECT_NE(text.find("[run]"), std::string::npos) << text;
  EXPECT_EQ(text.find("4242"), std::string::npos) << text;
}

// Runs that the tests below signal 0.1 s after they start: long enough (about a second here) to
// be caught; at 6 episodes a run took about 0.3 s, too close to the signal on a faster machine.
constexpr int kSignalledEpisodes = 24;

TEST(RunFolderLock, ASecondSignalStopsAtOnceAndSaysHowToResume) {
  const fs::path out = FreshDir("second_signal") / "run";
  // With --record and --threads, which the printed resume command must keep (and quote where a
  // shell would read them otherwise: patterns hold '*').
  // Double quotes: the command runs inside bash -c '...' (single quotes would end that quote).
  const std::string args = Args(kSignalledEpisodes) + " --record \"scripted-chase-s*:0\"";
  // The URDFs from $HEADSTART_ASSETS (a path with a space, so it must be quoted), which the
  // resume below does not have: the printed command must carry it.
  const fs::path assets = FreshDir("second_signal_assets") / "my assets";
  fs::create_directories(assets);
  fs::copy(fs::path(HEADSTART_SOURCE_DIR) / "assets" / "robots", assets / "robots");
  const CommandResult run =
      SignalWhileRunning(out, args, "kill -TERM $pid; kill -TERM $pid",
                         "export HEADSTART_ASSETS=\"" + assets.string() + "\"; ");
  if (ExitCodeIn(run.output, "rc") == 0) GTEST_SKIP() << "the run finished before the signals";
  ASSERT_EQ(ExitCodeIn(run.output, "rc"), 130) << run.output;
  const std::string text = ReadBytes(out.string() + ".log");
  EXPECT_NE(text.find("interrupted: "), std::string::npos) << text;
  EXPECT_NE(text.find("resume with: cd "), std::string::npos) << text;
  EXPECT_NE(text.find("--record 'scripted-chase-s*:0' --threads 1 --quiet --resume --out " +
                      out.string()),
            std::string::npos)
      << text;
  // The printed command itself resumes the run, from another folder too.
  const auto hint = text.find("resume with: ");
  ASSERT_NE(hint, std::string::npos);
  const std::string command = text.substr(hint + 13, text.find('\n', hint) - hint - 13);
  ASSERT_EQ(command.rfind("cd ", 0), 0u) << "it runs from the run's folder: " << command;
  // This executable by its absolute path (a build tree's is on no PATH), with the assets.
  const std::string env = " && env HEADSTART_ASSETS=" + farm::ShellWord(assets.string()) + " " +
                          farm::ShellWord(fs::canonical(HeadstartExecutable()).string()) + " run ";
  ASSERT_NE(command.find(env), std::string::npos) << command;
  const CommandResult resume = RunCommand(
      "cd / && env -u HEADSTART_ASSETS PATH=/usr/bin:/bin bash -c " + farm::ShellWord(command));
  EXPECT_EQ(resume.exit_code, 0) << resume.output;
}

// The printed resume command quotes its arguments with farm::ShellWord: a POSIX shell must read
// every byte back as it was (NUL aside, which no argument holds).
TEST(ShellWord, EveryByteRoundTripsThroughAShell) {
  std::string every;
  for (int c = 1; c < 256; ++c) every += static_cast<char>(c);
  for (const std::string& word :
       {every, std::string(), std::string("plain-1.ini"), std::string("it's a b"),
        std::string("~/x"), std::string("$HOME"), std::string("'"), std::string("a=b,c:d@e%f+g")}) {
    const CommandResult echoed = RunCommand("printf %s " + farm::ShellWord(word));
    EXPECT_EQ(echoed.exit_code, 0);
    EXPECT_EQ(echoed.output, word) << farm::ShellWord(word);
  }
  EXPECT_EQ(farm::ShellWord("configs/smoke.ini"), "configs/smoke.ini");  // plain: as it is
  EXPECT_EQ(farm::ShellWord("a b"), "'a b'");
}

TEST(RunFolderLock, UsrOneStopsLikeTermAndTemporariesOfTheDeadGoOnResume) {
  const std::string args = Args(kSignalledEpisodes);
  const fs::path reference = FreshDir("usr1_reference");
  ASSERT_EQ(RunHeadstart("run " + args + " --out " + reference.string()).exit_code, 0);
  const fs::path out = FreshDir("usr1") / "run";
  const CommandResult run =
      RunCommand("bash -c '" + StartInBackground(out, args) +
                 "sleep 0.1; kill -USR1 $pid; wait $pid; echo rc=$?; sh -c \"echo dead=\\$\\$\"'");
  if (ExitCodeIn(run.output, "rc") == 0) GTEST_SKIP() << "the run finished before the signal";
  ASSERT_EQ(ExitCodeIn(run.output, "rc"), 130) << run.output;
  // What a kill during the final write leaves behind, from a process that is gone.
  const std::string dead = std::to_string(ExitCodeIn(run.output, "dead"));
  WriteFile(out / ("results.h5.tmp-" + dead), "half an HDF5 file");
  WriteFile(out / "jobs" / ("scripted-chase-s00.h5.tmp-" + dead), "half an HDF5 file");
  const CommandResult resume = RunHeadstart("run " + args + " --resume --out " + out.string());
  ASSERT_EQ(resume.exit_code, 0) << resume.output;
  EXPECT_FALSE(fs::exists(out / ("results.h5.tmp-" + dead)));
  EXPECT_EQ(CompareResults(reference / "results.h5", out / "results.h5").exit_code, 0);
}

// A closed terminal (an ssh session dropped) killed the run, losing the episodes since each job's
// last checkpoint: SIGHUP stops like SIGTERM, unless it is ignored (nohup), which is respected.
// One hangup often arrives twice (the shell forwards it, the kernel sends its own): the second
// must not turn the orderly stop into the one at once.
TEST(RunFolderLock, HangupStopsLikeTermButNotUnderNohup) {
  const std::string args = Args(kSignalledEpisodes);
  const fs::path out = FreshDir("hup") / "run";
  const CommandResult run = SignalWhileRunning(out, args, "kill -HUP $pid; kill -HUP $pid");
  if (ExitCodeIn(run.output, "rc") == 0) GTEST_SKIP() << "the run finished before the signal";
  EXPECT_EQ(ExitCodeIn(run.output, "rc"), 130) << run.output;
  const std::string text = ReadBytes(out.string() + ".log");
  EXPECT_NE(text.find("those started are checkpointed in"), std::string::npos) << text;
  EXPECT_EQ(text.find("keep their last checkpoints"), std::string::npos) << text;  // not at once
  EXPECT_NE(text.find("resume with:"), std::string::npos) << text;
  // Under nohup the hangup is ignored: the run, still running when it is sent, finishes.
  const fs::path kept = FreshDir("hup_nohup") / "run";
  const CommandResult ignored = RunCommand("bash -c 'nohup " + StartInBackground(kept, args) +
                                           "kill -HUP $pid && echo sent=1; wait $pid; echo rc=$?'");
  if (ExitCodeIn(ignored.output, "sent") != 1) GTEST_SKIP() << "the run ended before the signal";
  EXPECT_EQ(ExitCodeIn(ignored.output, "rc"), 0) << ignored.output;
  EXPECT_TRUE(fs::exists(kept / "results.h5"));
}

TEST(RunFolderPaths, OverLongOutOrRunNameExitTwoWithTheReason) {
  const fs::path base = FreshDir("long");
  const CommandResult out =
      RunHeadstart("run " + Args() + " --out " + (base / std::string(300, 'o')).string());
  EXPECT_EQ(out.exit_code, 2) << out.output;
  EXPECT_NE(out.output.find("300 bytes long"), std::string::npos) << out.output;
  const std::string name(300, 'n');
  const CommandResult named = RunCommand("cd " + base.string() + " && " + HeadstartExecutable() +
                                         " run " + Args() + " --set run.name=" + name);
  EXPECT_EQ(named.exit_code, 2) << named.output;
  EXPECT_NE(named.output.find("--set: run.name"), std::string::npos) << named.output;
  // A swept value long enough that a job's checkpoint name exceeds 255 bytes (seven extra robots,
  // their spaces escaped in the job id): the dry run refuses it as the run would, with or without
  // --out.
  const std::string robots =
      "'sweep.robots.extra=\"\", \"robosapien 2 1.5 0 0, robosapien 2 -1.5 0 0, robosapien -2 1.5 "
      "0 "
      "0, robosapien -2 -1.5 0 0, robosapien 1 1.5 0 1, robosapien 1 -1.5 0 1, robosapien -1 1.5 0 "
      "1\"'";
  for (const std::string& where : {std::string(), " --out " + (base / "o").string()}) {
    const CommandResult dry =
        RunCommand("cd " + base.string() + " && " + HeadstartExecutable() + " run " + Args() +
                   " --set " + robots + " --dry-run" + where);
    EXPECT_EQ(dry.exit_code, 2) << where << ": " << dry.output;
    EXPECT_NE(dry.output.find(where.empty() ? "the default output folder runs/" : "--out "),
              std::string::npos)
        << dry.output;
    EXPECT_NE(dry.output.find("allows 255"), std::string::npos) << dry.output;
  }
  EXPECT_FALSE(fs::exists(base / "runs"));
  EXPECT_FALSE(fs::exists(base / "o"));
}

// A new run writes its resolved config.ini into --out: never over a file of the user's (here the
// command's own input, `run config.ini --out .`) or another run's, only over this config's own,
// left by a start that ended before its first checkpoint.
TEST(RunFolderPaths, ANewRunNeverReplacesAConfigIniThatIsNotItsOwn) {
  const fs::path dir = FreshDir("own_config");
  const std::string mine =
      "# my notes\n[run]\nseeds = 1\n[scripted]\nenabled = true\n"
      "episodes = 1\nepisode_seconds = 2\n";
  WriteFile(dir / "config.ini", mine);
  const CommandResult input = RunCommand("cd " + dir.string() + " && " + HeadstartExecutable() +
                                         " run config.ini --out . --quiet --threads 1");
  EXPECT_EQ(input.exit_code, 2) << input.output;
  EXPECT_NE(input.output.find("not this run's"), std::string::npos) << input.output;
  EXPECT_EQ(ReadBytes(dir / "config.ini"), mine);
  EXPECT_FALSE(fs::exists(dir / "jobs"));

  // The run's own config.ini (as a start that was stopped before any checkpoint leaves it).
  const fs::path run = dir / "run";
  ASSERT_EQ(RunHeadstart("run " + (dir / "config.ini").string() + " --quiet --threads 1 --out " +
                         run.string())
                .exit_code,
            0);
  fs::remove(run / "results.h5");
  const CommandResult again = RunHeadstart("run " + (dir / "config.ini").string() +
                                           " --quiet --threads 1 --out " + run.string());
  EXPECT_EQ(again.exit_code, 0) << again.output;
  EXPECT_TRUE(fs::exists(run / "results.h5"));
  // Another config's run there: refused, its config.ini kept.
  fs::remove(run / "results.h5");
  const std::string stored = ReadBytes(run / "config.ini");
  const CommandResult other =
      RunHeadstart("run " + (dir / "config.ini").string() +
                   " --set run.seeds=2 --quiet --threads 1 --out " + run.string());
  EXPECT_EQ(other.exit_code, 2) << other.output;
  EXPECT_NE(other.output.find("stopped before its first checkpoint; remove"), std::string::npos)
      << other.output;
  EXPECT_EQ(ReadBytes(run / "config.ini"), stored);
}

}  // namespace
}  // namespace headstart::testing
