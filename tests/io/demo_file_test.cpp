#include "io/demo_file.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>

#include "core/error.hpp"
#include "io/h5.hpp"
#include "learn/encoding_text.hpp"
#include "learn/state_encoding.hpp"

namespace headstart::io {
namespace {

namespace fs = std::filesystem;

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Two dimensions of 2 bins plus not-seen: 9 states.
DemoHeader SampleHeader() {
  const learn::TabularEncoding encoding(
      {learn::BinEncoder{{0.0, 1.0, 2.0}, true}, learn::BinEncoder{{-1.0, 0.0, 1.0}, true}});
  DemoHeader h;
  h.config = "[dribble]\nrobot = robosapien\n";
  h.encoding = learn::EncodingText(encoding, {"ball_distance", "ball_bearing"});
  h.actions = {"walk_slow", "walk_fast", "turn_left"};
  h.states = encoding.states();
  h.robot = "robosapien";
  h.source = "scripted";
  h.version = "1.2.3";
  return h;
}

DemoEpisode SampleEpisode(int decisions, std::int64_t seed) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  DemoEpisode e;
  e.run_seed = seed;
  e.seed_index = 2;
  e.episode = 7;
  e.pacing = "scripted";
  e.goals = 1;
  e.final_state = 4;
  e.wall_time_utc = "2026-12-16T19:00:00Z";
  for (int i = 0; i < decisions; ++i) {
    e.observation.push_back({0.1 * i, i % 2 ? nan : -0.5, 3.0, 0.25 * i});
    e.state.push_back(i % 9);
    e.action.push_back(i % 3);
    e.reward.push_back(-0.01 * i);
    e.terminal.push_back(i + 1 == decisions ? 1 : 0);
    e.truncated.push_back(0);
  }
  return e;
}

void ExpectEqual(const DemoEpisode& a, const DemoEpisode& b) {
  EXPECT_EQ(a.run_seed, b.run_seed);
  EXPECT_EQ(a.seed_index, b.seed_index);
  EXPECT_EQ(a.episode, b.episode);
  EXPECT_EQ(a.pacing, b.pacing);
  EXPECT_EQ(a.goals, b.goals);
  EXPECT_EQ(a.final_state, b.final_state);
  EXPECT_EQ(a.wall_time_utc, b.wall_time_utc);
  ASSERT_EQ(a.observation.size(), b.observation.size());
  for (std::size_t r = 0; r < a.observation.size(); ++r) {
    for (int c = 0; c < 4; ++c) {
      const double x = a.observation[r][c], y = b.observation[r][c];
      EXPECT_TRUE(x == y || (std::isnan(x) && std::isnan(y))) << r << " " << c;
    }
  }
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.action, b.action);
  EXPECT_EQ(a.reward, b.reward);
  EXPECT_EQ(a.terminal, b.terminal);
  EXPECT_EQ(a.truncated, b.truncated);
}

// The InputError message of `f`, failing the test when it throws nothing.
std::string InputErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& error) {
    return error.what();
  }
  ADD_FAILURE() << "expected InputError";
  return "";
}

class DemoFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    // A parameterised test's name holds a '/': one folder, not a folder in a folder left behind.
    std::string name = info->name();
    std::replace(name.begin(), name.end(), '/', '_');
    dir_ =
        fs::temp_directory_path() / ("headstart_demos_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::vector<std::string> Files() const {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir_))
      names.push_back(entry.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
  // A valid two-episode file, then `edit` applied to it with the raw HDF5 layer (re-checksummed
  // at close), as another tool would write it.
  std::string Edited(const std::function<void(H5File&)>& edit) {
    const std::string path = Path("demos.h5");
    AppendDemoEpisode(path, SampleHeader(), SampleEpisode(3, 1));
    AppendDemoEpisode(path, SampleHeader(), SampleEpisode(4, 2));
    H5File file(path, H5File::Mode::kReadWrite);
    edit(file);
    file.Close();
    return path;
  }

  fs::path dir_;
};

TEST_F(DemoFileTest, RoundTripsHeaderAndEpisodes) {
  const std::string path = Path("demos.h5");
  EXPECT_EQ(AppendDemoEpisode(path, SampleHeader(), SampleEpisode(5, 11)), 0u);
  const DemoFile demos = ReadDemoFile(path);
  const DemoHeader h = SampleHeader();
  EXPECT_EQ(demos.header.config, h.config);
  EXPECT_EQ(demos.header.encoding, h.encoding);
  EXPECT_EQ(demos.header.actions, h.actions);
  EXPECT_EQ(demos.header.states, 9);
  EXPECT_EQ(demos.header.robot, "robosapien");
  EXPECT_EQ(demos.header.source, "scripted");
  EXPECT_EQ(demos.header.version, "1.2.3");
  ASSERT_EQ(demos.episodes.size(), 1u);
  ExpectEqual(demos.episodes[0], SampleEpisode(5, 11));
  // The layout other readers (h5py) see.
  const H5File file(path, H5File::Mode::kReadOnly);
  EXPECT_EQ(std::get<std::string>(file.GetAttribute("/", "format")), "headstart-demos");
  EXPECT_EQ(std::get<std::int64_t>(file.GetAttribute("/", "format_version")), 1);
  EXPECT_EQ(std::get<std::string>(file.GetAttribute("/", "actions")),
            "walk_slow\nwalk_fast\nturn_left");
  EXPECT_EQ(std::get<std::string>(file.GetAttribute("/", "observation_columns")),
            "ball_range_m\nball_bearing_rad\ngoal_range_m\ngoal_bearing_rad");
  EXPECT_EQ(std::get<std::int64_t>(file.GetAttribute("/episodes/000000", "decisions")), 5);
  EXPECT_EQ(file.ReadMatrix("/episodes/000000/observation").cols(), 4);
}

TEST_F(DemoFileTest, AppendsToAnExistingFileInOrder) {
  const std::string path = Path("demos.h5");
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(AppendDemoEpisode(path, SampleHeader(), SampleEpisode(2 + i, 100 + i)),
              static_cast<std::size_t>(i));
  }
  // A later session of another build continues the file: the version is not compared.
  DemoHeader later = SampleHeader();
  later.version = "9.9.9";
  EXPECT_EQ(AppendDemoEpisode(path, later, SampleEpisode(1, 103)), 3u);
  const DemoFile demos = ReadDemoFile(path);
  ASSERT_EQ(demos.episodes.size(), 4u);
  for (int i = 0; i < 3; ++i) ExpectEqual(demos.episodes[i], SampleEpisode(2 + i, 100 + i));
  ExpectEqual(demos.episodes[3], SampleEpisode(1, 103));
  EXPECT_EQ(demos.header.version, "1.2.3");
  EXPECT_EQ(Files(), (std::vector<std::string>{"demos.h5"}));  // no temporary left
}

TEST_F(DemoFileTest, AppendRefusesAnotherHeaderAndKeepsTheFile) {
  const std::string path = Path("demos.h5");
  AppendDemoEpisode(path, SampleHeader(), SampleEpisode(3, 1));
  const std::string before = ReadBytes(path);
  const std::vector<std::pair<std::string, std::function<void(DemoHeader&)>>> changes = {
      {"config", [](DemoHeader& h) { h.config += "beta = 1\n"; }},
      {"encoding",
       [](DemoHeader& h) {
         h.encoding = learn::EncodingText(
             learn::TabularEncoding({learn::BinEncoder{{0.0, 1.5, 2.0}, true},
                                     learn::BinEncoder{{-1.0, 0.0, 1.0}, true}}),
             {"ball_distance", "ball_bearing"});
       }},
      {"actions", [](DemoHeader& h) { h.actions[2] = "turn_right"; }},
      {"robot", [](DemoHeader& h) { h.robot = "humanoid"; }},
      {"source", [](DemoHeader& h) { h.source = "teleop"; }},
  };
  for (const auto& [attribute, change] : changes) {
    DemoHeader other = SampleHeader();
    change(other);
    const std::string message =
        InputErrorOf([&] { AppendDemoEpisode(path, other, SampleEpisode(2, 5)); });
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find("attribute " + attribute + " differs"), std::string::npos) << message;
  }
  EXPECT_EQ(ReadBytes(path), before);
  EXPECT_EQ(Files(), (std::vector<std::string>{"demos.h5"}));
}

