#include "io/config.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <tuple>

#include "core/error.hpp"

namespace headstart::io {
namespace {

namespace fs = std::filesystem;

ConfigSchema TestSchema() {
  ConfigSchema schema;
  schema.Add(StringKey("run.name", "smoke", "Name of the run."));
  schema.Add(IntKey("run.seed", 1, "1", "Base seed.", 0));
  schema.Add(IntKey("run.seeds", 5, "1", "Number of seeds.", 1, 1000));
  schema.Add(IntKey("physics.hz", 240, "Hz", "Physics steps per second.", 1, 10000));
  schema.Add(DoubleKey("physics.gravity", 9.81, "m/s^2", "Gravity.", 0, 100));
  schema.Add(DoubleKey("agent.beta", 0.5, "1", "Mixing weight.", 0, 1));
  schema.Add(StringKey("agent.kind", "motivated", "Head agent.",
                       {"uniform", "rl", "motivated", "combined"}));
  schema.Add(BoolKey("agent.learn", true, "Whether the agent learns."));
  schema.Add(NotSwept(IntKey("run.threads", 0, "1", "Threads.", 0, 64), "it sets up the run"));
  return schema;
}

class ConfigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "_" + info->name();
    for (char& c : name) {
      if (c == '/') c = '_';
    }
    dir_ = fs::temp_directory_path() / ("headstart_io_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& text) const {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }

  fs::path dir_;
  ConfigSchema schema_ = TestSchema();
};

TEST_F(ConfigTest, DefaultsAreNormalisedAndTyped) {
  const Config config = DefaultConfig(schema_);
  EXPECT_EQ(config.GetInt("physics.hz"), 240);
  EXPECT_DOUBLE_EQ(config.GetDouble("physics.gravity"), 9.81);
  EXPECT_TRUE(config.GetBool("agent.learn"));
  EXPECT_EQ(config.GetString("agent.kind"), "motivated");
  EXPECT_EQ(config.Origin("physics.hz"), "default");
  EXPECT_TRUE(config.sweep().empty());
}

TEST_F(ConfigTest, ValuesAreNormalised) {
  const std::string path = Write("a.ini",
                                 "[physics]\ngravity = 1.50\nhz = +7\n"
                                 "[agent]\nlearn = Off\nbeta = 1e-1\n"
                                 "[run]\nname = hello world\n");
  const Config config = LoadConfig(schema_, {path}, {});
  EXPECT_EQ(config.GetText("physics.gravity"), "1.5");
  EXPECT_EQ(config.GetText("physics.hz"), "7");
  EXPECT_EQ(config.GetText("agent.learn"), "false");
  EXPECT_EQ(config.GetText("agent.beta"), "0.1");
  EXPECT_EQ(config.GetString("run.name"), "hello world");
  EXPECT_EQ(config.GetDouble("agent.beta"), 0.1);
}

TEST_F(ConfigTest, WindowsLineEndingsAreAccepted) {
  const Config config = LoadConfig(
      schema_, {Write("a.ini", "[run]\r\nname = crlf\r\n\r\n[physics]\r\nhz = 7\r\n")}, {});
  EXPECT_EQ(config.GetString("run.name"), "crlf");
  EXPECT_EQ(config.Origin("physics.hz"), (dir_ / "a.ini").string() + ":5");
  EXPECT_THROW(LoadConfig(schema_, {Write("b.ini", "[physics]\r\nhz = 0\r\n")}, {}), InputError);
}

TEST_F(ConfigTest, AByteOrderMarkIsAccepted) {
  // Windows editors start UTF-8 files with one; lines keep their numbers.
  const Config config = LoadConfig(
      schema_, {Write("a.ini", "\xEF\xBB\xBF[run]\nname = bom\n[physics]\nhz = 7\n")}, {});
  EXPECT_EQ(config.GetString("run.name"), "bom");
  EXPECT_EQ(config.Origin("physics.hz"), (dir_ / "a.ini").string() + ":4");
  // Only at the start: elsewhere it is not a key's name.
  EXPECT_THROW(LoadConfig(schema_, {Write("b.ini", "[run]\n\xEF\xBB\xBFname = x\n")}, {}),
               InputError);
}

TEST_F(ConfigTest, DoublesKeepRoundTripPrecision) {
  const Config config =
      DefaultConfig(schema_).With("agent.beta", "0.333333333333333314829616256247", "test");
  EXPECT_EQ(config.GetText("agent.beta"), "0.3333333333333333");
  EXPECT_EQ(config.GetDouble("agent.beta"), 1.0 / 3.0);
}

TEST_F(ConfigTest, LaterFilesOverrideEarlierAndSetOverridesBoth) {
  const std::string a = Write("a.ini", "[physics]\nhz = 100\ngravity = 1\n[run]\nseeds = 2\n");
  const std::string b = Write("b.ini", "# second\n[physics]\nhz = 200\n[run]\nseeds = 3\n");
  const Config config = LoadConfig(schema_, {a, b}, {"physics.hz=300"});
  EXPECT_EQ(config.GetInt("physics.hz"), 300);
  EXPECT_EQ(config.Origin("physics.hz"), "--set");
  EXPECT_EQ(config.GetDouble("physics.gravity"), 1.0);
  EXPECT_EQ(config.Origin("physics.gravity"), a + ":3");
  EXPECT_EQ(config.GetInt("run.seeds"), 3);
  EXPECT_EQ(config.Origin("run.seeds"), b + ":5");
  EXPECT_EQ(config.Origin("agent.beta"), "default");
}

TEST_F(ConfigTest, SweepAxesAreValidatedReplacedAndSorted) {
  const std::string a =
      Write("a.ini", "[sweep]\nphysics.hz = 100, 200\nagent.beta = 0.25, 0.5, 1\n");
  const std::string b = Write("b.ini", "[sweep]\nagent.beta = 0.10\n");
  const Config config = LoadConfig(schema_, {a, b}, {"sweep.run.seeds=1,2"});
  ASSERT_EQ(config.sweep().size(), 3u);
  EXPECT_EQ(config.sweep()[0], (SweepAxis{"agent.beta", {"0.1"}, {}}));
  EXPECT_EQ(config.sweep()[1], (SweepAxis{"physics.hz", {"100", "200"}, {}}));
  EXPECT_EQ(config.sweep()[2], (SweepAxis{"run.seeds", {"1", "2"}, {}}));
  // Each axis knows where its list was given (for messages about one of its values).
  EXPECT_EQ(config.sweep()[0].origin, b + ":2");
  EXPECT_EQ(config.sweep()[1].origin, a + ":2");
  EXPECT_EQ(config.sweep()[2].origin, "--set sweep.run.seeds=1,2");
  // A swept key keeps its base value.
  EXPECT_EQ(config.GetInt("physics.hz"), 240);
}

TEST_F(ConfigTest, AValueSetAfterItsKeysSweepIsRefusedAndOneBeforeItIsTheBase) {
  const std::string sweep = Write("sweep.ini", "[sweep]\nagent.beta = 0.25, 0.5\n");
  const std::string value = Write("value.ini", "[agent]\nbeta = 0.75\n");
  // Before the sweep (a profile, then a sweep over it) and in the sweep's own file (as config.ini
  // writes both): the base value the sweep replaces.
  EXPECT_EQ(LoadConfig(schema_, {value, sweep}, {}).GetDouble("agent.beta"), 0.75);
  const std::string both =
      Write("both.ini", "[agent]\nbeta = 0.75\n[sweep]\nagent.beta = 0.25, 0.5\n");
  EXPECT_EQ(LoadConfig(schema_, {both}, {}).sweep().size(), 1u);
  // After it: a later file overrides an earlier one, but the sweep would win without a word.
  try {
    (void)LoadConfig(schema_, {sweep, value}, {});
    FAIL() << "expected InputError";
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_NE(
        message.find(value + ":2: agent.beta is swept by [sweep] agent.beta (" + sweep + ":2)"),
        std::string::npos)
        << message;
    EXPECT_NE(message.find("would be ignored"), std::string::npos) << message;
  }
  // A later sweep of it again is fine: the last sweep comes after the value.
  const std::string again = Write("again.ini", "[sweep]\nagent.beta = 1\n");
  EXPECT_EQ(LoadConfig(schema_, {sweep, value, again}, {}).sweep()[0].values,
            std::vector<std::string>{"1"});
}

TEST_F(ConfigTest, IntegerRangesArePrintedAsIntegers) {
  ConfigSchema schema;
  schema.Add(IntKey("run.block", 10, "1", "Episodes per block.", 1, 100000));
  schema.Add(IntKey("run.seed", 1, "1", "Seed.", 0, 9e15));
  EXPECT_NE(schema.HelpText().find("range 1 .. 100000"), std::string::npos) << schema.HelpText();
  EXPECT_NE(schema.HelpText().find("range 0 .. 9000000000000000"), std::string::npos);
  try {
    (void)LoadConfig(schema, {}, {"run.block=1e+05"});
    FAIL() << "expected InputError";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("allowed integers 1 .. 100000"), std::string::npos)
        << error.what();
  }
}

TEST_F(ConfigTest, PlaceOfNamesTheFirstKeyNotLeftAtItsDefault) {
  const std::string a = Write("a.ini", "[physics]\ngravity = 2\n");
  const Config config = LoadConfig(schema_, {a}, {});
  EXPECT_EQ(config.PlaceOf({"physics.hz", "physics.gravity"}), a + ":2");
  EXPECT_EQ(config.PlaceOf({"physics.gravity", "physics.hz"}), a + ":2");
  EXPECT_EQ(config.PlaceOf({"physics.hz", "agent.beta"}), "default");
}

TEST_F(ConfigTest, KeysThatAreNotSweepAxesAreRefusedInTheSweepWithTheReason) {
  const std::string a = Write("a.ini", "[run]\nthreads = 2\n[sweep]\nrun.threads = 1, 2\n");
  for (const auto& [files, sets, expected] :
       std::vector<std::tuple<std::vector<std::string>, std::vector<std::string>, std::string>>{
           {{a}, {}, "a.ini:4: sweep.run.threads cannot be swept: it sets up the run"},
           {{},
            {"sweep.run.threads=1,2"},
            "--set sweep.run.threads=1,2: sweep.run.threads cannot"}}) {
    try {
      (void)LoadConfig(schema_, files, sets);
      ADD_FAILURE() << "a sweep over run.threads was accepted";
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find(expected), std::string::npos) << error.what();
    }
  }
  // The key itself is set as usual, and the help says it is no axis.
  EXPECT_EQ(LoadConfig(schema_, {}, {"run.threads=3"}).GetInt("run.threads"), 3);
  EXPECT_NE(schema_.HelpText().find("run.threads (int, default 0, unit 1, range 0 .. 64, not a "
                                    "sweep axis)"),
            std::string::npos)
      << schema_.HelpText();
}

