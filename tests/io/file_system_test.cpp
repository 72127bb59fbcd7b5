#include "io/file_system.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "core/error.hpp"

namespace headstart::io {
namespace {

namespace fs = std::filesystem;

class FileSystemTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("headstart_fs_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  static std::string Read(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  fs::path dir_;
};

TEST_F(FileSystemTest, AtomicWriteReplacesARegularFileAndLeavesNoTemporary) {
  const std::string path = (dir_ / "out.html").string();
  std::ofstream(path) << "old";
  WriteFileBytesAtomically(path, std::string_view("new\0bytes", 9), "replay");
  EXPECT_EQ(Read(path), std::string("new\0bytes", 9));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
  // A failing check leaves the old file and no temporary.
  EXPECT_THROW(WriteFileBytesAtomically(path, "other", "replay",
                                        [](const std::string&) { throw InputError("no"); }),
               InputError);
  EXPECT_EQ(Read(path), std::string("new\0bytes", 9));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
}

TEST_F(FileSystemTest, DevicesPipesAndFoldersAreNeverReplaced) {
  const fs::path fifo = dir_ / "pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& path : {std::string("/dev/null"), fifo.string(), dir_.string()}) {
    try {
      WriteFileBytesAtomically(path, "x", "replay");
      ADD_FAILURE() << path << " was written";
    } catch (const InputError& error) {
      EXPECT_EQ(std::string(error.what()).rfind(path + ": ", 0), 0u) << error.what();
    }
  }
  EXPECT_TRUE(fs::is_fifo(fifo));
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
}

TEST_F(FileSystemTest, AnOutputThatIsAnInputUnderAnyNameIsRefused) {
  const fs::path input = dir_ / "results.h5";
  std::ofstream(input) << "data";
  fs::create_symlink(input, dir_ / "link.h5");
  for (const fs::path& out : {input, dir_ / "." / "results.h5", dir_ / "link.h5"}) {
    try {
      RequireOutputFile(out.string(), "replay", {input.string()});
      ADD_FAILURE() << out << " was accepted";
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find("an input of this command"), std::string::npos)
          << error.what();
    }
  }
  EXPECT_NO_THROW(RequireOutputFile((dir_ / "new.html").string(), "replay", {input.string()}));
  EXPECT_EQ(Read(input), "data");
}

TEST_F(FileSystemTest, AnOutputsFolderMustExist) {
  EXPECT_NO_THROW(RequireOutputFolder((dir_ / "new.h5").string(), "--out"));
  EXPECT_NO_THROW(RequireOutputFolder("new.h5", "--out"));  // the working folder
  std::ofstream(dir_ / "file") << "x";
  for (const fs::path& out : {dir_ / "missing" / "new.h5", dir_ / "file" / "new.h5"}) {
    try {
      RequireOutputFolder(out.string(), "--out");
      ADD_FAILURE() << out << " was accepted";
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find("--out " + out.string() + ": no such folder"),
                std::string::npos)
          << error.what();
    }
  }
  EXPECT_FALSE(fs::exists(dir_ / "missing"));
}

}  // namespace
}  // namespace headstart::io
