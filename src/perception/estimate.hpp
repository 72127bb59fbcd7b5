#pragma once
// What the filters hand to tasks: a pose estimate with its covariance, and the variances that
// docs/methods.md's uncertainty terms and reward use.

#include <Eigen/Core>

#include "core/geometry.hpp"

namespace headstart::perception {

/// Robot pose estimate in the field frame; covariance over (x, y, phi) in m^2, m rad, rad^2.
struct PoseEstimate {
  Pose2 mean;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
};

/// s_x^2, s_y^2 (m^2) and s_phi^2 (rad^2) of a robot pose estimate.
struct PoseVariances {
  double x = 0.0;
  double y = 0.0;
  double phi = 0.0;
};

/// s_bx^2, s_by^2 (m^2) of a ball position estimate.
struct BallVariances {
  double x = 0.0;
  double y = 0.0;
};

inline PoseVariances VariancesOf(const PoseEstimate& estimate) {
  return {estimate.covariance(0, 0), estimate.covariance(1, 1), estimate.covariance(2, 2)};
}

}  // namespace headstart::perception
