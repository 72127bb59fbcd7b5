#pragma once
// Shared pieces of the sim tests: the default spec (loaded once) and small geometry helpers.

#include <memory>
#include <string>

#include "sim/world.hpp"

namespace headstart::sim::testing {

inline std::string AssetsDir() { return std::string(HEADSTART_SOURCE_DIR) + "/assets"; }

/// The default world spec, loaded from the repository's assets once per test program.
inline std::shared_ptr<const WorldSpec> DefaultSpec() {
  static const std::shared_ptr<const WorldSpec> spec =
      std::make_shared<const WorldSpec>(DefaultWorldSpec(AssetsDir()));
  return spec;
}

/// A copy of the default spec to modify.
inline std::shared_ptr<WorldSpec> MutableSpec() {
  return std::make_shared<WorldSpec>(*DefaultSpec());
}

/// A start with only the listed robots (at the default start's poses); absent robots are not built.
inline WorldStart Start(bool humanoid, bool robosapien) {
  const WorldStart defaults;
  WorldStart start;
  start.robots.clear();
  if (humanoid) start.robots.push_back(defaults.robots[0]);
  if (robosapien) start.robots.push_back(defaults.robots[1]);
  start.ball_position = {0.0, 0.0};
  return start;
}

}  // namespace headstart::sim::testing
