// Shards: parsing K/N, and the partition of overnight.ini's job graph: every job in exactly one
// shard, every expert with its learners, the same partition every time, and the costliest shard
// within 10 % of the mean for N = 8.

#include "farm/shard.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <numeric>

#include "core/error.hpp"

namespace headstart::farm {
namespace {

ExperimentSpec Overnight() {
  const std::string path = std::string(HEADSTART_SOURCE_DIR) + "/configs/overnight.ini";
  return BuildExperiment(
      std::make_shared<const io::Config>(io::LoadConfig(ExperimentSchema(), {path}, {})));
}

TEST(Shard, ParsesKOfN) {
  const ShardId shard = ParseShard("2/3", "--shard");
  EXPECT_EQ(shard.index, 2);
  EXPECT_EQ(shard.count, 3);
  EXPECT_EQ(ShardFolderName(shard), "shard-2-of-3");
  for (const char* bad : {"0/3", "4/3", "3", "1/0", "a/b", "-1/2", "1/3/4", " 1/3"}) {
    EXPECT_THROW(ParseShard(bad, "--shard"), InputError) << bad;
  }
}

TEST(Shard, PartitionKeepsComponentsTogetherAndIsBalanced) {
  const ExperimentSpec experiment = Overnight();
  const int n = 8;
  const std::vector<int> partition = PartitionJobs(experiment, n);
  ASSERT_EQ(partition.size(), experiment.jobs.size());
  EXPECT_EQ(partition, PartitionJobs(experiment, n));  // deterministic
  std::map<std::string, int> shard_of;
  for (std::size_t i = 0; i < partition.size(); ++i) {
    ASSERT_GE(partition[i], 0);
    ASSERT_LT(partition[i], n);
    shard_of[experiment.jobs[i].id] = partition[i];
  }
  std::size_t with_dependencies = 0;
  for (const JobSpec& job : experiment.jobs) {
    for (const std::string& dep : job.depends_on) {
      EXPECT_EQ(shard_of[job.id], shard_of[dep]) << job.id << " reads " << dep;
      ++with_dependencies;
    }
  }
  EXPECT_GT(with_dependencies, 0u);  // the config has experts and learners
  // ShardJobs lists every job exactly once over the shards.
  std::vector<std::size_t> all;
  for (int k = 1; k <= n; ++k) {
    const auto jobs = ShardJobs(experiment, {k, n});
    EXPECT_FALSE(jobs.empty());
    all.insert(all.end(), jobs.begin(), jobs.end());
  }
  std::sort(all.begin(), all.end());
  std::vector<std::size_t> expected(experiment.jobs.size());
  std::iota(expected.begin(), expected.end(), std::size_t{0});
  EXPECT_EQ(all, expected);
  // Balanced within every task's own cost units, hence for any relative speed of the tasks.
  std::map<std::string, double> rates;
  for (const JobSpec& job : experiment.jobs) rates[job.task] = 0.0;
  for (auto& [task, rate] : rates) {
    std::map<std::string, double> only = rates;
    for (auto& [t, r] : only) r = t == task ? 1.0 : 0.0;
    const std::vector<double> work = ShardWork(experiment, partition, n, only);
    const double mean = std::accumulate(work.begin(), work.end(), 0.0) / n;
    EXPECT_LE(*std::max_element(work.begin(), work.end()), 1.1 * mean) << task;
  }
}

}  // namespace
}  // namespace headstart::farm
