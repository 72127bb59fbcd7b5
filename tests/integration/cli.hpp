#pragma once
// Runs the built headstart executable and captures its output and exit code.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace headstart::testing {

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

inline std::string HeadstartExecutable() {
  return std::string(HEADSTART_BINARY_DIR) + "/src/app/headstart";
}

inline CommandResult RunCommand(const std::string& command) {
  CommandResult result;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer{};
  while (fgets(buffer.data(), buffer.size(), pipe)) result.output += buffer.data();
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

inline CommandResult RunHeadstart(const std::string& args) {
  return RunCommand(HeadstartExecutable() + " " + args);
}

/// The folders FreshDir made in this test process: removed at exit when every test passed, kept
/// for a look otherwise.
struct FreshDirs {
  std::vector<std::filesystem::path> paths;
  ~FreshDirs() {
    if (!::testing::UnitTest::GetInstance()->Passed()) return;
    std::error_code ignored;
    for (const auto& path : paths) std::filesystem::remove_all(path, ignored);
  }
};

/// A fresh empty folder under the system temp dir, named by the test process (so that test runs
/// of several checkouts at once never share one).
inline std::filesystem::path FreshDir(const std::string& name) {
  static FreshDirs made;
  const auto dir = std::filesystem::temp_directory_path() /
                   ("headstart_it_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  made.paths.push_back(dir);
  return dir;
}

inline std::string WriteFile(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path) << text;
  return path.string();
}

inline std::string ReadBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline std::string Config(const std::string& name) {
  return std::string(HEADSTART_SOURCE_DIR) + "/configs/" + name;
}

}  // namespace headstart::testing