// Values that hold commas (bin edges) are swept in double quotes and written back that way.
TEST_F(ConfigTest, QuotedSweepValuesKeepTheirCommasAndRoundTrip) {
  const std::string a =
      Write("a.ini", "[sweep]\nrun.name = \"-180,-45,45,180\", plain, \"say \\\"hi\\\", ok\"\n");
  const Config config = LoadConfig(schema_, {a}, {});
  ASSERT_EQ(config.sweep().size(), 1u);
  EXPECT_EQ(config.sweep()[0].values,
            (std::vector<std::string>{"-180,-45,45,180", "plain", "say \"hi\", ok"}));
  const std::string ini = config.ToIni();
  EXPECT_NE(ini.find("run.name = \"-180,-45,45,180\", plain, \"say \\\"hi\\\", ok\"\n"),
            std::string::npos)
      << ini;
  EXPECT_EQ(LoadConfig(schema_, {Write("resolved.ini", ini)}, {}), config);
  // An unbalanced quote names the key.
  const std::string bad = Write("bad.ini", "[sweep]\nrun.name = \"a,b\n");
  try {
    LoadConfig(schema_, {bad}, {});
    ADD_FAILURE() << "accepted an unbalanced quote";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("run.name"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("double quotes"), std::string::npos) << e.what();
  }
}

