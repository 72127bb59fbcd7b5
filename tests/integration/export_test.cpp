// `headstart export` and `headstart inspect` end to end on a synthetic results.h5: both policy
// kinds are written and described, and every bad input exits 2 with a message naming the problem.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "../policy/synthetic_results.hpp"
#include "cli.hpp"
#include "core/random.hpp"
#include "io/h5.hpp"
#include "io/policy_file.hpp"
#include "io/provenance.hpp"

namespace headstart::testing {
namespace {

namespace fs = std::filesystem;

class ExportIntegration : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = FreshDir(std::string("export_") +
                    ::testing::UnitTest::GetInstance()->current_test_info()->name());
    results_ = (dir_ / "results.h5").string();
    WriteSyntheticResults(results_, MakeTabularJob(1), MakeFourierJob(2),
                          MakeFourierJob(3, learn::FourierSet::kFull));
    // The provenance a run writes: this build's, and the config file it read.
    const std::string config = (dir_ / "run.ini").string();
    std::ofstream(config) << "[run]\nseeds = 1\n";
    io::Provenance provenance = io::BuildProvenance();
    io::AddFile(provenance, "config", config);
    io::H5File file(results_, io::H5File::Mode::kReadWrite);
    io::WriteProvenance(file, provenance);
    file.Close();
  }
  CommandResult Export(const std::string& job, const std::string& out) {
    return RunHeadstart("export " + results_ + " --job " + job + " --out " + out);
  }
  static void ExpectParts(const CommandResult& result, const std::vector<std::string>& parts) {
    for (const auto& part : parts)
      EXPECT_NE(result.output.find(part), std::string::npos) << part << " in:\n" << result.output;
  }
  fs::path dir_;
  std::string results_;
};

TEST_F(ExportIntegration, ExportsBothKindsAndInspectDescribesThem) {
  const std::string table = (dir_ / "dribble.policy").string(),
                    head = (dir_ / "head.policy").string();
  const CommandResult t = Export("dribble-q-s0", table);
  ASSERT_EQ(t.exit_code, 0) << t.output;
  ExpectParts(t, {"wrote " + table});
  const CommandResult h = Export("head-rl-s0", head);
  ASSERT_EQ(h.exit_code, 0) << h.output;
  EXPECT_EQ(io::ReadPolicyFile(table).kind, io::PolicyData::Kind::kTabular);
  EXPECT_EQ(io::ReadPolicyFile(head).kind, io::PolicyData::Kind::kFourier);

  const CommandResult ti = RunHeadstart("inspect " + table);
  ASSERT_EQ(ti.exit_code, 0) << ti.output;
  ExpectParts(
      ti,
      {"headstart policy, format version 2", "tabular Q", "robot: robosapien", "task: dribble",
       "job: dribble-q-s0", "walk_slow walk_fast turn_left turn_right stop", "ball_bearing: 6 bins",
       "120 states x 5 actions",
       // the provenance of the run, as its results.h5 recorded it
       "provenance of the run that learned it", "git_commit = ", "build_type = ", "file config "});
  const CommandResult hi = RunHeadstart("inspect " + head);
  ASSERT_EQ(hi.exit_code, 0) << hi.output;
  ExpectParts(hi, {"Fourier linear Q", "robot: kidsize", "post1 post2 post3 post4 ball",
                   "goal_a_distance: sigmoid", "decoupled, order 30, tau 10, 301 features"});
  // The name does not decide: a policy without the .policy suffix is still recognised.
  fs::copy_file(head, dir_ / "head.bin");
  const CommandResult renamed = RunHeadstart("inspect " + (dir_ / "head.bin").string());
  ASSERT_EQ(renamed.exit_code, 0) << renamed.output;
  ExpectParts(renamed, {"Fourier linear Q"});
}

TEST_F(ExportIntegration, InspectOfResultsListsJobsAgentsAndExportableValues) {
  for (const std::string& target : {results_, dir_.string()}) {
    const CommandResult r = RunHeadstart("inspect " + target);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    ExpectParts(
        r, {"headstart results", "4 jobs", "dribble-q-s0: task dribble, agent q, robot robosapien",
            "head-uniform-s0: task head_actuation, agent uniform", "exportable policies",
            "dribble-q-s0: tabular Q, 120 states x 5 actions",
            "head-full-s0: Fourier linear Q, 5 actions x 125 features"});
  }
}

