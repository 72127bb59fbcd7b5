#include "tasks/filter_tuning.hpp"

namespace headstart::tasks {

perception::PoseFilterParams PoseFilterParamsFor(const sim::RobotModel& robot) {
  perception::PoseFilterParams params;
  const double k = robot.locomotion.odometry_noise_fraction;
  params.translation_noise_per_m = k;
  params.rotation_noise_per_rad = k;
  params.rotation_noise_per_m = k;
  // The sim's feet do not slip while standing; a little diffusion stays for what the unscented
  // transform's linearisation misses (0.005, the filter's default, is twice too cautious here).
  params.position_diffusion_m = 0.001;
  params.heading_diffusion_rad = 0.001;
  return params;
}

perception::BallFilterParams BallFilterParamsFor(const sim::WorldSpec& world) {
  perception::BallFilterParams params;
  params.rolling_deceleration_mps2 =
      world.physics.ball_rolling_friction * world.physics.gravity_mps2 / 1.4;
  params.acceleration_noise = 0.1;
  return params;
}

}  // namespace headstart::tasks
