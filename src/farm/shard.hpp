#pragma once
// Shards: one run split over N processes (e.g. a Slurm job array) that never wait for each other
// and never write the same file. The job graph's connected components (an expert with the
// learners that read it) are dealt to shards, balanced by the jobs' cost estimates; shard K of N
// runs in DIR/shard-K-of-N/ and keeps its finished checkpoints there, with shard.h5 written once
// all of them are done; `headstart merge DIR` assembles the run's results.h5 from them.

#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "farm/experiment.hpp"

namespace headstart::farm {

struct ShardId {
  int index = 0;  // 1 .. count
  int count = 0;  // 0: not sharded
  bool sharded() const { return count > 0; }
  std::string text() const { return std::to_string(index) + "/" + std::to_string(count); }
};

inline constexpr int kMaxShards = 100000;
inline constexpr const char* kShardManifest = "shard.h5";

/// "K/N" with 1 <= K <= N <= kMaxShards; InputError naming `what` otherwise.
ShardId ParseShard(const std::string& text, const std::string& what);

/// "shard-K-of-N", the shard's folder inside the run folder.
std::string ShardFolderName(const ShardId& shard);
/// The shard a folder name "shard-K-of-N" names (K and N as written, not checked against each
/// other), or nullopt for any other name.
std::optional<ShardId> ShardOfFolderName(const std::string& name);

/// The shard (0-based) of every job of the experiment: connected components of the dependency
/// graph, dealt costliest first to the least loaded shard, task by task (cost estimates of
/// different tasks are in different units, so each task is balanced on its own). Deterministic:
/// every shard computes the same partition from the same config.
std::vector<int> PartitionJobs(const ExperimentSpec& experiment, int count);

/// Indices into experiment.jobs of the jobs in `shard`, in the experiment's order.
std::vector<std::size_t> ShardJobs(const ExperimentSpec& experiment, const ShardId& shard);

/// Estimated work per shard (sum of the jobs' cost times `rate` of their task; a task missing from
/// `rates` counts 1 per unit).
std::vector<double> ShardWork(const ExperimentSpec& experiment, const std::vector<int>& partition,
                              int count, const std::map<std::string, double>& rates);

struct ShardManifest {
  ShardId shard;
  std::string headstart_version;
  std::int64_t jobs = 0;
  double wall_seconds = 0.0;
  int threads = 1;
};

/// Marks a shard folder finished (written atomically after its last job).
void WriteShardManifest(const std::filesystem::path& shard_dir, const ShardManifest& manifest);

/// Merges DIR/shard-K-of-N/ into OUT/results.h5 (OUT defaults to DIR), checking first that every
/// shard of one N is there, finished, of the same config and of this headstart version: otherwise
/// InputError naming the shards, with nothing written. Reads one job at a time. Returns the path
/// of the results file.
std::filesystem::path MergeShards(const std::filesystem::path& dir,
                                  const std::filesystem::path& out_dir);

}  // namespace headstart::farm