TEST_F(ConfigTest, ToIniRoundTrips) {
  const std::string a = Write("a.ini",
                              "[physics]\nhz = 100\n[run]\nname =\n[agent]\nkind = rl\n"
                              "[sweep]\nagent.beta = 0.25, 0.5\n");
  const Config config = LoadConfig(schema_, {a}, {"physics.gravity=3.25", "agent.learn=no"});
  const std::string ini = config.ToIni();
  EXPECT_NE(ini.find("[physics]\ngravity = 3.25\nhz = 100\n"), std::string::npos) << ini;
  EXPECT_NE(ini.find("\n[sweep]\nagent.beta = 0.25, 0.5\n"), std::string::npos) << ini;
  EXPECT_EQ(ini.rfind("[sweep]"), ini.find('[', ini.find("[run]") + 1)) << "[sweep] comes last";
  const Config reloaded = LoadConfig(schema_, {Write("resolved.ini", ini)}, {});
  EXPECT_EQ(reloaded, config);
  EXPECT_TRUE(reloaded.Differences(config).empty());
  EXPECT_EQ(reloaded.ToIni(), ini);
  EXPECT_EQ(reloaded.GetString("run.name"), "");
}

TEST_F(ConfigTest, DifferencesNameChangedKeysAndSweeps) {
  const Config base = DefaultConfig(schema_);
  EXPECT_TRUE(base.Differences(base).empty());
  const Config changed = base.With("physics.hz", "100", "test").With("agent.kind", "rl", "test");
  EXPECT_EQ(base.Differences(changed), (std::vector<std::string>{"agent.kind", "physics.hz"}));
  EXPECT_FALSE(base == changed);
  // Same value from another origin is no difference.
  EXPECT_TRUE(base.Differences(base.With("physics.gravity", "9.810", "x")).empty());
  const Config swept = LoadConfig(schema_, {}, {"sweep.agent.beta=0.1,0.2"});
  EXPECT_EQ(base.Differences(swept), (std::vector<std::string>{"sweep.agent.beta"}));
}

