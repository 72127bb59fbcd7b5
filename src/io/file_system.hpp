#pragma once
// File-system errors and durability, shared by the HDF5 layer, the policy and replay writers and
// the farm's run folders: which errno values are the user's or the machine's fault, fsync of files
// and folders, and the one way an output file is written (a temporary renamed over it).

#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace headstart::io {

/// A short reason for errno values that are the user's or the machine's (full disk, quota, size
/// limit, permission, read-only, not a directory, missing, is a directory); "" for the others.
std::string UserReason(int error_number);

/// Throws InputError "what: reason" for a UserReason errno, InternalError "what: strerror" else.
[[noreturn]] void RaiseErrno(int error_number, const std::string& what);

/// open + fsync + close of a file (flags O_RDONLY) or a folder (O_RDONLY | O_DIRECTORY); libhdf5
/// and std::ofstream never fsync. Throws like RaiseErrno.
void SyncPath(const std::string& path, int flags, const std::string& what);

/// Throws InputError "PATH: ..." when path may not be replaced by an output file: a directory,
/// or an existing file that is not a regular file (a device such as /dev/null, a pipe, a socket),
/// which renaming a temporary over it would destroy. `kind` names the output ("replay").
void RequireReplaceableFile(const std::string& path, const std::string& kind);

/// For an output a user names (--out): RequireReplaceableFile, and InputError when it is one of
/// `inputs` (the same file under any name), which writing would destroy before it was read.
void RequireOutputFile(const std::string& path, const std::string& kind,
                       const std::vector<std::string>& inputs);

/// InputError "OPTION PATH: no such folder PARENT" unless the folder an output file goes to
/// exists: checked before long work (recording, re-simulating) rather than found at the end.
void RequireOutputFolder(const std::string& path, const std::string& option);

/// Writes bytes to path through a temporary file in the same folder: written, fsynced, checked
/// by `check_temp` (given the temporary's path; may be empty), renamed over path, and the folder
/// fsynced. Nothing is left behind on failure. Throws InputError for the user's or machine's
/// errors (RaiseErrno), after RequireReplaceableFile.
void WriteFileBytesAtomically(const std::string& path, std::string_view bytes,
                              const std::string& kind,
                              const std::function<void(const std::string&)>& check_temp = {});

}  // namespace headstart::io
