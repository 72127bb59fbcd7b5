#pragma once
// A folder of this test process's own files: ctest runs every test as its own process, two or
// more at a time, so files under fixed names in the temp folder would be shared between them.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>

namespace headstart::farm {

/// TMPDIR/headstart_farm_test_PID, made on first use and removed when the process exits.
inline const std::filesystem::path& ProcessDir() {
  static const struct Dir {
    std::filesystem::path path = std::filesystem::path(::testing::TempDir()) /
                                 ("headstart_farm_test_" + std::to_string(::getpid()));
    Dir() { std::filesystem::create_directories(path); }
    ~Dir() {
      std::error_code ignored;
      std::filesystem::remove_all(path, ignored);
    }
  } dir;
  return dir.path;
}

}  // namespace headstart::farm
