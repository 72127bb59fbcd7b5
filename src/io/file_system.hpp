#pragma once
// File-system errors and durability, shared by the HDF5 layer and the policy writer (internal to
// io): which errno values are the user's or the machine's fault, and fsync of files and folders.

#include <string>

namespace headstart::io {

/// A short reason for errno values that are the user's or the machine's (full disk, quota, size
/// limit, permission, read-only, not a directory, missing, is a directory); "" for the others.
std::string UserReason(int error_number);

/// Throws InputError "what: reason" for a UserReason errno, InternalError "what: strerror" else.
[[noreturn]] void RaiseErrno(int error_number, const std::string& what);

/// open + fsync + close of a file (flags O_RDONLY) or a folder (O_RDONLY | O_DIRECTORY); libhdf5
/// and std::ofstream never fsync. Throws like RaiseErrno.
void SyncPath(const std::string& path, int flags, const std::string& what);

}  // namespace headstart::io
