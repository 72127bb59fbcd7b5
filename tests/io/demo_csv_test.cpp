#include "io/demo_csv.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"

namespace headstart::io {
namespace {

namespace fs = std::filesystem;

constexpr const char* kHeader =
    "episode,ball_range_m,ball_bearing_rad,goal_range_m,goal_bearing_rad,action,reward,terminal,"
    "truncated,goal\n";

class DemoCsvTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("headstart_csv_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& text) {
    const std::string path = (dir_ / "log.csv").string();
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }
  // The InputError message of reading `text` (failing the test when it reads).
  std::string ErrorOf(const std::string& text) {
    const std::string path = Write(text);
    try {
      ReadDemoCsv(path);
    } catch (const InputError& error) {
      const std::string message = error.what();
      EXPECT_NE(message.find(path), std::string::npos) << message;
      return message;
    }
    ADD_FAILURE() << "expected InputError for\n" << text;
    return "";
  }
  fs::path dir_;
};

TEST_F(DemoCsvTest, ReadsEpisodesInOrder) {
  // Columns in another order plus an extra one; quotes, spaces, CRLF and an empty cell (not seen).
  const std::string path = Write(
      "time_s,action,episode,reward,ball_range_m,ball_bearing_rad,goal_range_m,goal_bearing_rad,"
      "terminal,truncated,goal\r\n"
      "0.0,walk_fast,7,0.0,1.5,-0.25,3.0,0.1,0,0,0\r\n"
      "0.5, \"turn_left\" ,7,0.125,,,3.0,0.2,1,0,1\r\n"
      "1.0,stop,3,-1e-3,0.3,0.5,,,0,1,0\r\n"
      "1.5,,3,,0.4,0.6,2.0,-0.1,,,\r\n");
  const std::vector<DemoCsvEpisode> episodes = ReadDemoCsv(path);
  ASSERT_EQ(episodes.size(), 2u);
  const DemoCsvEpisode& a = episodes[0];
  EXPECT_EQ(a.label, 7);
  ASSERT_EQ(a.decisions.size(), 2u);
  EXPECT_TRUE(a.goal);
  EXPECT_FALSE(a.final_observation.has_value());
  EXPECT_EQ(a.decisions[0].line, 2);
  EXPECT_EQ(a.decisions[0].action, "walk_fast");
  EXPECT_EQ(a.decisions[0].observation[0], 1.5);
  EXPECT_EQ(a.decisions[0].observation[1], -0.25);
  EXPECT_EQ(a.decisions[1].action, "turn_left");
  EXPECT_EQ(a.decisions[1].reward, 0.125);
  EXPECT_TRUE(std::isnan(a.decisions[1].observation[0]));
  EXPECT_TRUE(std::isnan(a.decisions[1].observation[1]));
  EXPECT_EQ(a.decisions[1].observation[3], 0.2);
  EXPECT_TRUE(a.decisions[1].terminal);
  const DemoCsvEpisode& b = episodes[1];
  EXPECT_EQ(b.label, 3);
  ASSERT_EQ(b.decisions.size(), 1u);
  EXPECT_EQ(b.decisions[0].reward, -1e-3);
  EXPECT_TRUE(b.decisions[0].truncated);
  EXPECT_FALSE(b.goal);
  ASSERT_TRUE(b.final_observation.has_value());
  EXPECT_EQ((*b.final_observation)[2], 2.0);
  EXPECT_EQ(b.final_line, 5);
}

TEST_F(DemoCsvTest, NumbersRoundTripExactly) {
  const std::string path = Write(std::string(kHeader) +
                                 "0,0.1,3.141592653589793,1e-300,-0,walk_slow,0.30000000000000004,"
                                 "0,0,0\n");
  const auto episodes = ReadDemoCsv(path);
  EXPECT_EQ(episodes[0].decisions[0].observation[0], 0.1);
  EXPECT_EQ(episodes[0].decisions[0].observation[1], 3.141592653589793);
  EXPECT_EQ(episodes[0].decisions[0].observation[2], 1e-300);
  EXPECT_EQ(episodes[0].decisions[0].reward, 0.30000000000000004);
}

TEST_F(DemoCsvTest, MissingColumnIsNamed) {
  const std::string message = ErrorOf(
      "episode,ball_range_m,ball_bearing_rad,goal_range_m,goal_bearing_rad,action,terminal,"
      "truncated,goal\n0,1,0,1,0,stop,0,0,0\n");
  EXPECT_NE(message.find("log.csv:1: column reward: missing from the header (required: episode, "),
            std::string::npos)
      << message;
}

TEST_F(DemoCsvTest, BadCellsNameLineAndColumn) {
  const std::string h = kHeader;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {h + "0,1,0,1,0,stop,0,0,0,0\n0,inf,0,1,0,stop,0,0,0,0\n",
       ":3: column ball_range_m: 'inf' is not finite"},
      {h + "0,1,0,1,nan,stop,0,0,0,0\n", ":2: column goal_bearing_rad: 'nan' is not finite"},
      {h + "0,-5,0,1,0,stop,0,0,0,0\n", ":2: column ball_range_m: '-5'; allowed: a range >= 0 m"},
      {h + "0,1,0,-0.1,0,stop,0,0,0,0\n", ":2: column goal_range_m: '-0.1'; allowed: a range"},
      {h + "0,1,99,1,0,stop,0,0,0,0\n",
       ":2: column ball_bearing_rad: '99'; allowed: a bearing in [-pi, pi] rad"},
      {h + "0,1,0,1,-3.2,stop,0,0,0,0\n",
       ":2: column goal_bearing_rad: '-3.2'; allowed: a bearing"},
      {h + "0,1,0,1,0,stop,1e999,0,0,0\n", ":2: column reward: '1e999' is not a number"},
      {h + "0,1,0,1,0,stop,,0,0,0\n", ":2: column reward: '' is not a number"},
      {h + "0,1,0,1,0,stop,abc,0,0,0\n", ":2: column reward: 'abc' is not a number"},
      {h + "0,1,0,1,0,stop,0,yes,0,0\n", ":2: column terminal: 'yes'; allowed: 0 or 1"},
      {h + "x,1,0,1,0,stop,0,0,0,0\n", ":2: column episode: 'x'; allowed: an integer >= 0"},
      {h + "-1,1,0,1,0,stop,0,0,0,0\n", ":2: column episode: '-1'"},
      {h + "0,1,0,1,0,stop,0,0,0,0\n1,1,0,1,0,stop,0,0,0,0\n0,1,0,1,0,stop,0,0,0,0\n",
       ":4: column episode: episode 0 continues after other episodes"},
      {h + "0,1,0,1,0,stop,0,1,0,0\n0,1,0,1,0,stop,0,0,0,0\n",
       ":3: column episode: episode 0 goes on after line 2 set terminal"},
      {h + "0,1,0,1,0,stop,0,0,0,1\n", ":2: column goal: 1 needs terminal 1"},
      {h + "0,1,0,1,0,stop,0,1,1,0\n", ":2: column truncated: 1 with terminal 1"},
      {h + "0,1,0,1,0,,,,,\n", ":2: column action: empty, but episode 0 has no decision"},
      {h + "0,1,0,1,0,stop,0,0,1,0\n0,1,0,1,0,,0,,,\n",
       ":3: column reward: must be empty on a final-observation row"},
      {h + "0,1,0,1,0,stop,0,0,1,0\n0,1,0,1,0,,,,,\n0,1,0,1,0,stop,0,0,0,0\n",
       ":4: column action: a row after episode 0's final observation (line 3"},
      {h + "0,1,0,1,0,stop,0,0,0\n", ":2: fewer cells than the header has columns"},
      {h + "0,1,0,1,0,stop,0,0,0,0,\n", ":2: more cells than the header has columns"},
      {h + "0,1,0,1,0,\"stop,0,0,0,0\n", ":2: a double quote opened in this row is not closed"},
      {h + "0,1,0,1,0,stop,0,0,0,0\n\n0,1,0,1,0,stop,0,0,0,0\n", ":3: a blank line"},
      {"\n" + h + "0,1,0,1,0,stop,0,0,0,0\n", ":1: a blank line; the header must be the first"},
      {"episode,ball_range_m\r0,1\r", ": its lines end in CR alone"},
      // Half a sighting: range without bearing or the reverse.
      {h + "0,,0.1,1,0,stop,0,0,0,0\n",
       ":2: column ball_range_m: empty but ball_bearing_rad is not; allowed: both empty"},
      {h + "0,1,0,1,,stop,0,0,0,0\n", ":2: column goal_bearing_rad: empty but goal_range_m"},
      {h, ": no decision rows after the header"},
      {h + "\n \n", ": no decision rows after the header"},
      {"", ": empty; allowed: a header line"},
  };
  for (const auto& [text, expected] : cases) {
    const std::string message = ErrorOf(text);
    EXPECT_NE(message.find(expected), std::string::npos) << message << "\nexpected: " << expected;
  }
}