TEST_F(ExportIntegration, BadInputExitsTwoWithAClearMessage) {
  const std::string out = (dir_ / "x.policy").string();
  struct Case {
    std::string args;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {"export /nonexistent/results.h5 --job a --out " + out,
       {"/nonexistent/results.h5", "no such file"}},
      {"export " + results_ + " --job dribble-q-s7 --out " + out,
       {"no job 'dribble-q-s7'", "dribble-q-s0", "head-rl-s0"}},
      {"export " + results_ + " --job head-uniform-s0 --out " + out,
       {"head-uniform-s0", "no learned values", "curves"}},
      {"export " + results_ + " --out " + out, {"--job"}},
      {"export " + results_ + " --job dribble-q-s0", {"--out"}},
      {"export --job dribble-q-s0 --out " + out, {"results"}},
      {"export " + results_ + " --job dribble-q-s0 --out " + results_, {"results file itself"}},
      {"export " + results_ + " --job dribble-q-s0 --out /nonexistent-dir/x.policy",
       {"/nonexistent-dir/x.policy"}},
      {"inspect /nonexistent/file.policy", {"/nonexistent/file.policy"}},
      {"inspect", {"inspect needs a file"}},
  };
  for (const Case& c : cases) {
    const CommandResult r = RunHeadstart(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.output;
    ExpectParts(r, c.parts);
  }
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(ExportIntegration, DamagedOrForeignFilesAreRefusedByInspect) {
  const std::string policy = (dir_ / "dribble.policy").string();
  ASSERT_EQ(Export("dribble-q-s0", policy).exit_code, 0);
  std::fstream file(policy, std::ios::in | std::ios::out | std::ios::binary);
  file.seekp(100);
  file.put('\x7f');
  file.close();
  const CommandResult damaged = RunHeadstart("inspect " + policy);
  EXPECT_EQ(damaged.exit_code, 2) << damaged.output;
  ExpectParts(damaged, {policy, "checksum mismatch"});

  const std::string text = WriteFile(dir_ / "notes.txt", "not a policy\n");
  const CommandResult foreign = RunHeadstart("inspect " + text);
  EXPECT_EQ(foreign.exit_code, 2) << foreign.output;
  ExpectParts(foreign, {text});
}

TEST_F(ExportIntegration, RandomlyDamagedResultsExitTwoNamingTheFileAndNeverCrash) {
  std::ifstream in(results_, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  RandomStream random(60);
  for (int trial = 0; trial < 60; ++trial) {
    std::string damaged = bytes;
    const int count = 1 + static_cast<int>(random.Index(8));
    for (int i = 0; i < count; ++i) {
      const std::size_t at = random.Index(damaged.size());
      damaged[at] = static_cast<char>(damaged[at] ^ (1 + random.Index(255)));
    }
    const std::string copy = (dir_ / ("damaged" + std::to_string(trial) + ".h5")).string();
    std::ofstream(copy, std::ios::binary) << damaged;
    const std::string command = trial % 3 == 0   ? "inspect " + copy
                                : trial % 3 == 1 ? "report " + copy
                                                 : "export " + copy + " --job dribble-q-s0 --out " +
                                                       (dir_ / "x.policy").string();
    const CommandResult r = RunHeadstart(command);
    EXPECT_EQ(r.exit_code, 2) << command << "\n" << r.output;
    ExpectParts(r, {copy});
  }
  EXPECT_FALSE(fs::exists(dir_ / "x.policy"));
}

// Without the checksum block (stripped by h5unjam, or written by another tool) libhdf5 parses a
// damaged file unchecked and can crash inside it: such reads run in a child process, so a crash
// is exit 2 naming the file. Every outcome is 0 (the flip hit unused bytes) or 2, never a signal.
TEST_F(ExportIntegration, DamagedFilesWithoutTheChecksumBlockNeverCrash) {
  const std::string unchecked = (dir_ / "unchecked.h5").string();
  const CommandResult unjam = RunCommand("h5unjam -i " + results_ + " -o " + unchecked);
  ASSERT_EQ(unjam.exit_code, 0) << unjam.output;
  ASSERT_TRUE(io::IsUncheckedHdf5(unchecked));
  ASSERT_FALSE(io::IsUncheckedHdf5(results_));
  EXPECT_EQ(RunHeadstart("inspect " + unchecked).exit_code, 0) << "undamaged, it reads";
  std::ifstream in(unchecked, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  RandomStream random(61);
  int refused = 0;
  for (int trial = 0; trial < 120; ++trial) {
    std::string damaged = bytes;
    const std::size_t at = random.Index(damaged.size());
    damaged[at] = static_cast<char>(damaged[at] ^ (1 + random.Index(255)));
    const std::string copy = (dir_ / ("unchecked" + std::to_string(trial) + ".h5")).string();
    std::ofstream(copy, std::ios::binary) << damaged;
    const std::string command = trial % 2 == 0
                                    ? "inspect " + copy
                                    : "export " + copy + " --job dribble-q-s0 --out " +
                                          (dir_ / ("y" + std::to_string(trial))).string();
    const CommandResult r = RunHeadstart(command);
    ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 2) << command << "\n" << r.output;
    if (r.exit_code == 2) {
      ++refused;
      ExpectParts(r, {copy});
    }
    fs::remove(copy);
  }
  EXPECT_GT(refused, 0) << "no flip was noticed: the damage did not reach the metadata";
}

TEST_F(ExportIntegration, ForeignHdf5AndUnknownFormatVersionsExitTwo) {
  const std::string foreign = (dir_ / "foreign.h5").string();
  io::WriteFileAtomically(foreign, [](io::H5File& file) {
    file.SetAttribute("/", "title", std::string("someone else's data"));
    file.WriteMatrix("/data", MatX::Constant(2, 2, 1.0));
  });
  const std::string future = (dir_ / "future.h5").string();
  io::WriteFileAtomically(future, [](io::H5File& file) {
    file.SetAttribute("/", "format_version", std::int64_t{99});
    file.CreateGroup("/jobs/dribble-q-s0");
  });
  for (const auto& [file, part] : std::vector<std::pair<std::string, std::string>>{
           {foreign, "not a headstart results file"}, {future, "format_version 99"}}) {
    for (const std::string& command :
         {"report " + file, "inspect " + file,
          "export " + file + " --job dribble-q-s0 --out " + (dir_ / "x.policy").string()}) {
      const CommandResult r = RunHeadstart(command);
      EXPECT_EQ(r.exit_code, 2) << command << "\n" << r.output;
      ExpectParts(r, {file, part});
    }
  }
}

TEST_F(ExportIntegration, InspectOfAFileThatIsNeitherSaysWhatItExpected) {
  const std::string text =
      WriteFile(dir_ / "notes.txt", "just some notes, long enough to be a file\n");
  const CommandResult r = RunHeadstart("inspect " + text);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  ExpectParts(r, {text, "neither a headstart policy file", "nor a results.h5"});
  // An empty file was called an empty HDF5 file; a pipe blocked inspect in its open.
  const std::string empty = WriteFile(dir_ / "empty.policy", "");
  const CommandResult nothing = RunHeadstart("inspect " + empty);
  EXPECT_EQ(nothing.exit_code, 2) << nothing.output;
  ExpectParts(nothing, {empty, "the file is empty", "neither a headstart policy file"});
  const std::string fifo = (dir_ / "pipe.policy").string();
  ASSERT_EQ(RunCommand("mkfifo " + fifo).exit_code, 0);
  const CommandResult pipe = RunCommand("timeout 20 " + HeadstartExecutable() + " inspect " + fifo);
  EXPECT_EQ(pipe.exit_code, 2) << pipe.output;
  ExpectParts(pipe, {fifo, "not a regular file"});
}

TEST_F(ExportIntegration, HelpDescribesTheOptions) {
  const CommandResult help = RunHeadstart("export --help");
  EXPECT_EQ(help.exit_code, 0) << help.output;
  ExpectParts(help, {"--job", "--out", "policy.hpp"});
}

}  // namespace
}  // namespace headstart::testing
