// Overnight runs that survive: SIGTERM and kill -9 at various moments, then --resume, must give the
// results.h5 of an uninterrupted run; a changed config is refused; bad output folders exit 2.

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>

#include "cli.hpp"
#include "io/h5.hpp"

namespace headstart::testing {
namespace {

namespace fs = std::filesystem;

// Short episodes, a checkpoint after every episode: plenty of moments to be interrupted at.
std::string Args() {
  return Config("smoke.ini") +
         " --set scripted.episodes=12 --set scripted.episode_seconds=4"
         " --set checkpoint.episodes=1 --quiet";
}

// h5diff over everything but wall-clock figures; exit code 0 means identical.
CommandResult CompareResults(const fs::path& a, const fs::path& b) {
  std::string excludes = " --exclude-path /timing";
  io::H5File file(a.string(), io::H5File::Mode::kReadOnly);
  for (const auto& job : file.Children("/jobs"))
    excludes += " --exclude-path /jobs/" + job + "/timing";
  return RunCommand("h5diff -q" + excludes + " " + a.string() + " " + b.string());
}

// A learning job whose state (Fourier weights, novelty model, calibrated Wundt curve) must survive.
std::string HeadArgs() {
  return Config("head_actuation.ini") +
         " --set run.seeds=2 --set head.agents=rl,combined --set head.order=8"
         " --set head.soccer_episodes=2 --set head.soccer_decisions=6 --set head.fixed_episodes=8"
         " --set head.fixed_decisions=4 --set head.test_positions=3 --set head.test_decisions=5"
         " --set head.wundt_calibrate=true --set head.calibration_decisions=8"
         " --set checkpoint.episodes=1 --quiet";
}

// The uninterrupted run's results and its wall time: the moments to interrupt a run at are
// fractions of it, so that they fall inside the run on a fast machine and on a sanitizer build
// alike (fixed moments of 0.15-1 s all came after the end once a run took 0.24 s).
struct ReferenceRun {
  fs::path dir;
  double wall_s = 0.0;
};

ReferenceRun UninterruptedRun(const std::string& args, const std::string& name) {
  const fs::path dir = FreshDir(name + "_reference");
  const auto start = std::chrono::steady_clock::now();
  const CommandResult run = RunHeadstart("run " + args + " --threads 2 --out " + dir.string());
  const std::chrono::duration<double> wall = std::chrono::steady_clock::now() - start;
  EXPECT_EQ(run.exit_code, 0) << run.output;
  return {dir, wall.count()};
}

const ReferenceRun& Uninterrupted() {
  static const ReferenceRun run = UninterruptedRun(Args(), "resume");
  return run;
}

// Starts a run in the background, sends `signal` after `seconds`, waits, and returns its exit code.
int RunAndSignal(const fs::path& out, const std::string& signal, double seconds, int threads,
                 const std::string& args = Args()) {
  const std::string command = HeadstartExecutable() + " run " + args + " --threads " +
                              std::to_string(threads) + " --out " + out.string();
  // The moment counts from when the run has started (its config.ini exists), so a slow start-up
  // (a sanitizer build) does not turn every case into a kill before anything was written.
  const std::string started = "for i in $(seq 1 600); do [ -e " + (out / "config.ini").string() +
                              " ] && break; sleep 0.05; done; ";
  const CommandResult run = RunCommand("bash -c '" + command + " & pid=$!; " + started + "sleep " +
                                       std::to_string(seconds) + "; kill -" + signal +
                                       " $pid 2>/dev/null; wait $pid; echo rc=$?'");
  const auto at = run.output.rfind("rc=");
  return at == std::string::npos ? -1 : std::stoi(run.output.substr(at + 3));
}

class SignalResumeTest : public ::testing::TestWithParam<std::tuple<std::string, double>> {};

TEST_P(SignalResumeTest, ResumedRunEqualsUninterrupted) {
  const auto& [signal, fraction] = GetParam();
  const fs::path out =
      FreshDir("resume_" + signal + std::to_string(static_cast<int>(fraction * 100)));
  const int code = RunAndSignal(out, signal, fraction * Uninterrupted().wall_s, 2);
  if (signal == "TERM") {
    // Either it finished before the signal, or it checkpointed and said how to resume.
    EXPECT_TRUE(code == 130 || code == 0) << code;
  }
  const bool finished_before_the_signal_took = fs::exists(out / "results.h5");
  if (!finished_before_the_signal_took) {
    EXPECT_FALSE(fs::exists(out / "results.h5.tmp"));
    // Every checkpoint left behind is whole: the resume below reads each one.
    const CommandResult resume =
        RunHeadstart("run " + Args() + " --threads 1 --resume --out " + out.string());
    ASSERT_EQ(resume.exit_code, 0) << resume.output;
  }
  const CommandResult diff = CompareResults(Uninterrupted().dir / "results.h5", out / "results.h5");
  EXPECT_EQ(diff.exit_code, 0) << diff.output;
  // The checkpoints are removed once results.h5 is written. Only a KILL landing between the two
  // steps (results.h5 whole, as compared above) can leave them behind; TERM lets the run finish.
  if (signal == "TERM" || !finished_before_the_signal_took) {
    EXPECT_FALSE(fs::exists(out / "jobs"));
  }
  if (finished_before_the_signal_took) GTEST_SKIP() << "the run finished before the signal";
}

// Moments as fractions of the uninterrupted run's wall time, counted from the run's start (its
// config.ini): up to 0.6, since the wall time includes start-up and writing results.h5.
INSTANTIATE_TEST_SUITE_P(
    Moments, SignalResumeTest,
    ::testing::Values(std::make_tuple("TERM", 0.1), std::make_tuple("TERM", 0.3),
                      std::make_tuple("TERM", 0.55), std::make_tuple("KILL", 0.15),
                      std::make_tuple("KILL", 0.4), std::make_tuple("KILL", 0.6)),
    [](const auto& param_info) {
      return std::get<0>(param_info.param) + "_" +
             std::to_string(static_cast<int>(std::get<1>(param_info.param) * 100)) + "pc";
    });

TEST(Resume, ALearningJobResumesToTheSameWeightsAndCurves) {
  const ReferenceRun reference = UninterruptedRun(HeadArgs(), "head_resume");
  int resumed = 0;
  for (const double fraction : {0.3, 0.6}) {
    for (const std::string signal : {"TERM", "KILL"}) {
      const fs::path out =
          FreshDir("head_resume_" + signal + std::to_string(static_cast<int>(fraction * 100)));
      RunAndSignal(out, signal, fraction * reference.wall_s, 2, HeadArgs());
      if (!fs::exists(out / "results.h5")) {
        const CommandResult resume =
            RunHeadstart("run " + HeadArgs() + " --threads 1 --resume --out " + out.string());
        ASSERT_EQ(resume.exit_code, 0) << resume.output;
        ++resumed;
      }
      const CommandResult diff = CompareResults(reference.dir / "results.h5", out / "results.h5");
      EXPECT_EQ(diff.exit_code, 0)
          << signal << " at " << fraction << " of the run: " << diff.output;
    }
  }
  // Otherwise nothing above was resumed: the runs would all have finished before their signal.
  EXPECT_GT(resumed, 0) << "every run finished before its signal";
}

TEST(Resume, AHalfWrittenCheckpointFromAKillIsIgnored) {
  const fs::path out = FreshDir("resume_partial");
  RunAndSignal(out, "KILL", 0.3 * Uninterrupted().wall_s, 1);
  if (fs::exists(out / "results.h5")) GTEST_SKIP() << "the run finished before the kill";
  // What a kill during a checkpoint write leaves: a temporary file next to the real one.
  WriteFile(out / "jobs" / "scripted-chase-s00.h5.tmp-99999", "half an HDF5 file");
  const CommandResult resume = RunHeadstart("run " + Args() + " --resume --out " + out.string());
  ASSERT_EQ(resume.exit_code, 0) << resume.output;
  EXPECT_EQ(CompareResults(Uninterrupted().dir / "results.h5", out / "results.h5").exit_code, 0);
}

TEST(Resume, ResultsAreIdenticalForOneTwoAndThreeThreads) {
  for (int threads : {1, 3}) {
    const fs::path out = FreshDir("threads_" + std::to_string(threads));
    ASSERT_EQ(RunHeadstart("run " + Args() + " --threads " + std::to_string(threads) + " --out " +
                           out.string())
                  .exit_code,
              0);
    EXPECT_EQ(CompareResults(Uninterrupted().dir / "results.h5", out / "results.h5").exit_code, 0)
        << threads;
  }
}

TEST(Resume, AChangedConfigIsRefusedNamingTheKeys) {
  const fs::path out = FreshDir("resume_changed");
  RunAndSignal(out, "TERM", 0.2 * Uninterrupted().wall_s, 1);
  if (fs::exists(out / "results.h5")) GTEST_SKIP() << "the run finished before the signal";
  const CommandResult resume = RunHeadstart(
      "run " + Args() + " --set physics.solver_iterations=20 --resume --out " + out.string());
  EXPECT_EQ(resume.exit_code, 2) << resume.output;
  EXPECT_NE(resume.output.find("physics.solver_iterations"), std::string::npos) << resume.output;
  // Keys that never change results may differ.
  const CommandResult allowed = RunHeadstart(
      "run " + Args() + " --set checkpoint.episodes=3 --threads 1 --resume --out " + out.string());
  EXPECT_EQ(allowed.exit_code, 0) << allowed.output;
}

TEST(Resume, AnUnfinishedRunNeedsResumeAndResumeNeedsARun) {
  const fs::path out = FreshDir("resume_needed");
  RunAndSignal(out, "TERM", 0.2 * Uninterrupted().wall_s, 1);
  if (fs::exists(out / "results.h5")) GTEST_SKIP() << "the run finished before the signal";
  const CommandResult again = RunHeadstart("run " + Args() + " --out " + out.string());
  EXPECT_EQ(again.exit_code, 2) << again.output;
  EXPECT_NE(again.output.find("--resume"), std::string::npos) << again.output;
  const CommandResult nothing =
      RunHeadstart("run " + Args() + " --resume --out " + (out / "nothing").string());
  EXPECT_EQ(nothing.exit_code, 2) << nothing.output;
}

TEST(OutputFolder, AnUnwritableFolderExitsTwo) {
  const fs::path dir = FreshDir("unwritable");
  WriteFile(dir / "a_file", "not a folder");
  const CommandResult run =
      RunHeadstart("run " + Args() + " --out " + (dir / "a_file" / "run").string());
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find("a_file"), std::string::npos) << run.output;
}

TEST(OutputFolder, AFullDiskExitsTwoAndLeavesNoResults) {
  // A file-size limit makes writes past it fail like a full disk (EFBIG); SIGXFSZ is ignored so
  // the write returns the error instead of killing the process.
  const fs::path out = FreshDir("full");
  // libhdf5 leaks the buffers of a file whose flush failed; that is the library's, not ours, so the
  // leak checker of a sanitizer build is off for this one run.
  const CommandResult run =
      RunCommand("bash -c 'trap \"\" XFSZ; ulimit -f 16; ASAN_OPTIONS=detect_leaks=0 " +
                 HeadstartExecutable() + " run " + Args() + " --out " + out.string() + "'");
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_FALSE(fs::exists(out / "results.h5"));
}

}  // namespace
}  // namespace headstart::testing