TEST_F(ConfigTest, GettersRejectProgrammingErrors) {
  const Config config = DefaultConfig(schema_);
  EXPECT_THROW(config.GetInt("physics.gravity"), InternalError);
  EXPECT_THROW(config.GetDouble("physics.nope"), InternalError);
  EXPECT_THROW(config.GetString("agent.learn"), InternalError);
  EXPECT_THROW(Config().GetInt("physics.hz"), InternalError);
}

TEST_F(ConfigTest, SchemaRejectsDuplicatesAndBadDefaults) {
  ConfigSchema schema;
  schema.Add(IntKey("a.x", 1, "1", "x"));
  EXPECT_THROW(schema.Add(IntKey("a.x", 1, "1", "x")), InternalError);
  EXPECT_THROW(schema.Add(IntKey("a.y", 0, "1", "y", 1)), InternalError);
  EXPECT_THROW(schema.Add(DoubleKey("a.z", std::nan(""), "1", "z")), InternalError);
  EXPECT_THROW(schema.Add(StringKey("a.s", "c", "s", {"a", "b"})), InternalError);
  EXPECT_THROW(schema.Add(IntKey("nosection", 0, "1", "n")), InternalError);
  EXPECT_THROW(schema.Add(IntKey("sweep.x", 0, "1", "n")), InternalError);
  EXPECT_EQ(schema.keys().size(), 1u);
}

TEST_F(ConfigTest, WithNamesTheOrigin) {
  const Config config = DefaultConfig(schema_);
  try {
    (void)config.With("run.seeds", "0", "jobs/x.ini:4");
    FAIL() << "expected InputError";
  } catch (const InputError& error) {
    EXPECT_STREQ(error.what(), "jobs/x.ini:4: run.seeds = 0 is out of range: allowed 1 .. 1000");
  }
}

TEST_F(ConfigTest, HelpTextListsEveryKeyBySection) {
  const std::string help = schema_.HelpText();
  EXPECT_LT(help.find("[run]"), help.find("[physics]"));
  EXPECT_LT(help.find("[physics]"), help.find("[agent]"));
  EXPECT_NE(help.find("physics.hz (int, default 240, unit Hz, range 1 .. 10000)"),
            std::string::npos)
      << help;
  EXPECT_NE(help.find("Physics steps per second."), std::string::npos);
  EXPECT_NE(help.find("agent.kind (string, default motivated, choices uniform | rl | motivated | "
                      "combined)"),
            std::string::npos)
      << help;
  EXPECT_NE(help.find("run.seed (int, default 1, unit 1, range >= 0)"), std::string::npos) << help;
  EXPECT_NE(help.find("[sweep]"), std::string::npos);
}

