#include "io/h5.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <thread>

#include "core/error.hpp"

namespace headstart::io {
namespace {

namespace fs = std::filesystem;

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

Table SampleTable() {
  Table table;
  table.columns.push_back({"episode", std::vector<std::int64_t>{0, 1, 2}});
  table.columns.push_back({"phase", std::vector<std::string>{"train", "test", ""}});
  table.columns.push_back({"return", std::vector<double>{-1.5, 0.0, 1e300}});
  table.columns.push_back({"goals", std::vector<std::int64_t>{INT64_MIN, 0, INT64_MAX}});
  return table;
}

// Content touching every kind of object and attribute.
void WriteSample(H5File& file) {
  file.SetAttribute("/", "format_version", std::int64_t{1});
  file.SetAttribute("/", "config", std::string("[run]\nseed = 1\n"));
  file.CreateGroup("/jobs/b");
  file.CreateGroup("/jobs/a");
  file.SetAttribute("/jobs/a", "beta", 0.25);
  Eigen::MatrixXd q(3, 4);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) q(r, c) = r * 10.0 + c + 0.5;
  }
  file.WriteMatrix("/jobs/a/q/q", q);
  file.WriteInts("/jobs/a/q/visits", {1, 2, 3});
  file.WriteStrings("/jobs/a/q/actions", {"post1", "ball"});
  file.WriteTable("/jobs/a/episodes", SampleTable());
  file.SetAttribute("/jobs/a/episodes", "unit_return", std::string("1"));
}

class H5Test : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    // A parameterised test's name holds a '/': one folder, not a folder in a folder left behind.
    std::string name = info->name();
    std::replace(name.begin(), name.end(), '/', '_');
    dir_ = fs::temp_directory_path() / ("headstart_io_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  // Files in the test directory other than `keep`: leftovers of a failed atomic write.
  std::vector<std::string> Others(const std::string& keep) const {
    std::vector<std::string> others;
    for (const auto& entry : fs::directory_iterator(dir_)) {
      if (entry.path().filename() != keep) others.push_back(entry.path().filename().string());
    }
    return others;
  }

  std::string WriteOld(const std::string& name) const {
    const std::string path = Path(name);
    WriteFileAtomically(
        path, [](H5File& file) { file.SetAttribute("/", "generation", std::int64_t{1}); });
    return path;
  }

  fs::path dir_;
};

TEST_F(H5Test, EveryTypeRoundTrips) {
  const std::string path = Path("all.h5");
  {
    H5File file(path, H5File::Mode::kCreate);
    EXPECT_EQ(file.path(), path);
    WriteSample(file);
    Eigen::VectorXd vector(5);
    vector << 1, -2, 3.25, 1e-300, -0.0;
    file.WriteMatrix("/vector", vector);
    file.WriteMatrix("/empty", Eigen::MatrixXd(0, 3));
    file.WriteInts("/no_ints", {});
    file.WriteStrings("/utf8", {"", "grün", "a longer string than the others"});
    file.SetAttribute("/vector", "big", std::int64_t{INT64_MIN});
    file.SetAttribute("/vector", "text", std::string(""));
    file.Close();
  }
  const H5File file(path, H5File::Mode::kReadOnly);
  EXPECT_EQ(std::get<std::int64_t>(file.GetAttribute("/", "format_version")), 1);
  EXPECT_EQ(std::get<std::string>(file.GetAttribute("/", "config")), "[run]\nseed = 1\n");
  EXPECT_EQ(std::get<double>(file.GetAttribute("/jobs/a", "beta")), 0.25);
  EXPECT_EQ(std::get<std::int64_t>(file.GetAttribute("/vector", "big")), INT64_MIN);
  EXPECT_EQ(std::get<std::string>(file.GetAttribute("/vector", "text")), "");
  const Eigen::MatrixXd q = file.ReadMatrix("/jobs/a/q/q");
  ASSERT_EQ(q.rows(), 3);
  ASSERT_EQ(q.cols(), 4);
  EXPECT_EQ(q(2, 1), 21.5);
  EXPECT_EQ(q(0, 3), 3.5);
  const Eigen::MatrixXd vector = file.ReadMatrix("/vector");
  ASSERT_EQ(vector.rows(), 5);
  ASSERT_EQ(vector.cols(), 1);
  EXPECT_EQ(vector(3, 0), 1e-300);
  EXPECT_TRUE(std::signbit(vector(4, 0)));
  EXPECT_EQ(file.ReadMatrix("/empty").rows(), 0);
  EXPECT_EQ(file.ReadMatrix("/empty").cols(), 3);
  EXPECT_EQ(file.ReadInts("/jobs/a/q/visits"), (std::vector<std::int64_t>{1, 2, 3}));
  EXPECT_TRUE(file.ReadInts("/no_ints").empty());
  EXPECT_EQ(file.ReadStrings("/jobs/a/q/actions"), (std::vector<std::string>{"post1", "ball"}));
  EXPECT_EQ(file.ReadStrings("/utf8"),
            (std::vector<std::string>{"", "grün", "a longer string than the others"}));
}

