#pragma once
// The post landmarks as the filters see them: which posts a detection may be, and the measurement
// noise a range/bearing detection carries.

#include <Eigen/Core>
#include <vector>

#include "core/field.hpp"
#include "core/observation.hpp"

namespace headstart::perception {

/// Lower bounds for a detection's standard deviations, so that a detection with zero sigmas (a
/// perfect synthetic camera) does not make the filters singular.
struct DetectionNoiseFloor {
  double range_sigma_m = 0.02;
  double bearing_sigma_rad = 0.01;
};

inline bool IsPost(ObjectId id) {
  return id == ObjectId::kPost1 || id == ObjectId::kPost2 || id == ObjectId::kPost3 ||
         id == ObjectId::kPost4;
}

/// Post indices (0..3) a post detection may be: its own when the side is known, otherwise both
/// posts of its goal (posts 1,2 are goal A, 3,4 goal B). Empty for the ball and robots.
std::vector<int> PostCandidates(const Detection& detection);

/// diag(range sigma^2, bearing sigma^2) with the sigmas raised to the floor; a NaN sigma stays NaN
/// so that the filters reject the detection.
Eigen::Matrix2d RangeBearingNoise(const Detection& detection, const DetectionNoiseFloor& floor);

}  // namespace headstart::perception
