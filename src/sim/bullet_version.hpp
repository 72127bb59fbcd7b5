#pragma once
// The Bullet version the farm is linked against, for the provenance of results (Bullet stays
// inside src/sim).

#include <string>

namespace headstart::sim {

/// "3.24" from btGetVersion().
std::string BulletVersion();

}  // namespace headstart::sim
