#include "perception/landmarks.hpp"

#include <cmath>

namespace headstart::perception {

std::vector<int> PostCandidates(const Detection& detection) {
  if (!IsPost(detection.object)) return {};
  const int index = static_cast<int>(detection.object);
  if (detection.side_known) return {index};
  const int first = index < 2 ? 0 : 2;
  return {first, first + 1};
}

Eigen::Matrix2d RangeBearingNoise(const Detection& detection, const DetectionNoiseFloor& floor) {
  // std::fmax would turn a NaN sigma into the floor and hide a broken detection.
  const auto raise = [](double sigma, double minimum) {
    return std::isnan(sigma) ? sigma : (std::abs(sigma) < minimum ? minimum : std::abs(sigma));
  };
  const double range_sigma = raise(detection.range_sigma_m, floor.range_sigma_m);
  const double bearing_sigma = raise(detection.bearing_sigma_rad, floor.bearing_sigma_rad);
  Eigen::Matrix2d noise = Eigen::Matrix2d::Zero();
  noise(0, 0) = range_sigma * range_sigma;
  noise(1, 1) = bearing_sigma * bearing_sigma;
  return noise;
}

}  // namespace headstart::perception
