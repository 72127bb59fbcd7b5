#pragma once
// Filters tuned to the robot they run on: the process noise of the pose filter is the robot's
// odometry error model, the ball filter's rolling deceleration follows the world's ball physics.
// With these, the filters are consistent in the simulated world (NEES inside the chi-square band,
// tests/tasks/filters_in_world_test.cpp), as a team tunes its filters to its robot.

#include "perception/ball_filter.hpp"
#include "perception/pose_filter.hpp"
#include "sim/world.hpp"

namespace headstart::tasks {

/// Odometry noise per metre and per radian equal to the robot's odometry_noise_fraction (the sim
/// draws sigma_xy = k path and sigma_phi = k (turned + path)), a small diffusion, other fields at
/// their defaults.
perception::PoseFilterParams PoseFilterParamsFor(const sim::RobotModel& robot);

/// Rolling deceleration mu g / 1.4 of a solid ball rolling without slipping, and an acceleration
/// noise of 0.1 m/s^2 per sqrt(Hz) (measured: NEES in band for 0.09 .. 0.11 in the world test).
perception::BallFilterParams BallFilterParamsFor(const sim::WorldSpec& world);

}  // namespace headstart::tasks
