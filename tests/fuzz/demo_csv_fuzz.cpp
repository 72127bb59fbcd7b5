// libFuzzer harness: the demonstrations CSV reader (io::ReadDemoCsv, `headstart demos import`) on
// arbitrary file contents. Every input must read or throw InputError (anything else escapes and
// fails the run); what it reads must hold what the reader promises.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "core/error.hpp"
#include "io/demo_csv.hpp"
#include "scratch_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const headstart::fuzz::ScratchFile scratch("demo_csv_fuzz", ".csv");
  const std::string& path = scratch.path;
  if (FILE* file = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, file);
    std::fclose(file);
  }
  try {
    const auto episodes = headstart::io::ReadDemoCsv(path);
    for (const auto& episode : episodes) {
      if (episode.decisions.empty()) __builtin_trap();
      for (std::size_t d = 0; d < episode.decisions.size(); ++d) {
        const auto& decision = episode.decisions[d];
        if (!std::isfinite(decision.reward)) __builtin_trap();
        // Only an episode's last decision may end it.
        const bool last = d + 1 == episode.decisions.size();
        if (!last && (decision.terminal || decision.truncated)) __builtin_trap();
        for (const double x : decision.observation)
          if (std::isinf(x)) __builtin_trap();  // NaN is "not seen"; infinities are refused
      }
    }
  } catch (const headstart::InputError& error) {
    if (std::string(error.what()).size() > 4096) __builtin_trap();  // echoed cells are cut
  }
  return 0;
}
