#pragma once
// Reading a file the user named (config, URDF, policy, CSV): sized and typed before a byte is
// read, so that a pipe cannot block the program, a device such as /dev/zero cannot fill memory,
// and a folder or a huge file gets one clear message instead.

#include <cstdint>
#include <string>

namespace headstart {

/// The whole of the regular file at path, of at most max_bytes. Throws InputError "PATH: ..."
/// naming `kind` (what was expected there, e.g. "config file") when the file is missing, a folder,
/// not a regular file (device, pipe, socket), larger than max_bytes, unreadable, or changed while
/// it was read.
std::string ReadInputFile(const std::string& path, std::uintmax_t max_bytes,
                          const std::string& kind);

}  // namespace headstart
