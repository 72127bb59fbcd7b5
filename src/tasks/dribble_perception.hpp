#pragma once
// The dribbling robot's beliefs: camera frames and walk odometry in, a DribbleObservation out.
//   vision:       an ego-centric memory: each sighting of the ball or goal B is kept in the
//                 odometry frame (dead reckoning) for memory_s, then forgotten (not seen).
//   localisation: the robot's pose filter (GridLocaliser for the RoboSapien, as in the paper;
//                 PoseFilter for the humanoid); goal B from the estimate, the ball's last sighting
//                 kept in the field frame for ball_memory_s.

#include <memory>
#include <optional>

#include "core/field.hpp"
#include "core/observation.hpp"
#include "perception/grid_localiser.hpp"
#include "perception/pose_filter.hpp"
#include "tasks/dribble.hpp"

namespace headstart::tasks {

class DribblePerception {
 public:
  /// start_pose seeds the localisation filter (the robot is placed, not kidnapped). The goal it
  /// attacks is goal B (1) in dribbling; a duel's second robot attacks goal A (0).
  DribblePerception(const DribbleSpec& spec, const FieldSpec& field, const Pose2& start_pose,
                    int attacked_goal = 1);

  /// Odometry since the previous update (over dt_s), then the frame taken at time_s.
  void Update(const Odometry& odometry, double dt_s, const CameraFrame& frame);
  DribbleObservation Observe(double time_s) const;
  /// What Observe measures from: the pose estimate (vision: the dead-reckoned pose in the
  /// odometry frame, whose origin is the robot's start pose) and the ball and goal B points in
  /// the same frame (vision: remembered sightings; localisation: the ball's last sighting and the
  /// map's attacked goal); a point is known while it is remembered.
  struct Remembered {
    Pose2 pose;
    bool ball_known = false, goal_known = false;
    Vec2 ball{0.0, 0.0}, goal{0.0, 0.0};
  };
  Remembered Remember(double time_s) const;
  /// The localisation belief behind the observation (for recorders): one of them, or neither
  /// for vision without localisation.
  const perception::GridLocaliser* grid() const { return grid_ ? &*grid_ : nullptr; }
  const perception::PoseFilter* pose_filter() const { return filter_ ? &*filter_ : nullptr; }
  /// The frame sightings are kept in: the dead-reckoned pose (vision) or the field estimate
  /// (localisation). Other trackers (the duel's opponent memory) keep theirs in the same frame.
  Pose2 FramePose() const { return Estimate(); }

 private:
  struct Memory {
    Vec2 point{0.0, 0.0};  // odometry frame (vision) or field frame (localisation)
    double time_s = -1.0e9;
  };
  Pose2 Estimate() const;

  DribbleSpec spec_;
  FieldSpec field_;
  Pose2 odometry_pose_{};   // dead-reckoned pose in the frame of the first reading
  Memory ball_, posts_[2];  // posts 3 and 4 of goal B (posts 2 and 1 of goal A)
  int attacked_goal_ = 1;
  ObjectId post_ids_[2] = {ObjectId::kPost3, ObjectId::kPost4};
  std::optional<perception::GridLocaliser> grid_;
  std::optional<perception::PoseFilter> filter_;
};

}  // namespace headstart::tasks
