#include "core/input_file.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"

namespace headstart {
namespace {

namespace fs = std::filesystem;

class InputFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("headstart_input_file_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // The InputError message of reading path (failing the test when it reads).
  static std::string ErrorOf(const std::string& path, std::uintmax_t max_bytes = 1000) {
    try {
      ReadInputFile(path, max_bytes, "thing file");
    } catch (const InputError& error) {
      return error.what();
    }
    ADD_FAILURE() << path << " was read";
    return "";
  }
  fs::path dir_;
};

TEST_F(InputFileTest, ReadsEveryByteOfARegularFile) {
  const std::string path = (dir_ / "a.txt").string();
  const std::string bytes("a\0b\r\n\xff", 6);
  std::ofstream(path, std::ios::binary) << bytes;
  EXPECT_EQ(ReadInputFile(path, 6, "thing file"), bytes);
  std::ofstream(path, std::ios::binary | std::ios::trunc);
  EXPECT_EQ(ReadInputFile(path, 0, "thing file"), "");
}

TEST_F(InputFileTest, RefusesWhatIsNotASmallRegularFile) {
  const std::string missing = (dir_ / "none.txt").string();
  EXPECT_EQ(ErrorOf(missing), missing + ": cannot open thing file (no such file)");
  EXPECT_EQ(ErrorOf(dir_.string()), dir_.string() + ": is a directory, not a thing file");
  const std::string big = (dir_ / "big.txt").string();
  std::ofstream(big, std::ios::binary) << std::string(1001, 'x');
  EXPECT_EQ(ErrorOf(big), big + ": 1001 bytes is more than a thing file may hold (1000)");
  EXPECT_EQ(ErrorOf("/dev/zero"),
            "/dev/zero: not a regular file (a device, pipe or socket), not a thing file");
  // A pipe with no writer would block an open() forever: it is refused before that.
  const std::string fifo = (dir_ / "pipe").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_NE(ErrorOf(fifo).find("not a regular file"), std::string::npos);
}

}  // namespace
}  // namespace headstart
