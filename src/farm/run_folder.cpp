#include "farm/run_folder.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <climits>
#include <csignal>
#include <cstring>
#include <fstream>

#include "core/error.hpp"
#include "core/input_file.hpp"
#include "farm/experiment.hpp"
#include "farm/results_file.hpp"
#include "io/config.hpp"
#include "io/file_system.hpp"

namespace headstart::farm {

namespace fs = std::filesystem;

namespace {

// The file-system limit on one name, from the deepest folder of `path` that exists.
std::size_t NameMax(const fs::path& path) {
  fs::path probe = path;
  std::error_code error;
  while (!probe.empty() && !fs::exists(probe, error)) probe = probe.parent_path();
  const long limit = ::pathconf(probe.empty() ? "." : probe.c_str(), _PC_NAME_MAX);
  return limit > 0 ? static_cast<std::size_t>(limit) : 255;
}

bool ProcessAlive(long pid) {
  if (pid <= 0) return false;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

}  // namespace

void CheckPathFits(const fs::path& dir, std::size_t longest_file_name, const std::string& what) {
  const std::size_t name_max = NameMax(dir);
  for (const fs::path& part : dir) {
    const std::size_t length = part.string().size();
    if (length > name_max) {
      throw InputError(what + ": the folder name '" + part.string().substr(0, 40) + "...' is " +
                       std::to_string(length) + " bytes long; the file system allows " +
                       std::to_string(name_max) + " per name (nothing was written)");
    }
  }
  if (longest_file_name > name_max) {
    throw InputError(
        what + ": the run would create files with names of " + std::to_string(longest_file_name) +
        " bytes (job ids come from run.name, agents and sweep values); the file system allows " +
        std::to_string(name_max) + " (nothing was written)");
  }
  const std::size_t total = fs::absolute(dir).string().size() + 1 + longest_file_name;
  if (total >= PATH_MAX) {
    throw InputError(what + ": paths inside " + dir.string().substr(0, 60) + "... would be " +
                     std::to_string(total) + " bytes long; the system allows " +
                     std::to_string(PATH_MAX - 1) + " (nothing was written)");
  }
}

int RemoveStaleTemporaries(const fs::path& dir, const std::string& file) {
  int removed = 0;
  std::error_code error;
  if (!fs::is_directory(dir, error)) return 0;
  for (const auto& entry : fs::directory_iterator(dir, error)) {
    const std::string name = entry.path().filename().string();
    const auto at = name.rfind(".tmp-");
    if (at == std::string::npos || (!file.empty() && name.substr(0, at) != file)) continue;
    const std::string digits = name.substr(at + 5);
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos ||
        digits.size() > 9)
      continue;
    if (ProcessAlive(std::stol(digits))) continue;
    if (fs::remove(entry.path(), error)) ++removed;
  }
  return removed;
}

void WriteTextAtomically(const fs::path& path, const std::string& text) {
  io::WriteFileBytesAtomically(path.string(), text, "file");
}

void CheckSameConfig(const fs::path& stored, const io::Config& config, const std::string& doing) {
  const io::Config previous = io::LoadConfig(ExperimentSchema(), {stored.string()}, {});
  std::vector<std::string> differing;
  for (const std::string& key : config.Differences(previous)) {
    if (AffectsResults(key)) differing.push_back(key);
  }
  if (differing.empty()) return;
  std::string list;
  for (const auto& key : differing) {
    list += "\n  " + key;
    if (key.rfind("sweep.", 0) != 0)
      list += ": run has " + previous.GetText(key) + ", now " + config.GetText(key);
  }
  throw InputError(stored.string() + ": the config differs from the run's in " +
                   std::to_string(differing.size()) + " key(s); " + doing + list);
}

FolderLock::FolderLock(const fs::path& dir) {
  const fs::path path = dir / ".lock";
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) io::RaiseErrno(errno, path.string() + ": cannot open the run folder's lock file");
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int error = errno;
    char text[32] = {};
    const ssize_t got = ::pread(fd_, text, sizeof text - 1, 0);
    ::close(fd_);
    fd_ = -1;
    if (error != EWOULDBLOCK) io::RaiseErrno(error, path.string() + ": cannot lock the run folder");
    std::string holder = got > 0 ? std::string(text, static_cast<std::size_t>(got)) : "";
    while (!holder.empty() && !std::isdigit(static_cast<unsigned char>(holder.back())))
      holder.pop_back();
    throw InputError(dir.string() + ": in use by another headstart process (pid " +
                     (holder.empty() ? std::string("unknown") : holder) + ", holding " +
                     path.string() + "); wait for it to end or choose another --out");
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 ||
      ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    const int error = errno;
    ::close(fd_);
    fd_ = -1;
    io::RaiseErrno(error, path.string() + ": cannot write the run folder's lock file");
  }
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) ::close(fd_);  // closing the last descriptor releases the flock
}

