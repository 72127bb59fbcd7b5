// libFuzzer harness: the URDF loader (sim::LoadRobotModel) on any text, as either robot. Every
// input must load or throw InputError naming the file.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "core/error.hpp"
#include "scratch_file.hpp"
#include "sim/robot_model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const headstart::fuzz::ScratchFile scratch("urdf_fuzz", ".urdf");
  const std::string& path = scratch.path;
  if (FILE* file = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, file);
    std::fclose(file);
  }
  const auto kind =
      size % 2 ? headstart::sim::RobotKind::kHumanoid : headstart::sim::RobotKind::kRoboSapien;
  try {
    (void)headstart::sim::LoadRobotModel(path, kind);
  } catch (const headstart::InputError& error) {
    if (std::string(error.what()).find(path) == std::string::npos) __builtin_trap();
  }
  return 0;
}
