#pragma once
// The smallest fields the config allows (core/field.hpp), for the tests of the tasks' start
// samplers.

#include <vector>

#include "core/field.hpp"

namespace headstart::tasks {

/// The smallest field, with the narrowest goal and the widest that fits between the thinnest
/// posts, and the least border: what the start samplers must cope with.
inline std::vector<FieldSpec> SmallestFields() {
  std::vector<FieldSpec> fields;
  for (const double goal_width : {0.2, kMinFieldWidthM - 2 * 0.01 - 1e-6}) {
    FieldSpec f;
    f.length_m = kMinFieldLengthM;
    f.width_m = kMinFieldWidthM;
    f.post_diameter_m = 0.01;
    f.goal_width_m = goal_width;
    f.goal_depth_m = 0.1;
    f.border_m = 0.1 + 1e-6;
    fields.push_back(f);
  }
  return fields;
}

}  // namespace headstart::tasks
