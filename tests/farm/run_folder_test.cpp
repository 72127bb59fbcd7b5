// The output-folder policy without the executable: what a new run, a resume and
// --resume-if-present accept and refuse, the folder lock, stale temporaries, path limits.

#include "farm/run_folder.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <vector>

#include "core/error.hpp"
#include "farm/experiment.hpp"

namespace headstart::farm {
namespace {

namespace fs = std::filesystem;

// The folders this test program made, removed when it exits (passed or failed).
struct MadeFolders {
  std::vector<fs::path> paths;
  ~MadeFolders() {
    std::error_code ignored;
    for (const fs::path& path : paths) fs::remove_all(path, ignored);
  }
};

fs::path Fresh(const std::string& name) {
  static MadeFolders made;
  const fs::path dir =
      fs::temp_directory_path() / ("headstart_folder_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  made.paths.push_back(dir);
  return dir;
}

io::Config Config() { return io::DefaultConfig(ExperimentSchema()).With("run.seeds", "2", "test"); }

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void Touch(const fs::path& path) { std::ofstream(path) << "x"; }

// A pid that certainly belongs to no process: a child that has exited and been reaped.
pid_t DeadPid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);
  return child;
}

TEST(RunFolder, ANewRunCreatesTheFolderAndItsConfig) {
  const fs::path dir = Fresh("new") / "nested";
  const RunFolder folder(dir, Config(), FolderMode::kStart, 40);
  EXPECT_FALSE(folder.resuming());
  EXPECT_FALSE(folder.complete());
  EXPECT_TRUE(fs::is_directory(dir / "jobs"));
  const io::Config stored = io::LoadConfig(ExperimentSchema(), {(dir / "config.ini").string()}, {});
  EXPECT_TRUE(stored == Config());
}

TEST(RunFolder, ASecondUserOfTheFolderIsRefusedNamingTheHolder) {
  const fs::path dir = Fresh("lock");
  {
    const RunFolder first(dir, Config(), FolderMode::kStart, 40);
    const std::string pid = "pid " + std::to_string(::getpid());
    EXPECT_NE(ErrorOf([&] { RunFolder(dir, Config(), FolderMode::kResume, 40); }).find(pid),
              std::string::npos);
    EXPECT_NE(ErrorOf([&] { RunFolder(dir, Config(), FolderMode::kStart, 40); }).find("in use"),
              std::string::npos);
  }
  // Released with its holder.
  const RunFolder resumed(dir, Config(), FolderMode::kResume, 40);
  EXPECT_TRUE(resumed.resuming());
}

TEST(RunFolder, ANewRunRefusesAFolderWithResultsOrCheckpoints) {
  const fs::path dir = Fresh("refuse");
  { const RunFolder first(dir, Config(), FolderMode::kStart, 40); }
  Touch(dir / "jobs" / "scripted-chase-s00.h5");
  EXPECT_NE(ErrorOf([&] { RunFolder(dir, Config(), FolderMode::kStart, 40); }).find("add --resume"),
            std::string::npos);
  fs::remove_all(dir / "jobs");
  Touch(dir / "results.h5");
  EXPECT_NE(ErrorOf([&] { RunFolder(dir, Config(), FolderMode::kStart, 40); }).find("finished run"),
            std::string::npos);
  // A resume of a finished run has nothing to do.
  const RunFolder done(dir, Config(), FolderMode::kResume, 40);
  EXPECT_TRUE(done.complete());
}

TEST(RunFolder, AResumeNeedsTheRunsConfig) {
  const fs::path dir = Fresh("resume");
  EXPECT_NE(
      ErrorOf([&] { RunFolder(dir, Config(), FolderMode::kResume, 40); }).find("no config.ini"),
      std::string::npos);
  EXPECT_FALSE(fs::exists(dir));  // a failed resume creates nothing
  { const RunFolder first(dir, Config(), FolderMode::kStart, 40); }
  const std::string error = ErrorOf(
      [&] { RunFolder(dir, Config().With("run.seed", "9", "--set"), FolderMode::kResume, 40); });
  EXPECT_NE(error.find("run.seed: run has 1, now 9"), std::string::npos) << error;
  // Keys that do not affect results may change.
  const RunFolder resumed(dir, Config().With("run.threads", "3", "--set"), FolderMode::kResume, 40);
  EXPECT_TRUE(resumed.resuming());
}

TEST(RunFolder, ResumeIfPresentStartsOrResumes) {
  const fs::path dir = Fresh("if_present");
  {
    const RunFolder first(dir, Config(), FolderMode::kResumeIfPresent, 40);
    EXPECT_FALSE(first.resuming());
    EXPECT_TRUE(fs::exists(dir / "config.ini"));
  }
  const RunFolder second(dir, Config(), FolderMode::kResumeIfPresent, 40);
  EXPECT_TRUE(second.resuming());
}

TEST(RunFolder, RemovesTemporariesOfDeadProcessesOnly) {
  const fs::path dir = Fresh("temporaries");
  { const RunFolder first(dir, Config(), FolderMode::kStart, 40); }
  const std::string dead = std::to_string(DeadPid());
  const std::string alive = std::to_string(::getppid());
  Touch(dir / ("results.h5.tmp-" + dead));
  Touch(dir / "jobs" / ("head-rl-s00.h5.tmp-" + dead));
  Touch(dir / "jobs" / ("head-rl-s01.h5.tmp-" + alive));
  const RunFolder resumed(dir, Config(), FolderMode::kResume, 40);
  EXPECT_FALSE(fs::exists(dir / ("results.h5.tmp-" + dead)));
  EXPECT_FALSE(fs::exists(dir / "jobs" / ("head-rl-s00.h5.tmp-" + dead)));
  EXPECT_TRUE(fs::exists(dir / "jobs" / ("head-rl-s01.h5.tmp-" + alive)));
  // Only one file's (teleop's demos.h5 in a folder of the user's): their own stay.
  Touch(dir / ("demos.h5.tmp-" + dead));
  Touch(dir / ("notes.tmp-" + dead));
  EXPECT_EQ(RemoveStaleTemporaries(dir, "demos.h5"), 1);
  EXPECT_FALSE(fs::exists(dir / ("demos.h5.tmp-" + dead)));
  EXPECT_TRUE(fs::exists(dir / ("notes.tmp-" + dead)));
}

TEST(RunFolder, RefusesPathsTheFileSystemCannotHold) {
  const fs::path base = Fresh("long");
  const std::string long_name(300, 'a');
  EXPECT_NE(ErrorOf([&] {
              RunFolder(base / long_name, Config(), FolderMode::kStart, 40);
            }).find("300 bytes"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(base));
  EXPECT_NE(ErrorOf([&] { RunFolder(base, Config(), FolderMode::kStart, 400); }).find("400 bytes"),
            std::string::npos);
  fs::path deep = base;
  for (int i = 0; i < 20; ++i) deep /= std::string(250, 'b');
  EXPECT_NE(
      ErrorOf([&] { RunFolder(deep, Config(), FolderMode::kStart, 40); }).find("the system allows"),
      std::string::npos);
}

}  // namespace
}  // namespace headstart::farm
