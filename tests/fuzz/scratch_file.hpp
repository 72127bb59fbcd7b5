#pragma once
// The file a harness writes each input to (the loaders read paths, not buffers): one per
// process, removed when the process exits normally. After a crash it stays, holding the input.

#include <unistd.h>

#include <cstdio>
#include <string>

namespace headstart::fuzz {

struct ScratchFile {
  ScratchFile(const std::string& stem, const std::string& extension)
      : path("/tmp/headstart_" + stem + "_" + std::to_string(::getpid()) + extension) {}
  ~ScratchFile() { std::remove(path.c_str()); }
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;
  const std::string path;
};

}  // namespace headstart::fuzz