TEST_F(H5Test, TablesRoundTrip) {
  const std::string path = Path("table.h5");
  {
    H5File file(path, H5File::Mode::kCreate);
    file.WriteTable("/jobs/x/episodes", SampleTable());
    Table empty;
    empty.columns.push_back({"episode", std::vector<std::int64_t>{}});
    empty.columns.push_back({"phase", std::vector<std::string>{}});
    file.WriteTable("/empty", empty);
    file.Close();
  }
  const H5File file(path, H5File::Mode::kReadOnly);
  const Table table = file.ReadTable("/jobs/x/episodes");
  ASSERT_EQ(table.columns.size(), 4u);
  EXPECT_EQ(table.rows(), 3u);
  const Table expected = SampleTable();
  for (std::size_t c = 0; c < expected.columns.size(); ++c) {
    EXPECT_EQ(table.columns[c].name, expected.columns[c].name);
    EXPECT_EQ(table.columns[c].values, expected.columns[c].values) << expected.columns[c].name;
  }
  ASSERT_NE(table.Find("phase"), nullptr);
  EXPECT_EQ(table.Find("missing"), nullptr);
  const Table empty = file.ReadTable("/empty");
  EXPECT_EQ(empty.columns.size(), 2u);
  EXPECT_EQ(empty.rows(), 0u);
  EXPECT_THROW(file.ReadMatrix("/empty"), InputError);
}

TEST_F(H5Test, TableColumnsMustHaveOneLength) {
  H5File file(Path("bad.h5"), H5File::Mode::kCreate);
  Table table;
  table.columns.push_back({"a", std::vector<std::int64_t>{1, 2}});
  table.columns.push_back({"b", std::vector<double>{1.0}});
  EXPECT_THROW(file.WriteTable("/t", table), InternalError);
  EXPECT_THROW(file.WriteTable("/t", Table{}), InternalError);
}