namespace {

fs::path CreateFolder(const fs::path& dir) {
  std::error_code error;
  fs::create_directories(dir, error);
  if (error || !fs::is_directory(dir)) {
    throw InputError(dir.string() + ": cannot create the output folder: " +
                     (error ? error.message() : "not a directory"));
  }
  return dir;
}

// The folder to lock: checked for length and created, except that a resume of a folder that holds
// no run must not create it.
fs::path FolderToLock(const fs::path& dir, FolderMode mode, std::size_t longest_file_name) {
  CheckPathFits(dir, longest_file_name, "--out " + dir.string());
  if (mode == FolderMode::kResume && !fs::exists(dir / "config.ini")) {
    throw InputError(dir.string() + ": no config.ini, so there is no run to resume here");
  }
  return CreateFolder(dir);
}

}  // namespace

RunFolder::Found RunFolder::Check(const fs::path& dir, const io::Config& config, FolderMode mode,
                                  const std::string& product) {
  Found found;
  const fs::path results = dir / product, jobs = dir / "jobs";
  found.resuming = mode == FolderMode::kResume ||
                   (mode == FolderMode::kResumeIfPresent && fs::exists(dir / "config.ini"));
  if (found.resuming) {
    if (!fs::exists(dir / "config.ini")) {
      throw InputError(dir.string() + ": no config.ini, so there is no run to resume here");
    }
    CheckSameConfig(dir / "config.ini", config,
                    "resume with the same config or start a new --out:");
    found.complete = fs::exists(results);
  } else if (fs::exists(results)) {
    throw InputError(
        results.string() +
        ": a finished run is already there; choose another --out (nothing was changed)");
  } else if (fs::exists(jobs) && !fs::is_empty(jobs)) {
    throw InputError(jobs.string() +
                     ": an unfinished run is there; add --resume to continue it "
                     "or choose another --out (nothing was changed)");
  } else if (const fs::path stored = dir / "config.ini";
             fs::exists(stored) || fs::is_symlink(stored)) {
    // A new run writes its resolved config here: never over a file of the user's (`run
    // config.ini --out .` replaced the command's own input) or another run's; only over this
    // very config's, left by a start that ended before its first checkpoint.
    std::string text;
    try {
      text = ReadInputFile(stored.string(), io::kMaxConfigFileBytes, "config file");
    } catch (const InputError&) {
      text.clear();
    }
    if (fs::is_symlink(stored) || text != config.ToIni()) {
      // provenance.txt beside it: a run of another config was started here and stopped before
      // its first checkpoint, so nothing of value is lost by removing it.
      throw InputError(
          stored.string() +
          (fs::exists(dir / "provenance.txt")
               ? ": holds another config, of a run started here that stopped before its first "
                 "checkpoint; remove " +
                     stored.string() + " to start this config here, or choose another --out"
               : std::string(": a config.ini that is not this run's is there (a file of yours, "
                             "perhaps this command's own input); choose another --out")) +
          " (nothing was changed)");
    }
  }
  return found;
}

RunFolder::RunFolder(const fs::path& dir, const io::Config& config, FolderMode mode,
                     std::size_t longest_file_name, const std::string& product)
    : dir_(dir), product_(product), lock_(FolderToLock(dir, mode, longest_file_name)) {
  // Checked under the lock: a run that started a moment ago has written its config.ini by now.
  const Found found = Check(dir, config, mode, product);
  resuming_ = found.resuming;
  complete_ = found.complete;
  if (complete_) return;
  CreateFolder(jobs_dir());
  if (!resuming_) WriteTextAtomically(dir / "config.ini", config.ToIni());
  RemoveStaleTemporaries(dir);
  RemoveStaleTemporaries(jobs_dir());
}

}  // namespace headstart::farm
