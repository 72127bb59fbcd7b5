#pragma once
// Job checkpoints: DIR/jobs/ID.h5, written atomically (temporary file, verified, fsynced, renamed)
// so a crash at any moment leaves the previous checkpoint readable. An unfinished job's file holds
// its episodes so far and its JobState; a finished job's file holds its whole JobResults.

#include <optional>
#include <string>

#include "farm/job.hpp"

namespace headstart::farm {

struct JobCheckpoint {
  std::string job_id;
  std::string fingerprint;  // JobFingerprint of the job that wrote it ("" in older checkpoints)
  bool finished = false;
  std::vector<tasks::EpisodeRecord> episodes;  // every episode done so far
  JobState state;                              // unfinished jobs
  JobResults results;                          // finished jobs (without the episodes)
  double wall_seconds = 0.0;                   // spent on this job so far, all sessions
};

inline constexpr std::int64_t kCheckpointFormatVersion = 1;

/// Writes the checkpoint atomically; throws InputError when the folder is not writable or full.
void WriteJobCheckpoint(const std::string& path, const JobCheckpoint& checkpoint);

/// Reads a checkpoint; nullopt when there is none. Throws InputError naming the file when it is
/// unreadable or belongs to another job.
std::optional<JobCheckpoint> ReadJobCheckpoint(const std::string& path, const std::string& job_id);

/// What a job's results depend on, as a SHA-256: its id, seed index, stream key and every
/// results-affecting key of its config (the run seed among them). Two runs' jobs of one id but
/// another seed or config differ in it.
std::string JobFingerprint(const JobSpec& spec);

/// Throws InputError naming the file when the checkpoint read from path was written by another
/// run's job of the same id (a file copied between run folders); a checkpoint older than
/// fingerprints passes.
void RequireCheckpointOf(const JobCheckpoint& checkpoint, const JobSpec& spec,
                         const std::string& path);

/// Rows of an episodes table back into records (inverse of EpisodesTable).
std::vector<tasks::EpisodeRecord> EpisodesFromTable(const io::Table& table);

}  // namespace headstart::farm
