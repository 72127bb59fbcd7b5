// libFuzzer harness: the config loader (io::LoadConfig) on INI text and --set strings. The input
// is split at the first 0xff byte: the INI file before it, then one --set string per line.
// Every input must load or throw InputError (anything else escapes and fails the run).

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "io/config.hpp"
#include "scratch_file.hpp"

namespace {

const headstart::io::ConfigSchema& Schema() {
  using namespace headstart::io;
  static const ConfigSchema schema = [] {
    ConfigSchema s;
    s.Add(StringKey("run.name", "smoke", "Name of the run."));
    s.Add(IntKey("run.seeds", 5, "1", "Number of seeds.", 1, 1000));
    s.Add(IntKey("physics.hz", 240, "Hz", "Physics steps per second.", 1, 10000));
    s.Add(DoubleKey("physics.gravity", 9.81, "m/s^2", "Gravity.", 0, 100));
    s.Add(DoubleKey("agent.beta", 0.5, "1", "Mixing weight.", 0, 1));
    s.Add(StringKey("agent.kind", "rl", "Head agent.", {"uniform", "rl", "motivated"}));
    s.Add(BoolKey("agent.learn", true, "Whether the agent learns."));
    s.Add(StringKey("dribble.edges", "-180,-45,45,180", "Bin edges (deg)."));
    return s;
  }();
  return schema;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  const std::size_t split = input.find('\xff');
  const std::string ini = input.substr(0, split);
  std::vector<std::string> sets;
  if (split != std::string::npos) {
    std::size_t start = split + 1;
    while (start <= input.size()) {
      const std::size_t end = std::min(input.find('\n', start), input.size());
      sets.push_back(input.substr(start, end - start));
      start = end + 1;
    }
  }
  static const headstart::fuzz::ScratchFile scratch("config_fuzz", ".ini");
  const std::string& path = scratch.path;
  if (FILE* file = std::fopen(path.c_str(), "wb")) {
    std::fwrite(ini.data(), 1, ini.size(), file);
    std::fclose(file);
  }
  try {
    const headstart::io::Config config = headstart::io::LoadConfig(Schema(), {path}, sets);
    // A loaded config writes itself back as INI that loads to an equal config.
    const std::string again = config.ToIni();
    if (FILE* file = std::fopen(path.c_str(), "wb")) {
      std::fwrite(again.data(), 1, again.size(), file);
      std::fclose(file);
    }
    if (!(headstart::io::LoadConfig(Schema(), {path}, {}) == config)) __builtin_trap();
  } catch (const headstart::InputError& error) {
    if (std::string(error.what()).size() > 4096) __builtin_trap();  // echoed values are cut
  }
  return 0;
}