TEST_F(H5Test, GroupsChildrenAndAttributeNamesAreSorted) {
  H5File file(Path("groups.h5"), H5File::Mode::kCreate);
  WriteSample(file);
  file.CreateGroup("/jobs/a");  // existing: no-op
  EXPECT_TRUE(file.Exists("/"));
  EXPECT_TRUE(file.Exists("/jobs/a/q/visits"));
  EXPECT_FALSE(file.Exists("/jobs/c"));
  EXPECT_FALSE(file.Exists("/nothing/below"));
  EXPECT_EQ(file.Children("/"), (std::vector<std::string>{"jobs"}));
  EXPECT_EQ(file.Children("/jobs"), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(file.Children("/jobs/a"), (std::vector<std::string>{"episodes", "q"}));
  EXPECT_EQ(file.Children("/jobs/a/q"), (std::vector<std::string>{"actions", "q", "visits"}));
  EXPECT_EQ(file.AttributeNames("/"), (std::vector<std::string>{"config", "format_version"}));
  EXPECT_TRUE(file.AttributeNames("/jobs/b").empty());
  file.SetAttribute("/jobs/a", "beta", std::string("replaced"));
  EXPECT_EQ(std::get<std::string>(file.GetAttribute("/jobs/a", "beta")), "replaced");
  file.WriteInts("/jobs/a/q/visits", {7});
  EXPECT_EQ(file.ReadInts("/jobs/a/q/visits"), (std::vector<std::int64_t>{7}));
}

TEST_F(H5Test, MissingObjectsAreInputErrorsNamingFileAndObject) {
  const std::string path = Path("objects.h5");
  H5File file(path, H5File::Mode::kCreate);
  WriteSample(file);
  const auto expect_error = [&](const auto& call, const std::string& object) {
    try {
      call();
      ADD_FAILURE() << "expected InputError for " << object;
    } catch (const InputError& error) {
      const std::string message = error.what();
      EXPECT_NE(message.find(path), std::string::npos) << message;
      EXPECT_NE(message.find(object), std::string::npos) << message;
    }
  };
  expect_error([&] { file.ReadMatrix("/jobs/a/nope"); }, "/jobs/a/nope");
  expect_error([&] { file.ReadInts("/jobs/a/q/q"); }, "/jobs/a/q/q");
  expect_error([&] { file.ReadTable("/jobs/a/q/q"); }, "/jobs/a/q/q");
  expect_error([&] { file.ReadStrings("/jobs/a"); }, "/jobs/a");
  expect_error([&] { file.Children("/jobs/a/q/q"); }, "/jobs/a/q/q");
  expect_error([&] { file.GetAttribute("/jobs/a", "gamma"); }, "gamma");
  expect_error([&] { file.GetAttribute("/jobs/z", "beta"); }, "/jobs/z");
}

TEST_F(H5Test, IdenticalContentGivesIdenticalBytes) {
  const std::time_t start = std::time(nullptr);
  WriteFileAtomically(Path("one.h5"), WriteSample);
  // Cross a second boundary so that any recorded timestamp would differ.
  while (std::time(nullptr) == start) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  WriteFileAtomically(Path("two.h5"), WriteSample);
  const std::string one = ReadBytes(Path("one.h5"));
  EXPECT_GT(one.size(), 1000u);
  EXPECT_TRUE(one == ReadBytes(Path("two.h5")));
}

TEST_F(H5Test, OpeningBadFilesThrowsInputErrorNamingThePath) {
  const std::string good = Path("good.h5");
  WriteFileAtomically(good, WriteSample);
  const std::string bytes = ReadBytes(good);
  const std::string truncated = Path("truncated.h5");
  WriteBytes(truncated, bytes.substr(0, bytes.size() / 2));
  const std::string text = Path("text.h5");
  WriteBytes(text, "this is not HDF5\n");
  const std::string empty = Path("empty.h5");
  WriteBytes(empty, "");
  for (const auto& path : {truncated, text, empty, Path("missing.h5"), dir_.string()}) {
    for (const auto mode : {H5File::Mode::kReadOnly, H5File::Mode::kReadWrite}) {
      try {
        H5File file(path, mode);
        ADD_FAILURE() << "expected InputError for " << path;
      } catch (const InputError& error) {
        const std::string message = error.what();
        EXPECT_EQ(message.rfind(path + ": cannot open HDF5 file: ", 0), 0u) << message;
      }
    }
  }
}

TEST_F(H5Test, ClosedFilesRefuseWork) {
  H5File file(Path("closed.h5"), H5File::Mode::kCreate);
  file.Close();
  file.Close();  // a second Close is harmless
  EXPECT_THROW(file.CreateGroup("/x"), InternalError);
  H5File moved(std::move(file));
  EXPECT_EQ(moved.path(), Path("closed.h5"));
}

TEST_F(H5Test, ReadOnlyFilesRefuseWritesAndReadWriteFilesAcceptThem) {
  const std::string path = Path("rw.h5");
  WriteFileAtomically(path, WriteSample);
  {
    H5File file(path, H5File::Mode::kReadOnly);
    EXPECT_THROW(file.WriteInts("/x", {1}), InternalError);
    // HDF5 refuses a second open of the same file: a programming error, not the user's.
    EXPECT_THROW(H5File(path, H5File::Mode::kReadWrite), InternalError);
  }
  {
    H5File file(path, H5File::Mode::kReadWrite);
    file.WriteInts("/jobs/b/added", {4, 5});
    file.Close();
  }
  const H5File file(path, H5File::Mode::kReadOnly);
  EXPECT_EQ(file.ReadInts("/jobs/b/added"), (std::vector<std::int64_t>{4, 5}));
  EXPECT_EQ(file.ReadInts("/jobs/a/q/visits"), (std::vector<std::int64_t>{1, 2, 3}));
}

TEST_F(H5Test, AtomicWriteReplacesAfterVerify) {
  const std::string path = WriteOld("run.h5");
  bool verified = false;
  WriteFileAtomically(
      path, [](H5File& file) { file.SetAttribute("/", "generation", std::int64_t{2}); },
      [&](const H5File& file) {
        verified = std::get<std::int64_t>(file.GetAttribute("/", "generation")) == 2;
      });
  EXPECT_TRUE(verified);
  const H5File file(path, H5File::Mode::kReadOnly);
  EXPECT_EQ(std::get<std::int64_t>(file.GetAttribute("/", "generation")), 2);
  EXPECT_TRUE(Others("run.h5").empty());
}

// ---- whole-file checksum ---------------------------------------------------------------------

std::string ErrorOpening(const std::string& path) {
  try {
    const H5File file(path, H5File::Mode::kReadOnly);
    (void)file.AttributeNames("/");
  } catch (const InputError& error) {
    return error.what();
  }
  return "";
}

TEST_F(H5Test, AtomicFilesCarryAChecksumThatEveryFlippedBitBreaks) {
  const std::string path = Path("sealed.h5");
  WriteFileAtomically(path, WriteSample);
  const std::string bytes = ReadBytes(path);
  ASSERT_EQ(bytes.substr(0, 8), "HSCHECK1");
  ASSERT_EQ(ErrorOpening(path), "");
  // Flips in the checksum block, the HDF5 superblock, metadata and data: all refused by name.
  std::srand(5);
  for (int trial = 0; trial < 40; ++trial) {
    std::string damaged = bytes;
    const std::size_t at = trial < 3 ? static_cast<std::size_t>(trial * 9)
                                     : static_cast<std::size_t>(std::rand()) % damaged.size();
    damaged[at] = static_cast<char>(damaged[at] ^ (1 << (trial % 8)));
    WriteBytes(Path("damaged.h5"), damaged);
    const std::string error = ErrorOpening(Path("damaged.h5"));
    EXPECT_NE(error.find(Path("damaged.h5")), std::string::npos) << at << ": " << error;
    EXPECT_NE(error.find("damaged"), std::string::npos) << at << ": " << error;
  }
  WriteBytes(Path("short.h5"), bytes.substr(0, bytes.size() - 1));
  EXPECT_NE(ErrorOpening(Path("short.h5")).find("truncated or extended"), std::string::npos);
  std::string block = bytes;
  std::fill(block.begin(), block.begin() + 8, 'x');
  WriteBytes(Path("block.h5"), block);
  EXPECT_NE(ErrorOpening(Path("block.h5")).find("checksum block is overwritten"),
            std::string::npos);
}

TEST_F(H5Test, ReadWriteOfAChecksummedFileWritesANewChecksum) {
  const std::string path = WriteOld("sealed.h5");
  {
    H5File file(path, H5File::Mode::kReadWrite);
    file.SetAttribute("/", "generation", std::int64_t{3});
    file.Close();
  }
  EXPECT_EQ(ErrorOpening(path), "");
  const H5File file(path, H5File::Mode::kReadOnly);
  EXPECT_EQ(std::get<std::int64_t>(file.GetAttribute("/", "generation")), 3);
}

TEST_F(H5Test, FilesWithoutAChecksumStillRead) {
  const std::string path = Path("plain.h5");
  {
    H5File file(path, H5File::Mode::kCreate);
    WriteSample(file);
    file.Close();
  }
  EXPECT_EQ(ReadBytes(path).substr(1, 3), "HDF");
  EXPECT_EQ(ErrorOpening(path), "");
}

TEST_F(H5Test, AtomicWriteKeepsOldFileWhenFillThrows) {
  const std::string path = WriteOld("run.h5");
  const std::string before = ReadBytes(path);
  EXPECT_THROW(WriteFileAtomically(path,
                                   [](H5File& file) {
                                     file.WriteInts("/partial", {1, 2, 3});
                                     throw std::runtime_error("fill failed");
                                   }),
               std::runtime_error);
  EXPECT_EQ(ReadBytes(path), before);
  EXPECT_TRUE(Others("run.h5").empty());
}

TEST_F(H5Test, AtomicWriteKeepsOldFileWhenVerifyThrows) {
  const std::string path = WriteOld("run.h5");
  const std::string before = ReadBytes(path);
  EXPECT_THROW(WriteFileAtomically(
                   path, [](H5File& file) { file.WriteInts("/x", {1}); },
                   [](const H5File& file) { (void)file.ReadInts("/not_written"); }),
               InputError);
  EXPECT_EQ(ReadBytes(path), before);
  EXPECT_TRUE(Others("run.h5").empty());
}

TEST_F(H5Test, UnwritableDirectoryIsInputError) {
  // Tests run as root, where permissions do not stop writes: a regular file as the directory does.
  const std::string not_a_directory = Path("regular_file");
  WriteBytes(not_a_directory, "x");
  for (const auto& path : {not_a_directory + "/run.h5", Path("missing_dir/run.h5")}) {
    try {
      WriteFileAtomically(path, WriteSample);
      ADD_FAILURE() << "expected InputError for " << path;
    } catch (const InputError& error) {
      const std::string message = error.what();
      EXPECT_NE(message.find(path), std::string::npos) << message;
      EXPECT_TRUE(message.find("not a directory") != std::string::npos ||
                  message.find("no such file or directory") != std::string::npos)
          << message;
    }
  }
  EXPECT_EQ(Others("regular_file"), (std::vector<std::string>{}));
}

// Reports how a write ended on stderr and exits: 0 for InputError, 1 for another error, 2 for none.
// Run in death-test children: libhdf5 1.10 leaks a buffer when a file whose writes failed is
// closed, which LeakSanitizer would report against the test. A "threadsafe" child runs the
// fixture's SetUp again, in a folder of its own pid that no TearDown removes: `scratch` goes first.
[[noreturn]] void ExitWithOutcome(const fs::path& scratch, const std::function<void()>& write) {
  int code = 2;
  try {
    write();
    std::fprintf(stderr, "no error\n");
  } catch (const InputError& error) {
    std::fprintf(stderr, "InputError: %s\n", error.what());
    code = 0;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "other error: %s\n", error.what());
    code = 1;
  }
  std::error_code ignored;
  fs::remove_all(scratch, ignored);
  std::_Exit(code);
}

