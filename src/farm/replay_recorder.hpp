#pragma once
// Records one episode as an io::Replay from the task's snapshots (tasks/snapshot.hpp): a frame per
// physics step (and one for the start) with every robot's true pose and head and the ball; each
// camera frame's detections, occluded objects, filter means and covariances and grid belief;
// every decision with its allowed actions, reward, Q-values and the agent's values; goals, the
// ball going out, kidnaps, filter resets, losing the pose and relocalising as events. Attach it to
// a job (Job::SetObserver) for the one episode it records.

#include <cstdint>
#include <memory>
#include <vector>

#include "io/replay.hpp"
#include "sim/world.hpp"
#include "tasks/snapshot.hpp"

namespace headstart::farm {

class ReplayRecorder final : public tasks::EpisodeObserver {
 public:
  /// `world`: the job's world (field, and the robots' cameras and footprints for drawing).
  explicit ReplayRecorder(std::shared_ptr<const sim::WorldSpec> world);

  bool WantsDecisions() const override { return true; }
  bool WantsFrames() const override { return true; }
  bool WantsPhysicsSteps() const override { return true; }
  void OnSnapshot(const tasks::Snapshot& snapshot) override;

  /// The recorded episode; the recorder is empty again afterwards. Throws InternalError when no
  /// snapshot arrived.
  io::Replay Take();

 private:
  struct RobotHistory {
    int kidnaps = 0, filter_resets = 0, relocalisations = 0;
    bool lost = false;
    bool ball_seen = false;
    bool memory_ball = false, memory_goal = false;  // remembered at least once
  };
  void Start(const tasks::Snapshot& snapshot);
  std::int64_t Frame(const tasks::Snapshot& snapshot);  // the snapshot's frame, added if new
  void AddCameraFrame(std::int64_t frame, const tasks::Snapshot& snapshot);
  void AddMemory(std::int64_t frame, const tasks::RobotSnapshot& r, io::ReplayRobot& robot,
                 RobotHistory& history);
  void AddEvents(std::int64_t frame, const tasks::Snapshot& snapshot);  // kidnaps, resets, ...
  void AddDecisions(std::int64_t frame, const tasks::Snapshot& snapshot);

  std::shared_ptr<const sim::WorldSpec> world_;
  io::Replay replay_;
  bool started_ = false;
  tasks::EpisodeKey key_;
  std::int64_t first_step_ = 0;
  int goals_a_ = 0, goals_b_ = 0;
  bool ball_out_ = false;
  std::vector<RobotHistory> history_;
  std::vector<int> decision_stream_;     // per robot: index into replay_.decisions, or -1
  std::vector<std::int64_t> chosen_at_;  // per robot: the frame its next decision is taken at
};

}  // namespace headstart::farm