// A bad input: file contents (written as a.ini, b.ini, ...; "" means the file is not created),
// --set overrides, and substrings the error message must contain.
struct BadInput {
  std::string name;
  std::vector<std::string> files;
  std::vector<std::string> sets;
  std::vector<std::string> expected;
};

void PrintTo(const BadInput& input, std::ostream* out) { *out << input.name; }

class ConfigBadInputTest : public ConfigTest, public ::testing::WithParamInterface<BadInput> {};

TEST_P(ConfigBadInputTest, ThrowsOneClearInputError) {
  const BadInput& input = GetParam();
  std::vector<std::string> paths;
  for (std::size_t i = 0; i < input.files.size(); ++i) {
    const std::string name = std::string(1, static_cast<char>('a' + i)) + ".ini";
    paths.push_back(input.files[i].empty() ? (dir_ / name).string() : Write(name, input.files[i]));
  }
  try {
    (void)LoadConfig(schema_, paths, input.sets);
    FAIL() << "expected InputError";
  } catch (const InputError& error) {
    const std::string message = error.what();
    for (const auto& expected : input.expected) {
      EXPECT_NE(message.find(expected), std::string::npos)
          << "message: " << message << "\nlacks: " << expected;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Table, ConfigBadInputTest,
    ::testing::Values(
        BadInput{"UnknownKeyWithSuggestion",
                 {"[physics]\nhz = 100\nhzz = 3\n"},
                 {},
                 {"a.ini:3: ", "unknown key physics.hzz", "did you mean physics.hz?",
                  "keys in [physics]: hz, gravity"}},
        BadInput{"KeyOfAnotherSectionIsSuggestedBeforeANearSpelling",
                 {"[physics]\nbeta = 1\n"},
                 {},
                 {"a.ini:2: ", "unknown key physics.beta", "did you mean agent.beta?"}},
        BadInput{"ControlBytesOfAKeyNameAreEscaped",
                 {"[agent]\nbe\x1b[31mta = 1\n"},
                 {},
                 {"a.ini:2: ", "unknown key agent.be\\x1b[31mta"}},
        BadInput{"UnknownSection",
                 {"[run]\nseed = 1\n[phyiscs]\nhz = 3\n"},
                 {},
                 {"a.ini:4: ", "unknown section [phyiscs]", "did you mean [physics]?",
                  "sections: agent, physics, run, sweep"}},
        BadInput{"KeyOutsideAnySection",
                 {"seed = 3\n"},
                 {},
                 {"a.ini:1: ", "seed is outside any section", "did you mean run.seed?"}},
        BadInput{"IntNotIntegral",
                 {"[physics]\nhz = 1.5\n"},
                 {},
                 {"a.ini:2: physics.hz = 1.5 is not an integer: allowed integers 1 .. 10000 (Hz)"}},
        BadInput{"IntWithTrailingText",
                 {"[physics]\nhz = 12abc\n"},
                 {},
                 {"a.ini:2: ", "physics.hz = 12abc is not an integer", "1 .. 10000"}},
        BadInput{"IntEmpty",
                 {"[physics]\nhz =\n"},
                 {},
                 {"a.ini:2: ", "physics.hz", "is not an integer", "1 .. 10000"}},
        BadInput{"IntTooLarge",
                 {"[run]\nseed = 99999999999999999999\n"},
                 {},
                 {"a.ini:2: ", "run.seed = 99999999999999999999 is out of range", ">= 0"}},
        BadInput{"DoubleNotANumber",
                 {"[physics]\ngravity = fast\n"},
                 {},
                 {"a.ini:2: ", "physics.gravity = fast is not a number",
                  "finite numbers 0 .. 100 (m/s^2)"}},
        BadInput{"BoolWrong",
                 {"[agent]\nlearn = maybe\n"},
                 {},
                 {"a.ini:2: ", "agent.learn = maybe is not a bool",
                  "true, false, 1, 0, yes, no, on, off"}},
        BadInput{"Nan",
                 {"[agent]\nbeta = nan\n"},
                 {},
                 {"a.ini:2: ", "agent.beta = nan is not a finite number", "0 .. 1"}},
        BadInput{"Inf",
                 {"[physics]\ngravity = inf\n"},
                 {},
                 {"a.ini:2: ", "physics.gravity = inf is not a finite number", "0 .. 100"}},
        BadInput{"MinusOneForMinZero",
                 {"[run]\nseed = -1\n"},
                 {},
                 {"a.ini:2: run.seed = -1 is out of range: allowed >= 0"}},
        BadInput{"OutOfRange",
                 {"# comment\n\n[physics]  # the engine\n\nhz = -3  # bad\n"},
                 {},
                 {"a.ini:5: physics.hz = -3 is out of range: allowed 1 .. 10000 (Hz)"}},
        BadInput{"BadChoice",
                 {"[agent]\nkind = greedy\n"},
                 {},
                 {"a.ini:2: ", "agent.kind = greedy is not one of the choices",
                  "uniform | rl | motivated | combined"}},
        BadInput{"MissingFile", {"[run]\nseed = 1\n", ""}, {}, {"b.ini: cannot open config file"}},
        BadInput{
            "SyntaxError",
            {"[run]\nseed = 1\nthis is not ini\n"},
            {},
            {"a.ini:3: ", "invalid line 'this is not ini'", "expected [section] or key = value"}},
        BadInput{"SemicolonComment",
                 {"[run]\n; a comment\nseed = 1\n"},
                 {},
                 {"a.ini:2: ", "invalid line '; a comment'", "comments start with #, not ;"}},
        BadInput{"DuplicateKey",
                 {"[run]\nseed = 1\n\nseed = 2\n"},
                 {},
                 {"a.ini:4: ", "duplicate key run.seed", "first set on line 2", "once per file"}},
        BadInput{"DuplicateSweepKey",
                 {"[sweep]\nagent.beta = 0.1\nagent.beta = 0.2\n"},
                 {},
                 {"a.ini:3: ", "duplicate key sweep.agent.beta"}},
        BadInput{"ErrorInSecondFile",
                 {"[run]\nseeds = 2\n", "[run]\n\nseeds = 0\n"},
                 {},
                 {"b.ini:3: run.seeds = 0 is out of range: allowed 1 .. 1000"}},
        BadInput{"SetWithoutEquals",
                 {},
                 {"physics.hz"},
                 {"--set physics.hz", "expected section.key=value"}},
        BadInput{"SetWithoutKey", {}, {"=3"}, {"--set =3", "expected section.key=value"}},
        BadInput{"SetUnknownKey",
                 {},
                 {"physics.hzz=3"},
                 {"--set physics.hzz=3", "unknown key physics.hzz", "did you mean physics.hz?"}},
        BadInput{"SetOutOfRange",
                 {},
                 {"physics.hz=0"},
                 {"--set physics.hz=0: physics.hz = 0 is out of range: allowed 1 .. 10000 (Hz)"}},
        BadInput{"SetUnwritableString",
                 {},
                 {"run.name=a#b"},
                 {"--set run.name=a#b", "cannot be written to an INI file"}},
        BadInput{"UnknownSweptKey",
                 {"[sweep]\nagent.bta = 0.1, 0.2\n"},
                 {},
                 {"a.ini:2: ", "unknown swept key agent.bta", "did you mean agent.beta?"}},
        BadInput{"BadSweptValue",
                 {"[sweep]\nagent.beta = 0.1, 2\n"},
                 {},
                 {"a.ini:2: ", "value 2 of 2", "agent.beta = 2 is out of range: allowed 0 .. 1"}},
        BadInput{"EmptySweptValue",
                 {"[sweep]\nphysics.hz = 100,\n"},
                 {},
                 {"a.ini:2: ", "value 2 of 2", "physics.hz", "1 .. 10000"}},
        BadInput{"SweptIntNotIntegral",
                 {"[sweep]\nphysics.hz = 100, 1e2\n"},
                 {},
                 {"a.ini:2: ", "physics.hz", "not an integer"}},
        BadInput{"SetBadSweptValue",
                 {},
                 {"sweep.agent.beta=0.1,nan"},
                 {"--set sweep.agent.beta=0.1,nan", "agent.beta = nan is not a finite number"}},
        BadInput{"SetUnknownSweptKey",
                 {},
                 {"sweep.agent.bta=0.1"},
                 {"--set sweep.agent.bta=0.1", "unknown swept key agent.bta",
                  "did you mean agent.beta?"}}),
    [](const ::testing::TestParamInfo<BadInput>& param_info) { return param_info.param.name; });

TEST_F(ConfigTest, RepeatedSweptValueIsRejected) {
  try {
    (void)LoadConfig(schema_, {Write("a.ini", "[sweep]\nagent.beta = 0.5, 0.50\n")}, {});
    FAIL() << "expected InputError";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("a.ini:2: [sweep] agent.beta lists 0.5 twice"),
              std::string::npos)
        << error.what();
  }
}

TEST_F(ConfigTest, ADirectoryGivenAsAConfigFileIsRefused) {
  const std::string ok = Write("a.ini", "[physics]\nhz = 100\n");
  for (const std::vector<std::string>& files :
       {std::vector<std::string>{dir_.string()}, std::vector<std::string>{ok, dir_.string()}}) {
    try {
      (void)LoadConfig(schema_, files, {});
      FAIL() << "expected InputError";
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find(dir_.string() + ": is a directory"),
                std::string::npos)
          << error.what();
    }
  }
}

