// The child process that reads HDF5 files without the checksum block: a crash inside it is an
// InputError naming the file, a closed pipe passes through as 128 + SIGPIPE, errors are reported
// as main() reports them, and a checksummed file is read in this process.

#include "app/unchecked_read.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "io/h5.hpp"

namespace headstart::app {
namespace {

namespace fs = std::filesystem;

class UncheckedRead : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("headstart_unchecked_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    unchecked_ = (dir_ / "unchecked.h5").string();
    {
      io::H5File file(unchecked_, io::H5File::Mode::kCreate);  // no checksum block
      file.SetAttribute("/", "format_version", std::int64_t{1});
      file.Close();
    }
    sealed_ = (dir_ / "sealed.h5").string();
    io::WriteFileAtomically(sealed_, [](io::H5File& file) {
      file.SetAttribute("/", "format_version", std::int64_t{1});
    });
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  std::string unchecked_, sealed_;
};

TEST_F(UncheckedRead, ACrashInTheChildIsAnInputErrorNamingTheFile) {
  ASSERT_TRUE(io::IsUncheckedHdf5(unchecked_));
  try {
    ReadPossiblyUncheckedHdf5(unchecked_, [] {
      std::raise(SIGSEGV);
      return 0;
    });
    FAIL() << "a segfault in the child was not reported";
  } catch (const InputError& error) {
    const std::string what = error.what();
    EXPECT_EQ(what.rfind(unchecked_ + ": reading it crashed libhdf5 (signal 11)", 0), 0u) << what;
  }
}

TEST_F(UncheckedRead, TheChildsExitCodeAndOtherSignalsPassThrough) {
  EXPECT_EQ(ReadPossiblyUncheckedHdf5(unchecked_, [] { return 0; }), 0);
  // Bad input inside the child: reported as main() would, exit 2.
  EXPECT_EQ(ReadPossiblyUncheckedHdf5(unchecked_, []() -> int { throw InputError("bad"); }), 2);
  EXPECT_EQ(ReadPossiblyUncheckedHdf5(unchecked_, []() -> int { throw 7; }), 1);
  // A reader that closed the pipe is no fault of the file.
  EXPECT_EQ(ReadPossiblyUncheckedHdf5(unchecked_,
                                      [] {
                                        std::raise(SIGPIPE);
                                        return 0;
                                      }),
            128 + SIGPIPE);
}

TEST_F(UncheckedRead, ACheckedFileIsReadInThisProcess) {
  ASSERT_FALSE(io::IsUncheckedHdf5(sealed_));
  int calls = 0;
  EXPECT_EQ(ReadPossiblyUncheckedHdf5(sealed_,
                                      [&] {
                                        ++calls;
                                        return 0;
                                      }),
            0);
  EXPECT_EQ(calls, 1);
  // In the child the same body changes the child's copy only.
  EXPECT_EQ(ReadPossiblyUncheckedHdf5(unchecked_,
                                      [&] {
                                        ++calls;
                                        return 0;
                                      }),
            0);
  EXPECT_EQ(calls, 1);
  // Another tool's file with a user block of its own (not headstart's) is unchecked too.
  const std::string other = (dir_ / "other.h5").string();
  std::ofstream(other, std::ios::binary) << std::string(1024, '\0') << "\x89HDF";
  EXPECT_TRUE(io::IsUncheckedHdf5(other));
}

}  // namespace
}  // namespace headstart::app