// An extra newline at the end (editors, exporters) or trailing blanks are no rows.
TEST_F(DemoCsvTest, BlankLinesAtTheEndAreSkipped) {
  const std::string rows = std::string(kHeader) + "0,1,0,1,0,stop,0,0,0,0\n0,,,1,0,stop,1,1,0,0";
  for (const std::string tail : {"", "\n", "\n\n", "\r\n\r\n", "\n \t\n  "}) {
    const auto episodes = ReadDemoCsv(Write(rows + tail));
    ASSERT_EQ(episodes.size(), 1u);
    EXPECT_EQ(episodes[0].decisions.size(), 2u);
    EXPECT_TRUE(episodes[0].decisions[1].terminal);
    EXPECT_EQ(episodes[0].decisions[1].line, 3);
  }
}

TEST_F(DemoCsvTest, MissingFileIsInputError) {
  EXPECT_THROW(ReadDemoCsv((dir_ / "none.csv").string()), InputError);
  EXPECT_THROW(ReadDemoCsv(dir_.string()), InputError);
}

TEST_F(DemoCsvTest, EdgeValuesAreObservations) {
  // Zero range and bearings of exactly +-pi are what a robot can log.
  const auto episodes = ReadDemoCsv(
      Write(std::string(kHeader) + "0,0,3.141592653589793,0,-3.141592653589793,stop,0,1,0,0\n"));
  ASSERT_EQ(episodes.size(), 1u);
  EXPECT_EQ(episodes[0].decisions[0].observation[0], 0.0);
  EXPECT_EQ(episodes[0].decisions[0].observation[3], -3.141592653589793);
}

TEST_F(DemoCsvTest, BinaryFilesAreNotReadAsCsv) {
  // An HDF5 file (results.h5 or demos.h5 given by mistake) and any file with NUL bytes.
  const std::string hdf5 = ErrorOf(std::string("\x89HDF\r\n\x1a\n", 8) + "rest");
  EXPECT_NE(hdf5.find(": an HDF5 file, not a demonstrations CSV"), std::string::npos) << hdf5;
  const std::string binary = ErrorOf(std::string(kHeader) + std::string("0,1\0,0", 6));
  EXPECT_NE(binary.find(": holds NUL bytes"), std::string::npos) << binary;
}

TEST_F(DemoCsvTest, PipesAndDevicesAreRefusedUnread) {
  const std::string fifo = (dir_ / "pipe.csv").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  try {
    ReadDemoCsv(fifo);  // would block forever if it were opened
    ADD_FAILURE() << "a pipe was read";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("not a regular file"), std::string::npos)
        << error.what();
  }
  EXPECT_THROW(ReadDemoCsv("/dev/zero"), InputError);
}

}  // namespace
}  // namespace headstart::io
