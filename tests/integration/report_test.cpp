// What `headstart report` writes is readable by people (terminal width) and loadable by tools
// (pandas.read_csv without options, json); command-line conveniences and refusals of `run`.

#include "io/report.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli.hpp"
#include "io/h5.hpp"

namespace headstart::testing {
namespace {

namespace fs = std::filesystem;

// One small finished run shared by the tests of this file.
const fs::path& SmokeRun() {
  static const fs::path out = [] {
    // Per process: ctest runs the tests of this file side by side, each with its own run.
    const fs::path dir = FreshDir("report") / "run";
    const CommandResult run =
        RunHeadstart("run " + Config("smoke.ini") +
                     " --set scripted.episodes=1 --seed 11 --quiet --out " + dir.string());
    EXPECT_EQ(run.exit_code, 0) << run.output;
    EXPECT_NE(run.output.find("results: " + (dir / "results.h5").string()), std::string::npos)
        << "--quiet still says where the results went: " << run.output;
    return dir;
  }();
  return out;
}

std::string Python() {
  return "/usr/bin/python3 " + std::string(HEADSTART_SOURCE_DIR) +
         "/tests/integration/read_tables.py";
}

TEST(ReportIntegration, PandasLoadsEveryCsvWithoutOptions) {
  const fs::path dir = SmokeRun();
  const fs::path csv = dir.parent_path() / "csv";
  const CommandResult written =
      RunHeadstart("report " + dir.string() + " --csv-dir " + csv.string());
  ASSERT_EQ(written.exit_code, 0) << written.output;
  ASSERT_TRUE(fs::exists(csv / "scripted_episodes.csv")) << written.output;
  // --format applies to what is printed, which with --csv-dir is only the paths.
  const CommandResult json =
      RunHeadstart("report " + dir.string() + " --csv-dir " +
                   (dir.parent_path() / "csv_json").string() + " --format json");
  EXPECT_EQ(json.exit_code, 2) << json.output;
  EXPECT_NE(json.output.find("--format json does not apply"), std::string::npos) << json.output;
  EXPECT_FALSE(fs::exists(dir.parent_path() / "csv_json"));
  const std::string one = (dir.parent_path() / "one.csv").string(),
                    long_form = (dir.parent_path() / "long.csv").string();
  ASSERT_EQ(RunCommand(HeadstartExecutable() + " report " + dir.string() +
                       " --format csv --table scripted_episodes > " + one)
                .exit_code,
            0);
  ASSERT_EQ(RunCommand(HeadstartExecutable() + " report " + dir.string() +
                       " --format csv --table scripted_episodes"
                       " --table scripted_episodes > " +
                       long_form)
                .exit_code,
            0);
  const CommandResult loaded =
      RunCommand(Python() + " --csv " + (csv / "scripted_episodes.csv").string() + " --csv " + one +
                 " --long " + long_form);
  EXPECT_EQ(loaded.exit_code, 0) << loaded.output;
  EXPECT_NE(loaded.output.find("OK"), std::string::npos) << loaded.output;
}

TEST(ReportIntegration, JsonHasStableNamesAndTypedValues) {
  const fs::path json = SmokeRun().parent_path() / "report.json";
  ASSERT_EQ(RunCommand(HeadstartExecutable() + " report " + SmokeRun().string() +
                       " --format json > " + json.string())
                .exit_code,
            0);
  const CommandResult loaded = RunCommand(Python() + " --json " + json.string());
  EXPECT_EQ(loaded.exit_code, 0) << loaded.output;
  std::ifstream in(json);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("\"name\": \"scripted_episodes\""), std::string::npos);
}

TEST(ReportIntegration, TextFitsTheWidthAndUnknownNamesAreRefused) {
  const CommandResult text = RunHeadstart("report " + SmokeRun().string() + " --width 60");
  ASSERT_EQ(text.exit_code, 0) << text.output;
  std::istringstream lines(text.output);
  for (std::string line; std::getline(lines, line);) {
    std::size_t n = 0;
    for (const unsigned char c : line) n += (c & 0xC0) != 0x80;
    EXPECT_LE(n, 60u) << line;
  }
  const CommandResult picked =
      RunHeadstart("report " + SmokeRun().string() + " --columns pose_error_m --width 200");
  EXPECT_NE(picked.output.find("pose_error_m"), std::string::npos) << picked.output;
  EXPECT_EQ(picked.output.find("ball_error_m"), std::string::npos) << picked.output;
  // A list as written with spaces after its commas.
  const CommandResult spaced = RunHeadstart("report " + SmokeRun().string() +
                                            " --columns 'pose_error_m, ball_error_m' --width 200");
  EXPECT_EQ(spaced.exit_code, 0) << spaced.output;
  EXPECT_NE(spaced.output.find("ball_error_m"), std::string::npos) << spaced.output;
  // Output that cannot be written (a full disk) is no success: exit 2, said on stderr.
  for (const std::string& command : {"report " + SmokeRun().string(), std::string("--help"),
                                     "inspect " + (SmokeRun() / "results.h5").string()}) {
    const CommandResult full =
        RunCommand("(" + HeadstartExecutable() + " " + command + " > /dev/full)");
    EXPECT_EQ(full.exit_code, 2) << command << ": " << full.output;
    EXPECT_NE(full.output.find("cannot write the output to stdout (No space left on device)"),
              std::string::npos)
        << full.output;
  }
  // A width that is no number names its range, as an out-of-range one does.
  const CommandResult wordy = RunHeadstart("report " + SmokeRun().string() + " --width wide");
  EXPECT_EQ(wordy.exit_code, 2);
  EXPECT_NE(wordy.output.find("--width takes text: longest line in characters, 20 .. 10000"),
            std::string::npos)
      << wordy.output;
  const CommandResult table = RunHeadstart("report " + SmokeRun().string() + " --table nope");
  EXPECT_EQ(table.exit_code, 2);
  EXPECT_NE(table.output.find("allowed scripted_episodes"), std::string::npos) << table.output;
  const CommandResult column = RunHeadstart("report " + SmokeRun().string() + " --columns nope");
  EXPECT_EQ(column.exit_code, 2);
  EXPECT_NE(column.output.find("--columns nope"), std::string::npos) << column.output;
  // A results file without summaries is said to be one, not reported as nothing.
  const fs::path bare = SmokeRun().parent_path() / "bare.h5";
  {
    io::H5File file(bare.string(), io::H5File::Mode::kCreate);
    file.SetAttribute("/", "format_version", io::kResultsFormatVersion);
    file.CreateGroup("/jobs");
  }
  const CommandResult empty = RunHeadstart("report " + bare.string());
  EXPECT_EQ(empty.exit_code, 2) << empty.output;
  EXPECT_NE(empty.output.find(bare.string() + ": holds no summary tables"), std::string::npos)
      << empty.output;
}

TEST(ReportIntegration, SeedAliasAndProvenanceAreRecordedAndInspected) {
  const io::H5File file((SmokeRun() / "results.h5").string(), io::H5File::Mode::kReadOnly);
  EXPECT_EQ(std::get<std::int64_t>(file.GetAttribute("/", "seed")), 11);
  EXPECT_EQ(std::get<std::string>(file.GetAttribute("/provenance", "build_type")), "Release");
  EXPECT_EQ(std::get<std::string>(file.GetAttribute("/provenance", "git_commit")).size(), 40u);
  EXPECT_EQ(file.ReadTable("/provenance/files").rows(), 3u);  // smoke.ini and two URDFs
  const CommandResult inspect = RunHeadstart("inspect " + SmokeRun().string());
  EXPECT_NE(inspect.output.find("executable_sha256 = "), std::string::npos) << inspect.output;
  EXPECT_NE(inspect.output.find("smoke.ini"), std::string::npos) << inspect.output;
}

TEST(RunCommandLine, MistakesGetASuggestion) {
  const CommandResult command = RunHeadstart("reprot x");
  EXPECT_EQ(command.exit_code, 2);
  EXPECT_NE(command.output.find("did you mean 'report'?"), std::string::npos) << command.output;
  const CommandResult assignment = RunHeadstart("run run.seeds=3");
  EXPECT_EQ(assignment.exit_code, 2);
  EXPECT_NE(assignment.output.find("did you mean --set run.seeds=3?"), std::string::npos)
      << assignment.output;
  const CommandResult force = RunHeadstart("run " + Config("smoke.ini") + " --force --dry-run");
  EXPECT_EQ(force.exit_code, 2);
  EXPECT_NE(force.output.find("--force applies to a resume only"), std::string::npos)
      << force.output;
  const CommandResult swept =
      RunHeadstart("run " + Config("dribble_imitation.ini") + " --set dribble.beta=0.5 --dry-run");
  EXPECT_EQ(swept.exit_code, 2);
  EXPECT_NE(swept.output.find("sweep.dribble.beta"), std::string::npos) << swept.output;
}

TEST(RunCommandLine, ResumeRefusesADifferentBuildUnlessForced) {
  const fs::path dir = FreshDir("resume_build") / "run";
  const std::string args =
      "run " + Config("smoke.ini") + " --set scripted.episodes=1 --quiet --out " + dir.string();
  ASSERT_EQ(RunHeadstart(args).exit_code, 0);
  // Pretend another build started it: an unfinished run whose provenance names another binary.
  fs::remove(dir / "results.h5");
  std::ifstream in(dir / "provenance.txt");
  std::stringstream text;
  text << in.rdbuf();
  in.close();
  std::string provenance = text.str();
  const auto at = provenance.find("executable_sha256 = ");
  ASSERT_NE(at, std::string::npos);
  provenance.replace(at + 20, 64, std::string(64, '0'));
  WriteFile(dir / "provenance.txt", provenance);
  const CommandResult refused = RunHeadstart(args + " --resume");
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  EXPECT_NE(refused.output.find("different build"), std::string::npos) << refused.output;
  EXPECT_NE(refused.output.find("executable_sha256"), std::string::npos) << refused.output;
  EXPECT_FALSE(fs::exists(dir / "results.h5"));
  const CommandResult forced = RunHeadstart(args + " --resume --force");
  EXPECT_EQ(forced.exit_code, 0) << forced.output;
  ASSERT_TRUE(fs::exists(dir / "results.h5"));
  // Both the folder and the results record that two builds made them.
  const std::string mixed = "executable_sha256: " + std::string(64, '0') + " -> ";
  EXPECT_NE(ReadBytes(dir / "provenance.txt").find("resumed_by_other_builds = " + mixed),
            std::string::npos)
      << ReadBytes(dir / "provenance.txt");
  const CommandResult inspect = RunHeadstart("inspect " + (dir / "results.h5").string());
  EXPECT_NE(inspect.output.find(mixed), std::string::npos) << inspect.output;
  // A forced resume that finds nothing to do records nothing.
  const std::string recorded = ReadBytes(dir / "provenance.txt");
  const CommandResult again = RunHeadstart(args + " --resume --force");
  EXPECT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("nothing to resume"), std::string::npos) << again.output;
  EXPECT_EQ(ReadBytes(dir / "provenance.txt"), recorded);
}

}  // namespace
}  // namespace headstart::testing