TEST_F(DemoFileTest, TruncatedOrCorruptedFilesAreRefused) {
  const std::string path = Path("demos.h5");
  AppendDemoEpisode(path, SampleHeader(), SampleEpisode(50, 1));
  const std::string bytes = ReadBytes(path);
  std::ofstream(Path("truncated.h5"), std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  std::string flipped = bytes;
  flipped[flipped.size() / 2] ^= 0x10;
  std::ofstream(Path("flipped.h5"), std::ios::binary) << flipped;
  std::ofstream(Path("empty.h5"), std::ios::binary) << "";
  for (const std::string name : {"truncated.h5", "flipped.h5", "empty.h5", "missing.h5"}) {
    const std::string message = InputErrorOf([&] { ReadDemoFile(Path(name)); });
    EXPECT_NE(message.find(Path(name)), std::string::npos) << message;
  }
  // Appending to a damaged file refuses and keeps it as it was.
  const std::string flipped_before = ReadBytes(Path("flipped.h5"));
  InputErrorOf([&] { AppendDemoEpisode(Path("flipped.h5"), SampleHeader(), SampleEpisode(2, 1)); });
  EXPECT_EQ(ReadBytes(Path("flipped.h5")), flipped_before);
}

TEST_F(DemoFileTest, AnotherHdf5FileIsNotADemosFile) {
  const std::string path = Path("results.h5");
  WriteFileAtomically(
      path, [](H5File& file) { file.SetAttribute("/", "format_version", std::int64_t{1}); });
  const std::string message = InputErrorOf([&] { ReadDemoFile(path); });
  EXPECT_NE(message.find(path + ": /: attribute format is missing"), std::string::npos) << message;
}

struct BadContent {
  std::string name;
  std::function<void(H5File&)> edit;
  std::string expected;  // in the message, after the file's path
};

void PrintTo(const BadContent& c, std::ostream* out) { *out << c.name; }

class DemoFileBadContentTest : public DemoFileTest,
                               public ::testing::WithParamInterface<BadContent> {};

TEST_P(DemoFileBadContentTest, IsInputErrorNamingFileEpisodeAndDataset) {
  const std::string path = Edited(GetParam().edit);
  const std::string message = InputErrorOf([&] { ReadDemoFile(path); });
  EXPECT_NE(message.find(path + ": " + GetParam().expected), std::string::npos) << message;
}

INSTANTIATE_TEST_SUITE_P(
    Edits, DemoFileBadContentTest,
    ::testing::Values(
        BadContent{"ActionOutOfRange",
                   [](H5File& f) {
                     f.WriteInts("/episodes/000001/action", {0, 1, 3, 2});
                   },
                   "/episodes/000001/action: row 2 is 3; allowed: 0 to 2"},
        BadContent{"NegativeAction",
                   [](H5File& f) {
                     f.WriteInts("/episodes/000000/action", {0, -1, 2});
                   },
                   "/episodes/000000/action: row 1 is -1"},
        BadContent{"StateOutOfRange",
                   [](H5File& f) {
                     f.WriteInts("/episodes/000001/state", {0, 9, 1, 2});
                   },
                   "/episodes/000001/state: row 1 is 9; allowed: 0 to 8"},
        BadContent{"ShortDataset",
                   [](H5File& f) {
                     f.WriteInts("/episodes/000001/state", {0, 1});
                   },
                   "/episodes/000001/state: 2 rows; attribute decisions says 4"},
        BadContent{"NonFiniteReward",
                   [](H5File& f) {
                     f.WriteMatrix("/episodes/000000/reward",
                                   Eigen::Vector3d(0.0, std::nan(""), 1.0));
                   },
                   "/episodes/000000/reward: row 1 is not finite"},
        BadContent{"InfiniteObservation",
                   [](H5File& f) {
                     Eigen::MatrixXd o = Eigen::MatrixXd::Zero(3, 4);
                     o(2, 3) = INFINITY;
                     f.WriteMatrix("/episodes/000000/observation", o);
                   },
                   "/episodes/000000/observation: row 2 column goal_bearing_rad is infinite"},
        BadContent{"ThreeObservationColumns",
                   [](H5File& f) {
                     f.WriteMatrix("/episodes/000000/observation", Eigen::MatrixXd::Zero(3, 3));
                   },
                   "/episodes/000000/observation: 3 columns"},
        BadContent{"TerminalBeforeTheEnd",
                   [](H5File& f) {
                     f.WriteUint8s("/episodes/000001/terminal", {0, 1, 0, 0});
                   },
                   "/episodes/000001/terminal: row 1 is set"},
        BadContent{"TruncatedNotAFlag",
                   [](H5File& f) {
                     f.WriteInts("/episodes/000001/truncated", {0, 0, 0, 2});
                   },
                   "/episodes/000001/truncated: row 3 is 2; allowed: 0 or 1"},
        BadContent{"MissingAttribute",
                   [](H5File& f) { f.SetAttribute("/episodes/000001", "goals", std::string("1")); },
                   "/episodes/000001: attribute goals is not an integer"},
        BadContent{"GapInEpisodes", [](H5File& f) { f.CreateGroup("/episodes/000003"); },
                   "/episodes/000003: unexpected"},
        BadContent{
            "UnknownPacing",
            [](H5File& f) { f.SetAttribute("/episodes/000000", "pacing", std::string("x")); },
            "/episodes/000000: attribute pacing is \"x\""},
        BadContent{
            "FinalStateOutOfRange",
            [](H5File& f) { f.SetAttribute("/episodes/000000", "final_state", std::int64_t{99}); },
            "/episodes/000000: attribute final_state is 99"},
        BadContent{"OtherFormatVersion",
                   [](H5File& f) { f.SetAttribute("/", "format_version", std::int64_t{2}); },
                   "/: attribute format_version is 2"},
        BadContent{"StatesDisagreeWithEncoding",
                   [](H5File& f) { f.SetAttribute("/", "states", std::int64_t{10}); },
                   "/: attribute encoding: it has 9 states and attribute states says 10"},
        BadContent{"UnknownSource",
                   [](H5File& f) { f.SetAttribute("/", "source", std::string("dream")); },
                   "/: attribute source is \"dream\""}),
    [](const ::testing::TestParamInfo<BadContent>& param_info) { return param_info.param.name; });

TEST_F(DemoFileTest, AnExtraDatasetIsNoError) {
  const std::string path = Edited([](H5File& f) { f.WriteInts("/episodes/000000/extra", {1}); });
  EXPECT_EQ(ReadDemoFile(path).episodes.size(), 2u);
}

TEST_F(DemoFileTest, MissingDatasetNamesIt) {
  const std::string path = Path("demos.h5");
  AppendDemoEpisode(path, SampleHeader(), SampleEpisode(3, 1));
  {
    // Rewrite the file without the reward dataset.
    WriteFileAtomically(Path("cut.h5"), [&](H5File& out) {
      const DemoHeader h = SampleHeader();
      out.SetAttribute("/", "format", std::string("headstart-demos"));
      out.SetAttribute("/", "format_version", std::int64_t{1});
      out.SetAttribute("/", "config", h.config);
      out.SetAttribute("/", "encoding", h.encoding);
      out.SetAttribute("/", "actions", std::string("walk_slow\nwalk_fast\nturn_left"));
      out.SetAttribute(
          "/", "observation_columns",
          std::string("ball_range_m\nball_bearing_rad\ngoal_range_m\ngoal_bearing_rad"));
      out.SetAttribute("/", "states", std::int64_t{9});
      out.SetAttribute("/", "robot", h.robot);
      out.SetAttribute("/", "source", h.source);
      out.SetAttribute("/", "version", h.version);
      const std::string g = "/episodes/000000";
      out.CreateGroup(g);
      for (const char* name : {"run_seed", "seed_index", "episode", "goals", "final_state"})
        out.SetAttribute(g, name, std::int64_t{0});
      out.SetAttribute(g, "decisions", std::int64_t{1});
      out.SetAttribute(g, "pacing", std::string("turn"));
      out.SetAttribute(g, "wall_time_utc", std::string("2026-12-16T19:00:00Z"));
      out.WriteMatrix(g + "/observation", Eigen::MatrixXd::Zero(1, 4));
      out.WriteInts(g + "/state", {0});
      out.WriteInts(g + "/action", {0});
      out.WriteUint8s(g + "/terminal", {1});
      out.WriteUint8s(g + "/truncated", {0});
    });
  }
  const std::string message = InputErrorOf([&] { ReadDemoFile(Path("cut.h5")); });
  EXPECT_NE(message.find(Path("cut.h5") + ": /episodes/000000/reward: no such group or dataset"),
            std::string::npos)
      << message;
}

TEST_F(DemoFileTest, InvalidEpisodeIsRefusedBeforeAnythingIsWritten) {
  const std::string path = Path("demos.h5");
  AppendDemoEpisode(path, SampleHeader(), SampleEpisode(3, 1));
  const std::string before = ReadBytes(path);
  DemoEpisode bad = SampleEpisode(3, 2);
  bad.action[1] = 3;
  const std::string message = InputErrorOf([&] { AppendDemoEpisode(path, SampleHeader(), bad); });
  EXPECT_NE(message.find("/episodes/000001/action: row 1 is 3"), std::string::npos) << message;
  bad = SampleEpisode(3, 2);
  bad.reward.pop_back();
  InputErrorOf([&] { AppendDemoEpisode(path, SampleHeader(), bad); });
  EXPECT_EQ(ReadBytes(path), before);
  // A new file is not created by a refused first episode either.
  InputErrorOf([&] { AppendDemoEpisode(Path("new.h5"), SampleHeader(), bad); });
  EXPECT_EQ(Files(), (std::vector<std::string>{"demos.h5"}));
}

// In a child: appends a large episode with file sizes limited to `limit_bytes`; exits 0 after an
// InputError (printed), 1 after another error, 2 after none.
[[noreturn]] void AppendUnderSizeLimit(const std::string& path, rlim_t limit_bytes) {
  std::signal(SIGXFSZ, SIG_IGN);  // write(2) then fails with EFBIG instead of killing us
  const rlimit limit{limit_bytes, limit_bytes};
  if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) std::_Exit(3);
  int code = 2;
  try {
    AppendDemoEpisode(path, SampleHeader(), SampleEpisode(20000, 2));
  } catch (const InputError& error) {
    std::fprintf(stderr, "InputError: %s\n", error.what());
    code = 0;
  } catch (...) {
    code = 1;
  }
  // A "threadsafe" death-test child ran the fixture's SetUp in a folder of its own pid, which no
  // TearDown removes.
  std::error_code ignored;
  fs::remove_all(fs::path(path).parent_path(), ignored);
  std::_Exit(code);
}

// A disk that fills up during the append (RLIMIT_FSIZE in a death-test child: writes beyond the
// limit fail with EFBIG): the append is an InputError and the old file is byte for byte intact.
TEST_F(DemoFileTest, FailedAppendLeavesTheOldFileIntact) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const std::string path = Path("demos.h5");
  AppendDemoEpisode(path, SampleHeader(), SampleEpisode(20, 1));
  const std::string before = ReadBytes(path);
  EXPECT_EXIT(AppendUnderSizeLimit(path, before.size() + 4096), ::testing::ExitedWithCode(0),
              "InputError: .*demos\\.h5\\.tmp-[0-9]+: .*file too large");
  EXPECT_EQ(ReadBytes(path), before);
  EXPECT_EQ(Files(), (std::vector<std::string>{"demos.h5"}));
  EXPECT_EQ(ReadDemoFile(path).episodes.size(), 1u);
}

}  // namespace
}  // namespace headstart::io
