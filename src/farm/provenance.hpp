#pragma once
// The provenance of a run (io/provenance.hpp): the build, the Bullet version, and the checksums
// of the config files and URDFs it read; stored in the run folder so that a resume with a
// different build is refused.

#include <optional>
#include <string>
#include <vector>

#include "farm/experiment.hpp"
#include "io/provenance.hpp"

namespace headstart::farm {

/// The build's provenance plus the Bullet version and a SHA-256 of each config file and of every
/// URDF the experiment's jobs load.
io::Provenance RunProvenance(const ExperimentSpec& experiment,
                             const std::vector<std::string>& config_files);

/// DIR/provenance.txt, parsed; nullopt when the folder has none (a run older than the file).
/// Throws InputError naming the file when it is malformed.
std::optional<io::Provenance> ReadRunProvenance(const std::string& dir);

/// Writes DIR/provenance.txt (atomically) from experiment.provenance.
void WriteRunProvenance(const std::string& out_dir, const ExperimentSpec& experiment);

/// The provenance entry that records builds which resumed a run with --force (what differed from
/// the build that started it, one " | "-separated item per forced resume).
inline constexpr const char* kResumedByOtherBuilds = "resumed_by_other_builds";

/// The robot and expert files (not config files: their results-affecting keys are compared
/// instead) that differ between two provenances, by role and checksum (paths may differ), one line
/// per file: "<before_label>: role path sha256" for a file only `before` has, "<now_label>: ..."
/// for one only `now` has. Only the roles `before` records count. Empty when they agree.
std::vector<std::string> ChangedInputFiles(const io::Provenance& before, const io::Provenance& now,
                                           const std::string& before_label,
                                           const std::string& now_label);

/// `provenance` without its kResumedByOtherBuilds entry.
io::Provenance WithoutResumeHistory(io::Provenance provenance);

/// What keeps two shards of one run from being merged: the builds that started them (host and
/// forced-resume history aside) and their robot and expert files, as one line ("" when they
/// agree) naming `other` against `first`.
std::string ShardStartMismatch(const io::Provenance& first, const std::string& first_name,
                               const io::Provenance& other, const std::string& other_name);

struct ResumeBuildCheck {
  // The kResumedByOtherBuilds entry for the results ("" when no other build ever resumed the run),
  // this resume included.
  std::string history;
  // When this resume is forced: provenance.txt with it added, for RecordForcedResume to write once
  // the resume really runs (not when it is refused later or finds nothing to do).
  std::optional<io::Provenance> forced;
};

/// Before resuming: throws InputError when the run's URDFs or expert files changed since it
/// started, or when DIR/provenance.txt names another build (commit, dirty flag, build type,
/// compiler, library versions, executable checksum) unless `force`, in which case it warns on
/// stderr and returns the file with what differs added to its kResumedByOtherBuilds entry. A
/// folder without the file (an older run) passes. Writes nothing. `dry_run` words the warning
/// as what the resume would do.
ResumeBuildCheck CheckResumeBuild(const std::string& out_dir, const ExperimentSpec& experiment,
                                  bool force, bool dry_run = false);

/// Writes a forced resume's provenance.txt (ResumeBuildCheck::forced) into DIR.
void RecordForcedResume(const std::string& out_dir, const io::Provenance& provenance);

}  // namespace headstart::farm
