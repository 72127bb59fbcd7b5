#include "core/field.hpp"

namespace headstart {

std::string_view ObjectName(ObjectId id) {
  switch (id) {
    case ObjectId::kPost1:
      return "post1";
    case ObjectId::kPost2:
      return "post2";
    case ObjectId::kPost3:
      return "post3";
    case ObjectId::kPost4:
      return "post4";
    case ObjectId::kBall:
      return "ball";
    case ObjectId::kRobot:
      return "robot";
  }
  return "unknown";
}

}  // namespace headstart
