#pragma once
// Reading an HDF5 file that carries no checksum block: libhdf5 parses it unchecked, and its parser
// can crash on damaged metadata. Such reads run in a child process, so that a crash becomes a clear
// message and exit code 2 instead of a segfault of headstart.

#include <functional>
#include <string>

namespace headstart::app {

/// Runs `read` (a command's body, returning its exit code) in this process when `path` has the
/// checksum block or is no HDF5 file at all, and in a forked child when it is unchecked HDF5.
/// The child prints its own output and errors as main() would; when it dies by a signal, throws
/// InputError naming `path`.
int ReadPossiblyUncheckedHdf5(const std::string& path, const std::function<int()>& read);

}  // namespace headstart::app