TEST_F(ConfigTest, DevicesPipesAndHugeFilesAreRefusedUnread) {
  // /dev/zero would fill memory and a pipe with no writer block forever if they were read.
  const std::string fifo = (dir_ / "pipe.ini").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string huge = Write("huge.ini", "");
  fs::resize_file(huge, kMaxConfigFileBytes + 1);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"/dev/zero", "/dev/zero: not a regular file (a device, pipe or socket), not a config file"},
      {fifo, fifo + ": not a regular file"},
      {huge, huge + ": " + std::to_string(kMaxConfigFileBytes + 1) +
                 " bytes is more than a config file may hold"}};
  for (const auto& [path, expected] : cases) {
    try {
      (void)LoadConfig(schema_, {path}, {});
      ADD_FAILURE() << path << " was read";
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find(expected), std::string::npos) << error.what();
    }
  }
}

TEST_F(ConfigTest, NulBytesAndHugeValuesAreEscapedAndCutInMessages) {
  const std::string huge(1 << 20, '7');
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"run.name=ab" + std::string(1, '\0') + "cd"}, "run.name = ab\\x00cd"},
      {{"physics.hz=" + huge}, "(1048576 bytes)"},
      {{"agent.kind=" + std::string(1 << 20, 'x')}, "(1048576 bytes)"},
      {{std::string(100000, 'k') + ".x=1"}, "(100000 bytes)"},  // a name, cut as values are
      {{"agent." + std::string(100000, 'k') + "=1"}, "(100006 bytes)"},
  };
  for (const auto& [sets, expected] : cases) {
    try {
      (void)LoadConfig(schema_, {}, sets);
      FAIL() << "expected InputError";
    } catch (const InputError& error) {
      const std::string message = error.what();
      EXPECT_NE(message.find(expected), std::string::npos) << message.substr(0, 300);
      EXPECT_LT(message.size(), 1000u);
      EXPECT_EQ(message.find('\0'), std::string::npos);
    }
  }
  // A NUL inside a file's value: refused, message intact after it.
  const std::string file = Write("nul.ini", std::string("[run]\nname = a\0b\n", 17));
  try {
    (void)LoadConfig(schema_, {file}, {});
    FAIL() << "expected InputError";
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("nul.ini:2: run.name = a\\x00b"), std::string::npos) << message;
    EXPECT_NE(message.find("allowed any text"), std::string::npos) << message;
  }
}

TEST_F(ConfigTest, ListValuesCompareByTheirElements) {
  const Config spaced = LoadConfig(schema_, {}, {"run.name=a, b"});
  const Config tight = LoadConfig(schema_, {}, {"run.name=a,b"});
  EXPECT_TRUE(spaced.Differences(tight).empty());
  EXPECT_TRUE(spaced == tight);
  const Config other = LoadConfig(schema_, {}, {"run.name=a,c"});
  EXPECT_EQ(spaced.Differences(other), (std::vector<std::string>{"run.name"}));
}

}  // namespace
}  // namespace headstart::io
