#include "sim/bullet_version.hpp"

#include <LinearMath/btScalar.h>

namespace headstart::sim {

std::string BulletVersion() {
  const int version = btGetVersion();
  return std::to_string(version / 100) + "." + std::to_string(version % 100);
}

}  // namespace headstart::sim