TEST_F(H5Test, FullDeviceIsInputError) {
  // /dev/full accepts the open and fails every write with ENOSPC, as a full disk does.
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full on this system";
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(ExitWithOutcome(dir_,
                              [] {
                                H5File file("/dev/full", H5File::Mode::kCreate);
                                file.WriteMatrix("/m", Eigen::MatrixXd::Ones(100, 100));
                                file.Close();
                              }),
              ::testing::ExitedWithCode(0),
              "InputError: /dev/full: cannot .*: no space left on device");
}

Eigen::MatrixXd Wavy(Eigen::Index rows, Eigen::Index cols) {
  Eigen::MatrixXd values(rows, cols);
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    values.data()[i] = std::sin(0.001 * static_cast<double>(i));
  }
  return values;
}

// A disk filling up, simulated with RLIMIT_FSIZE in a child: write(2) fails with EFBIG beyond the
// limit. Each fill makes libhdf5 notice at another step: in H5Dwrite (more data than the chunk
// cache holds), in H5Dclose (the cached chunks), or only in H5Fflush (metadata alone).
struct SizeLimitCase {
  std::string name;
  rlim_t limit_bytes;
  std::function<void(H5File&)> fill;
  std::string failing_step;
};

void PrintTo(const SizeLimitCase& input, std::ostream* out) { *out << input.name; }

