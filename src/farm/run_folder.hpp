#pragma once
// The output folder of a run and what may be done with it: a fresh run needs a folder without
// results or checkpoints; a resume needs the run's config.ini and a config whose results-affecting
// keys equal it; --resume-if-present picks one of the two by itself (a requeued cluster job). The
// folder is locked (flock on DIR/.lock, released by the kernel when the process ends, however it
// ends) while a run or resume uses it, so a second one is refused naming the holder's pid.

#include <cstddef>
#include <filesystem>
#include <string>

#include "io/config.hpp"

namespace headstart::farm {

enum class FolderMode {
  kStart,            // a new run: the folder must hold no results and no checkpoints
  kResume,           // --resume: continue the run in the folder
  kResumeIfPresent,  // --resume-if-present: resume when the folder holds a run, else start
};

/// An exclusive lock on a folder, held until destruction (or the end of the process).
class FolderLock {
 public:
  /// Creates DIR/.lock if needed and locks it, writing this process's pid into it. Throws
  /// InputError naming the holder's pid when another process holds it.
  explicit FolderLock(const std::filesystem::path& dir);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

class RunFolder {
 public:
  /// Applies the policy to `dir` for a run of `config`, creating the folder (and jobs/) and writing
  /// config.ini for a new run. `longest_file_name` is the longest name the run will create inside
  /// (checkpoints and their temporaries), to refuse a path the file system cannot hold up front.
  /// Throws InputError for every refusal, changing nothing in an existing run's files.
  /// `product` is the file that marks the run finished: results.h5, or a shard's manifest.
  RunFolder(const std::filesystem::path& dir, const io::Config& config, FolderMode mode,
            std::size_t longest_file_name, const std::string& product = "results.h5");

  /// What the constructor would find in `dir` for a run of `config`, without the lock or any
  /// change (the dry run's check): whether the run would resume and is already complete. Throws
  /// the constructor's InputErrors for a folder the run would refuse.
  struct Found {
    bool resuming = false;
    bool complete = false;
  };
  static Found Check(const std::filesystem::path& dir, const io::Config& config, FolderMode mode,
                     const std::string& product = "results.h5");

  const std::filesystem::path& dir() const { return dir_; }
  std::filesystem::path jobs_dir() const { return dir_ / "jobs"; }
  std::filesystem::path results_path() const { return dir_ / product_; }
  std::filesystem::path checkpoint_path(const std::string& job_id) const {
    return jobs_dir() / (job_id + ".h5");
  }
  bool resuming() const { return resuming_; }
  /// Resuming a run whose product is already written: nothing left to do.
  bool complete() const { return complete_; }

 private:
  std::filesystem::path dir_;
  std::string product_;
  FolderLock lock_;
  bool resuming_ = false;
  bool complete_ = false;
};

/// Throws InputError when `dir` or a file named `longest_file_name` inside it would exceed the
/// file system's limits on a name component or a whole path; `what` names the option or key.
void CheckPathFits(const std::filesystem::path& dir, std::size_t longest_file_name,
                   const std::string& what);

/// Removes `NAME.tmp-PID` files in `dir` whose process no longer exists (left by a kill during an
/// atomic write), only those of `file` (its NAME) when it is given: a folder of the user's own
/// keeps theirs. Returns how many were removed.
int RemoveStaleTemporaries(const std::filesystem::path& dir, const std::string& file = "");

/// Writes a small text file atomically (temporary, fsync, rename, fsync of the folder).
void WriteTextAtomically(const std::filesystem::path& path, const std::string& text);

/// Refuses a resume whose config's results-affecting keys differ from `stored` (a config.ini),
/// naming the keys.
void CheckSameConfig(const std::filesystem::path& stored, const io::Config& config,
                     const std::string& doing);

}  // namespace headstart::farm
