// Shards on one machine: three `run --shard K/3` processes and `merge` give the results.h5 of a
// one-process run; merge refuses missing, unfinished and mismatched shards naming them, writing
// nothing; a requeued shard (--resume-if-present) continues from its checkpoints.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "cli.hpp"
#include "io/h5.hpp"

namespace headstart::testing {
namespace {

namespace fs = std::filesystem;

// Scripted play over a swept friction (so there are several sweep points) and a small dribble
// part with an expert and its learners (so components have more than one job).
std::string Args() {
  return Config("smoke.ini") +
         " --set scripted.episodes=3 --set run.seeds=2 --set checkpoint.episodes=1"
         " --set sweep.physics.ground_friction=0.6,0.8 --set dribble.enabled=true"
         " --set dribble.agents=rl,imitative --set dribble.expert=rl --set "
         "dribble.expert_episodes=4"
         " --set dribble.eval_episodes=2 --set dribble.episodes=4 --set dribble.block=2 --quiet";
}

CommandResult CompareResults(const fs::path& a, const fs::path& b) {
  // Provenance is compared too: the merge records the shards' build and inputs, which are the
  // one-process run's (same build, same files, same host).
  std::string excludes = " --exclude-path /timing";
  io::H5File file(a.string(), io::H5File::Mode::kReadOnly);
  for (const auto& job : file.Children("/jobs"))
    excludes += " --exclude-path /jobs/" + job + "/timing";
  return RunCommand("h5diff -q" + excludes + " " + a.string() + " " + b.string());
}

const fs::path& Reference() {
  static const fs::path dir = [] {
    const fs::path out = FreshDir("shard_reference");
    const CommandResult run = RunHeadstart("run " + Args() + " --threads 2 --out " + out.string());
    EXPECT_EQ(run.exit_code, 0) << run.output;
    return out;
  }();
  return dir;
}

void RunShards(const fs::path& out, int count, const std::string& extra = "") {
  for (int k = 1; k <= count; ++k) {
    const CommandResult shard =
        RunHeadstart("run " + Args() + extra + " --threads 1 --shard " + std::to_string(k) + "/" +
                     std::to_string(count) + " --out " + out.string());
    ASSERT_EQ(shard.exit_code, 0) << shard.output;
  }
}

TEST(Shards, MergedShardsEqualTheOneProcessRun) {
  const fs::path out = FreshDir("shards_merge");
  RunShards(out, 3);
  for (int k = 1; k <= 3; ++k) {
    EXPECT_TRUE(fs::exists(out / ("shard-" + std::to_string(k) + "-of-3") / "shard.h5")) << k;
  }
  const CommandResult merge = RunHeadstart("merge " + out.string() + " --quiet");
  ASSERT_EQ(merge.exit_code, 0) << merge.output;
  const CommandResult diff = CompareResults(Reference() / "results.h5", out / "results.h5");
  EXPECT_EQ(diff.exit_code, 0) << diff.output;
  // The report of the merged run is the one-process run's.
  EXPECT_EQ(RunHeadstart("report " + out.string()).output,
            RunHeadstart("report " + Reference().string()).output);
  // A second merge would overwrite: refused.
  EXPECT_EQ(RunHeadstart("merge " + out.string()).exit_code, 2);
  // A finished shard asked to resume (a requeue after it ended) has nothing to do.
  const CommandResult again =
      RunHeadstart("run " + Args() + " --shard 2/3 --resume-if-present --out " + out.string());
  EXPECT_EQ(again.exit_code, 0) << again.output;
}

TEST(Shards, MergeRefusesIncompleteOrMismatchedShardsAndWritesNothing) {
  const fs::path out = FreshDir("shards_refuse");
  // Missing: only shards 1 and 3 of 3.
  for (const char* k : {"1", "3"}) {
    ASSERT_EQ(
        RunHeadstart("run " + Args() + " --shard " + k + "/3 --out " + out.string()).exit_code, 0);
  }
  CommandResult merge = RunHeadstart("merge " + out.string());
  EXPECT_EQ(merge.exit_code, 2) << merge.output;
  EXPECT_NE(merge.output.find("missing shards 2/3"), std::string::npos) << merge.output;
  EXPECT_FALSE(fs::exists(out / "results.h5"));
  // report of a shard, or of the shards' folder before the merge, says to merge the folder.
  const CommandResult shard = RunHeadstart("report " + (out / "shard-1-of-3").string());
  EXPECT_EQ(shard.exit_code, 2) << shard.output;
  EXPECT_NE(shard.output.find("shard 1 of 3 of a sharded run"), std::string::npos) << shard.output;
  EXPECT_NE(shard.output.find("headstart merge " + out.string() + " once every shard"),
            std::string::npos)
      << shard.output;
  const CommandResult inside = RunCommand("cd " + (out / "shard-1-of-3").string() + " && " +
                                          HeadstartExecutable() + " report .");
  EXPECT_NE(inside.output.find("shard 1 of 3 of a sharded run"), std::string::npos)
      << inside.output;
  EXPECT_NE(inside.output.find("headstart merge .. once"), std::string::npos) << inside.output;
  const CommandResult unmerged = RunHeadstart("report " + out.string());
  EXPECT_EQ(unmerged.exit_code, 2) << unmerged.output;
  EXPECT_NE(unmerged.output.find("a sharded run not merged yet (headstart merge " + out.string()),
            std::string::npos)
      << unmerged.output;
  // Unfinished: shard 2 stopped before its end (no manifest).
  const std::string command = HeadstartExecutable() + " run " + Args() +
                              " --set checkpoint.episodes=1 --shard 2/3 --out " + out.string();
  RunCommand("bash -c '" + command + " & pid=$!; for i in $(seq 1 400); do ls " +
             (out / "shard-2-of-3" / "jobs").string() +
             "/*.h5 >/dev/null 2>&1 && break; sleep 0.02; done; kill -TERM $pid; wait $pid'");
  if (!fs::exists(out / "shard-2-of-3" / "shard.h5")) {
    merge = RunHeadstart("merge " + out.string());
    EXPECT_EQ(merge.exit_code, 2) << merge.output;
    EXPECT_NE(merge.output.find("unfinished shards shard-2-of-3"), std::string::npos)
        << merge.output;
    EXPECT_FALSE(fs::exists(out / "results.h5"));
  }
  // The requeued shard resumes by itself and the merge then succeeds.
  ASSERT_EQ(RunHeadstart("run " + Args() + " --shard 2/3 --resume-if-present --out " + out.string())
                .exit_code,
            0);
  // Mismatched: a shard of another N in the same folder.
  fs::create_directories(out / "shard-1-of-4");
  merge = RunHeadstart("merge " + out.string());
  EXPECT_EQ(merge.exit_code, 2) << merge.output;
  EXPECT_NE(merge.output.find("different runs"), std::string::npos) << merge.output;
  fs::remove_all(out / "shard-1-of-4");
  // Mismatched: shard 3 of another config. Started beside the others it is refused before it runs;
  // run elsewhere (another machine's folder) and moved in, the merge refuses it.
  fs::remove_all(out / "shard-3-of-3");
  const CommandResult beside =
      RunHeadstart("run " + Args() + " --set run.seed=99 --shard 3/3 --out " + out.string());
  EXPECT_EQ(beside.exit_code, 2) << beside.output;
  EXPECT_NE(beside.output.find("run.seed"), std::string::npos) << beside.output;
  EXPECT_FALSE(fs::exists(out / "shard-3-of-3"));
  const fs::path elsewhere = FreshDir("shards_refuse_elsewhere");
  ASSERT_EQ(
      RunHeadstart("run " + Args() + " --set run.seed=99 --shard 3/3 --out " + elsewhere.string())
          .exit_code,
      0);
  fs::rename(elsewhere / "shard-3-of-3", out / "shard-3-of-3");
  merge = RunHeadstart("merge " + out.string());
  EXPECT_EQ(merge.exit_code, 2) << merge.output;
  EXPECT_NE(merge.output.find("shard-3-of-3"), std::string::npos) << merge.output;
  EXPECT_NE(merge.output.find("run.seed"), std::string::npos) << merge.output;
  EXPECT_FALSE(fs::exists(out / "results.h5"));
  fs::remove_all(out / "shard-3-of-3");
  ASSERT_EQ(RunHeadstart("run " + Args() + " --shard 3/3 --out " + out.string()).exit_code, 0);
  // Mismatched: shard 3 run by another build (its recorded commit edited).
  const fs::path provenance = out / "shard-3-of-3" / "provenance.txt";
  const std::string original = ReadBytes(provenance);
  const auto at = original.find("git_commit = ");
  ASSERT_NE(at, std::string::npos) << original;
  std::string edited = original;
  edited.insert(at + std::string("git_commit = ").size(), "0ther");
  WriteFile(provenance, edited);
  merge = RunHeadstart("merge " + out.string());
  EXPECT_EQ(merge.exit_code, 2) << merge.output;
  EXPECT_NE(merge.output.find("shard-3-of-3 was started by another build"), std::string::npos)
      << merge.output;
  EXPECT_NE(merge.output.find("git_commit"), std::string::npos) << merge.output;
  EXPECT_FALSE(fs::exists(out / "results.h5"));
  WriteFile(provenance, original);
  merge =
      RunHeadstart("merge " + out.string() + " --out " + (out / "merged").string() + " --quiet");
  ASSERT_EQ(merge.exit_code, 0) << merge.output;
  EXPECT_EQ(CompareResults(Reference() / "results.h5", out / "merged" / "results.h5").exit_code, 0);
  EXPECT_EQ(ReadBytes(out / "merged" / "provenance.txt"), original);
}

// A shard resumed with --force by another build records what differed (resumed_by_other_builds);
// the merge accepted that only when the shard came first (it compared the later shards' entries
// with the first's), and carries it into the merged run whichever shard it is.
TEST(Shards, AForceResumedShardMergesWhereverItIsAndItsHistoryIsKept) {
  const fs::path out = FreshDir("shards_forced");
  RunShards(out, 3);
  const fs::path provenance = out / "shard-2-of-3" / "provenance.txt";
  WriteFile(provenance, ReadBytes(provenance) + "resumed_by_other_builds = git_commit: a -> b\n");
  const CommandResult merge = RunHeadstart("merge " + out.string() + " --quiet");
  ASSERT_EQ(merge.exit_code, 0) << merge.output;
  EXPECT_NE(ReadBytes(out / "provenance.txt")
                .find("resumed_by_other_builds = shard-2-of-3: git_commit: a -> b"),
            std::string::npos)
      << ReadBytes(out / "provenance.txt");
}

// Merging compares the shards' configs by their results-affecting keys, as a resume does: a
// comment added to the config file between two shards' starts is no mismatch.
TEST(Shards, AConfigFileEditedOnlyInACommentBetweenShardsStillMerges) {
  const fs::path out = FreshDir("shards_comment");
  const fs::path ini = out.parent_path() / (out.filename().string() + ".ini");
  WriteFile(ini, ReadBytes(Config("smoke.ini")));
  const std::string args = ini.string() + " --set run.seeds=1 --quiet --out " + out.string();
  ASSERT_EQ(RunHeadstart("run " + args + " --shard 1/2").exit_code, 0);
  WriteFile(ini, ReadBytes(ini) + "# a note added later\n");
  ASSERT_EQ(RunHeadstart("run " + args + " --shard 2/2").exit_code, 0);
  const CommandResult merge = RunHeadstart("merge " + out.string() + " --quiet");
  EXPECT_EQ(merge.exit_code, 0) << merge.output;
  fs::remove(ini);
}

// What would run to its end and then not merge is refused before it starts, by the run and by its
// dry run (tools/slurm/submit's pre-flight): a run of one process among unmerged shards, a shard
// beside a shard another build started, and a merge --out into a folder with a run of its own.
TEST(Shards, WhatCouldNotBeMergedIsRefusedBeforeItRuns) {
  const fs::path out = FreshDir("shards_early");
  const std::string args = Config("smoke.ini") + " --set run.seeds=1 --quiet";
  ASSERT_EQ(RunHeadstart("run " + args + " --shard 1/2 --out " + out.string()).exit_code, 0);
  for (const char* dry : {"", " --dry-run"}) {
    const CommandResult one = RunHeadstart("run " + args + dry + " --out " + out.string());
    EXPECT_EQ(one.exit_code, 2) << one.output;
    EXPECT_NE(one.output.find("shard-1-of-2: shards of a run are there"), std::string::npos)
        << one.output;
  }
  EXPECT_FALSE(fs::exists(out / "config.ini"));
  EXPECT_FALSE(fs::exists(out / "results.h5"));
  // Shard 1 as another build started it (its recorded commit edited).
  const fs::path provenance = out / "shard-1-of-2" / "provenance.txt";
  const std::string original = ReadBytes(provenance);
  std::string edited = original;
  edited.insert(edited.find("git_commit = ") + std::string("git_commit = ").size(), "0ther");
  WriteFile(provenance, edited);
  for (const char* dry : {"", " --dry-run"}) {
    const CommandResult other =
        RunHeadstart("run " + args + dry + " --shard 2/2 --out " + out.string());
    EXPECT_EQ(other.exit_code, 2) << other.output;
    EXPECT_NE(other.output.find("shard-1-of-2 was started by another build"), std::string::npos)
        << other.output;
    EXPECT_NE(other.output.find("-> 0ther"), std::string::npos) << other.output;
  }
  EXPECT_FALSE(fs::exists(out / "shard-2-of-2"));
  // Or with another robot file (its recorded checksum edited): the merge compares those too.
  std::string other_urdf = original;
  const auto urdf = other_urdf.find("file urdf ") + std::string("file urdf ").size();
  other_urdf[urdf] = other_urdf[urdf] == '0' ? '1' : '0';
  WriteFile(provenance, other_urdf);
  const CommandResult files =
      RunHeadstart("run " + args + " --dry-run --shard 2/2 --out " + out.string());
  EXPECT_EQ(files.exit_code, 2) << files.output;
  EXPECT_NE(files.output.find("input file of"), std::string::npos) << files.output;
  WriteFile(provenance, edited);
  // Its own resume: the dry run refuses as the resume would, and --force passes.
  const CommandResult resume =
      RunHeadstart("run " + args + " --dry-run --resume --shard 1/2 --out " + out.string());
  EXPECT_EQ(resume.exit_code, 2) << resume.output;
  EXPECT_NE(resume.output.find("started by a different build"), std::string::npos) << resume.output;
  EXPECT_EQ(
      RunHeadstart("run " + args + " --dry-run --resume --force --shard 1/2 --out " + out.string())
          .exit_code,
      0);
  WriteFile(provenance, original);
  ASSERT_EQ(RunHeadstart("run " + args + " --shard 2/2 --out " + out.string()).exit_code, 0);
  // Both shards started by one other build (a rebuild since): a forced resume of one is judged
  // against the build that started it, as the merge judges them, not against this build.
  const fs::path provenance2 = out / "shard-2-of-2" / "provenance.txt";
  const std::string original2 = ReadBytes(provenance2);
  std::string edited2 = original2;
  edited2.insert(edited2.find("git_commit = ") + std::string("git_commit = ").size(), "0ther");
  WriteFile(provenance, edited);
  WriteFile(provenance2, edited2);
  for (const char* dry : {" --dry-run", ""}) {
    const CommandResult forced =
        RunHeadstart("run " + args + dry + " --resume --force --shard 1/2 --out " + out.string());
    EXPECT_EQ(forced.exit_code, 0) << forced.output;
  }
  WriteFile(provenance, original);
  WriteFile(provenance2, original2);
  // A merge into a folder holding an unfinished run of one process.
  const fs::path other_run = FreshDir("shards_early_other");
  WriteFile(other_run / "config.ini", "[run]\n");
  const CommandResult into = RunHeadstart("merge " + out.string() + " --out " + other_run.string());
  EXPECT_EQ(into.exit_code, 2) << into.output;
  EXPECT_NE(into.output.find("holds another run (its config.ini"), std::string::npos)
      << into.output;
  EXPECT_FALSE(fs::exists(other_run / "results.h5"));
  fs::create_directories(other_run / "jobs");
  WriteFile(other_run / "config.ini", ReadBytes(out / "shard-1-of-2" / "config.ini"));
  const CommandResult checkpoints =
      RunHeadstart("merge " + out.string() + " --out " + other_run.string());
  EXPECT_EQ(checkpoints.exit_code, 2) << checkpoints.output;
  EXPECT_NE(checkpoints.output.find("holds a run of its own (jobs)"), std::string::npos)
      << checkpoints.output;
  // A folder an earlier merge of this run left (its results.h5 removed) takes the merge again.
  const fs::path again = FreshDir("shards_early_again");
  ASSERT_EQ(RunHeadstart("merge " + out.string() + " --quiet --out " + again.string()).exit_code,
            0);
  fs::remove(again / "results.h5");
  EXPECT_EQ(RunHeadstart("merge " + out.string() + " --quiet --out " + again.string()).exit_code,
            0);
  // A damaged checkpoint of a finished shard: the merge says how to run its job again.
  const fs::path jobs = out / "shard-2-of-2" / "jobs";
  const fs::path checkpoint = fs::directory_iterator(jobs)->path();
  const std::string bytes = ReadBytes(checkpoint);
  WriteFile(checkpoint, bytes.substr(0, bytes.size() / 2));
  const CommandResult damaged = RunHeadstart("merge " + out.string());
  EXPECT_EQ(damaged.exit_code, 2) << damaged.output;
  EXPECT_NE(damaged.output.find("shard.h5, then run that shard again with --shard 2/2 --resume"),
            std::string::npos)
      << damaged.output;
  EXPECT_FALSE(fs::exists(out / "results.h5"));
  WriteFile(checkpoint, bytes);
  EXPECT_EQ(RunHeadstart("merge " + out.string() + " --quiet").exit_code, 0);
}

// Merge wrote nothing on Ctrl-C but died of the signal without a word (its temporary left for the
// next merge to remove): it says what is left and exits 130 like a run.
TEST(Shards, AnInterruptedMergeSaysSoAndWritesNothing) {
  const fs::path out = FreshDir("shard_merge_interrupted");
  // Enough jobs that writing them takes a while (about 1.5 s on an idle machine).
  const std::string args = Config("smoke.ini") +
                           " --set scripted.episodes=1 --set scripted.episode_seconds=0.1"
                           " --set run.seeds=1000 --quiet --threads 1";
  for (const char* shard : {"1/2", "2/2"}) {
    ASSERT_EQ(
        RunHeadstart("run " + args + " --shard " + shard + " --out " + out.string()).exit_code, 0);
  }
  // The signal is sent once merge says it is writing, so its handler is installed; polled for at
  // most 20 s.
  const fs::path log = out / "merge.log";
  const CommandResult merge = RunCommand(
      "bash -c '" + HeadstartExecutable() + " merge " + out.string() + " --quiet 2> " +
      log.string() + " & pid=$!; for i in $(seq 400); do grep -q \"merge: writing\" " +
      log.string() + " && break; sleep 0.05; done; kill -INT $pid; wait $pid; echo rc=$?; cat " +
      log.string() + "'");
  if (merge.output.find("rc=0") != std::string::npos) GTEST_SKIP() << "merged before the signal";
  EXPECT_NE(merge.output.find("rc=130"), std::string::npos) << merge.output;
  EXPECT_NE(merge.output.find("merge interrupted; the shards are as they were"), std::string::npos)
      << merge.output;
  EXPECT_FALSE(fs::exists(out / "results.h5"));
  // Run again, it merges (and removes the interrupted one's temporary).
  EXPECT_EQ(RunHeadstart("merge " + out.string() + " --quiet").exit_code, 0);
  EXPECT_TRUE(fs::exists(out / "results.h5"));
  for (const auto& entry : fs::directory_iterator(out))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
}

TEST(Shards, ShardNeedsOutAndAValidKOfN) {
  EXPECT_EQ(RunHeadstart("run " + Args() + " --shard 1/2").exit_code, 2);
  const CommandResult bad =
      RunHeadstart("run " + Args() + " --shard 3/2 --out /tmp/headstart_it_never");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("K/N"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists("/tmp/headstart_it_never"));
}

}  // namespace
}  // namespace headstart::testing
