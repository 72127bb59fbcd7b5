// The progress line: speed and ETA of this process only, learning signals, diverged and failed.

#include "farm/progress.hpp"

#include <gtest/gtest.h>

#include <cstdio>

namespace headstart::farm {
namespace {

TEST(Progress, ResumedEpisodesDoNotCountTowardsSpeedOrEta) {
  ProgressReporter reporter(10, 1000, /*quiet=*/true);
  ProgressCounters counters;
  counters.episodes_done = 600;  // 500 from the earlier process, 100 here
  counters.episodes_resumed = 500;
  const std::string line = reporter.Line(counters, 10.0);
  EXPECT_NE(line.find("episodes 600/1000"), std::string::npos) << line;
  EXPECT_NE(line.find("10.0 episodes/s"), std::string::npos) << line;  // 100 in 10 s, not 600
  EXPECT_NE(line.find("eta 40s"), std::string::npos) << line;          // 400 left at 10/s
}

TEST(Progress, ShowsEachTasksSignalAndTheDivergedAndFailedCounts) {
  ProgressCounters counters;
  JobSpec learner;
  learner.task = "dribble";
  learner.agent = "imitative";
  JobSpec expert = learner;
  expert.agent = "rl";
  for (int e = 0; e < 4; ++e) {
    tasks::EpisodeRecord record;
    record.goals = e < 3 ? 1 : 0;  // 3 of 4 learner episodes score
    record.Measure("diverged_count", e == 0 ? 1.0 : 0.0);
    counters.RecordEpisode(learner, record);
    tasks::EpisodeRecord expert_record;
    expert_record.goals = 0;  // experts do not count towards the learners' rate
    counters.RecordEpisode(expert, expert_record);
  }
  JobSpec head =
      expert;  // a copy: GCC 12 misreads a fresh JobSpec's short strings as uninitialised
  head.task = "head";
  tasks::EpisodeRecord record;
  record.mean_reward = 0.5;
  counters.RecordEpisode(head, record);
  record.mean_reward = 0.7;
  counters.RecordEpisode(head, record);
  counters.jobs_failed = 1;
  ProgressReporter reporter(3, 100, true);
  const std::string line = reporter.Line(counters, 1.0);
  EXPECT_NE(line.find("dribble: learners' goal rate 0.75"), std::string::npos) << line;
  EXPECT_NE(line.find("head: mean R 0.60"), std::string::npos) << line;
  EXPECT_NE(line.find("diverged 1"), std::string::npos) << line;
  EXPECT_NE(line.find("failed 1"), std::string::npos) << line;
}

TEST(Progress, LogLinesCarryAUtcTimestamp) {
  std::FILE* log = std::tmpfile();
  ASSERT_NE(log, nullptr);
  ProgressReporter reporter(1, 1, false, log, 0.0);
  ProgressCounters counters;
  reporter.Finish(counters);
  std::rewind(log);
  char text[256] = {};
  ASSERT_NE(std::fgets(text, sizeof text, log), nullptr);
  std::fclose(log);
  const std::string line = text;
  // 2026-12-16T09:30:00Z jobs ...
  ASSERT_GE(line.size(), 21u);
  EXPECT_EQ(line[4], '-');
  EXPECT_EQ(line[10], 'T');
  EXPECT_EQ(line[19], 'Z');
  EXPECT_EQ(line.substr(21, 4), "jobs");
}

TEST(Progress, ShortDurationsAreNotZero) {
  EXPECT_EQ(ProgressReporter::FormatDuration(0.4), "0.4s");
  EXPECT_EQ(ProgressReporter::FormatDuration(0.01), "<0.1s");
  EXPECT_EQ(ProgressReporter::FormatDuration(0.0), "0s");
  EXPECT_EQ(ProgressReporter::FormatDuration(75), "1m15s");
}

}  // namespace
}  // namespace headstart::farm