class H5SizeLimitTest : public H5Test, public ::testing::WithParamInterface<SizeLimitCase> {};

TEST_P(H5SizeLimitTest, IsInputErrorAndKeepsOldFile) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const std::string path = WriteOld("run.h5");
  const std::string before = ReadBytes(path);
  EXPECT_EXIT(
      ExitWithOutcome(dir_,
                      [&] {
                        std::signal(SIGXFSZ, SIG_IGN);  // write(2) then fails instead of killing us
                        const rlimit limit{GetParam().limit_bytes, GetParam().limit_bytes};
                        if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) std::_Exit(3);
                        WriteFileAtomically(path, GetParam().fill);
                      }),
      ::testing::ExitedWithCode(0),
      "InputError: .*run\\.h5\\.tmp-[0-9]+: .*" + GetParam().failing_step + ": file too large");
  EXPECT_EQ(ReadBytes(path), before);
  EXPECT_TRUE(Others("run.h5").empty());
}

INSTANTIATE_TEST_SUITE_P(
    Fills, H5SizeLimitTest,
    ::testing::Values(SizeLimitCase{"BeyondChunkCache", 256 * 1024,
                                    [](H5File& file) { file.WriteMatrix("/big", Wavy(400, 1000)); },
                                    "cannot write dataset"},
                      SizeLimitCase{
                          "WithinChunkCache", 64 * 1024,
                          [](H5File& file) { file.WriteMatrix("/cached", Wavy(100, 100)); },
                          "cannot close"},
                      SizeLimitCase{"MetadataOnly", 4 * 1024,
                                    [](H5File& file) {
                                      for (int i = 0; i < 20; ++i) {
                                        const std::string group = "/jobs/" + std::to_string(i);
                                        file.CreateGroup(group);
                                        file.SetAttribute(group, "note", std::string(100, 'x'));
                                      }
                                    },
                                    "cannot flush HDF5 file"}),
    [](const ::testing::TestParamInfo<SizeLimitCase>& param_info) {
      return param_info.param.name;
    });

}  // namespace
}  // namespace headstart::io
