#pragma once
// Records the world of one episode as an io::Replay: a frame per physics step (and one for the
// start) with every robot's true pose and head, the ball, each camera frame's detections and
// occluded objects, and goals and the ball going out as events. It observes worlds through
// sim::ScopedWorldObserver, so any task's episode can be recorded as it runs.

#include <memory>
#include <vector>

#include "io/replay.hpp"
#include "sim/world.hpp"

namespace headstart::farm {

class ReplayRecorder final : public sim::WorldObserver {
 public:
  void OnBuilt(const sim::World& world) override;
  void OnState(const sim::World& world) override;
  void OnCapture(const sim::World& world, sim::RobotKind robot, const CameraFrame& frame) override;

  /// The last world's frames (the episode's; a world built later replaces an earlier one). Throws
  /// InternalError when no world was built while recording.
  io::Replay Take();

 private:
  void AddFrame(const sim::World& world);
  io::Replay replay_;
  std::vector<sim::RobotKind> kinds_;  // replay_.robots[i] is the world's robot of kinds_[i]
  std::int64_t last_steps_ = -1;
  int goals_a_ = 0, goals_b_ = 0;
  bool ball_out_ = false;
  bool built_ = false;
};

}  // namespace headstart::farm
