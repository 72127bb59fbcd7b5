#pragma once
// One Bullet world of the soccer field: ground, boundary wall, two goals, a ball and any number of
// robots of either kind (KidSize humanoids, RoboSapiens), each with its own id, team, head, camera
// and odometry. Bullet stays behind this header (pimpl): callers see Eigen, our poses and ids only.
// A world is built for one episode and thrown away; in-place resets of a Bullet world are not
// deterministic, fresh worlds are.

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/field.hpp"
#include "core/geometry.hpp"
#include "core/observation.hpp"
#include "sim/robot_model.hpp"

namespace headstart::sim {

/// Physics parameters of the world. Defaults are documented where they are set (world.cpp) and in
/// the config help.
struct PhysicsSpec {
  double physics_hz = 240.0;      // fixed step, Hz
  int solver_iterations = 10;     // sequential-impulse iterations per step
  double gravity_mps2 = 9.81;     // m/s^2
  double ground_friction = 0.8;   // carpet, Coulomb coefficient
  double ball_restitution = 0.5;  // bounce of the ball off posts and robots
  double ball_rolling_friction =
      0.02;  // rolling-resistance coefficient (Bullet gets it x radius, m)
  double ball_spinning_friction = 0.01;  // the same for spin about the vertical (x radius, m)
  double ball_linear_damping = 0.1;      // 1/s, air drag and carpet pile
};

/// A robot's id in its world: its index in the world's robot list (WorldStart::robots, then
/// WorldSpec::extra_robots), 0, 1, ...
using RobotId = int;
inline constexpr RobotId kNoRobot = -1;

/// One robot on the field at the start of an episode.
struct RobotPlacement {
  RobotKind kind = RobotKind::kHumanoid;
  Pose2 pose;
  int team = 0;  // 0 or 1: a label for tasks and records (which side a robot plays for)
};

/// Everything constant about a world, built once per run and shared read-only by every job.
struct WorldSpec {
  FieldSpec field;
  PhysicsSpec physics;
  RobotModel humanoid;    // from assets/robots/kidsize.urdf plus locomotion parameters
  RobotModel robosapien;  // from assets/robots/robosapien.urdf plus locomotion parameters
  // Robots every world of the run also holds, after the task's own (config key robots.extra):
  // opponents or obstacles that stand where they are placed unless a task drives them.
  std::vector<RobotPlacement> extra_robots;

  const RobotModel& model(RobotKind kind) const {
    return kind == RobotKind::kHumanoid ? humanoid : robosapien;
  }
};

/// Where things start in one episode: the task's robots in id order (ids 0, 1, ...; the spec's
/// extra robots follow them) and the ball.
struct WorldStart {
  /// A humanoid at (-1, 0) facing goal B (team 0), a RoboSapien at (1, 1) facing goal A (team 1).
  static std::vector<RobotPlacement> DefaultRobots();
  std::vector<RobotPlacement> robots = DefaultRobots();
  Vec2 ball_position{0.0, 0.0};
  Vec2 ball_velocity{0.0, 0.0};
};

/// Readable per-robot names for records: the first robot of a kind is named by its kind
/// ("humanoid", "robosapien"), later ones add their ordinal ("robosapien2", "robosapien3").
std::vector<std::string> RobotLabels(const std::vector<RobotPlacement>& robots);
/// The robots a world built from (spec, start) holds, in id order.
std::vector<RobotPlacement> WorldRobots(const WorldSpec& spec, const WorldStart& start);

/// Locomotion command: body-frame forward speed (m/s), sideways speed (m/s, humanoid only) and turn
/// rate (rad/s). Clamped to the robot model's limits; the RoboSapien snaps forward speed to its
/// nearest gait (0, slow, fast) and cannot walk and turn at once.
struct WalkCommand {
  double forward_mps = 0.0;
  double left_mps = 0.0;
  double turn_radps = 0.0;
};

struct HeadState {
  double pan_rad = 0.0;
  double tilt_rad = 0.0;
  double pan_rate_radps = 0.0;
  double tilt_rate_radps = 0.0;
};

/// Figures of one robot since its world was built.
struct RobotStats {
  double walked_m = 0.0;
  int tip_overs = 0;
};

/// Figures of one world since it was built, for the episodes table.
struct WorldStats {
  std::vector<RobotStats> robots;  // by RobotId
  double ball_travel_m = 0.0;
  int goals_a = 0;  // ball fully over goal A's line between the posts
  int goals_b = 0;
  bool ball_out = false;  // ball left the field over a line outside a goal
  bool diverged = false;  // a non-finite value appeared in the physics; the episode must end
  int tip_overs = 0;      // a robot's up axis leaned past 45 degrees (all robots)
};

/// Throws InputError naming the field (e.g. "physics.physics_hz") and what is allowed when a value
/// of the spec cannot make a world.
void ValidateWorldSpec(const WorldSpec& spec);

/// Default field and physics with both robots from assets_dir/robots/*.urdf. Throws InputError
/// like LoadRobotModel.
WorldSpec DefaultWorldSpec(const std::string& assets_dir);

/// The whole physics steps of `dt_s` that World::Advance takes to cover at least `seconds`.
std::int64_t StepsCovering(double seconds, double dt_s);

class World {
 public:
  /// Builds the world: field, ball, then the robots in id order (start.robots, then
  /// spec->extra_robots). seed drives odometry and camera noise; each robot draws from its own
  /// streams, numbered kind + 2 x (earlier robots of its kind), so adding a robot of one kind
  /// leaves the noise of the others as it was. Throws InputError when ValidateWorldSpec does.
  World(std::shared_ptr<const WorldSpec> spec, const WorldStart& start, std::uint64_t seed);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// Advances one fixed physics step (1 / physics_hz). After a divergence it does nothing.
  void Step();
  /// Advances whole steps covering at least `seconds` (StepsCovering).
  void Advance(double seconds);
  /// Called after every physics step (Step and Advance), for recorders that want the world at
  /// physics-step resolution; empty (the default) calls nothing. It must not change the world.
  void SetStepHook(std::function<void()> hook);
  double time_s() const;
  double dt_s() const;

  // Robots, by id (an id outside [0, robot_count) is an InternalError).
  int robot_count() const;
  RobotKind kind(RobotId robot) const;
  int team(RobotId robot) const;
  /// RobotLabels of this world's robots.
  const std::string& label(RobotId robot) const;
  const RobotModel& model(RobotId robot) const;
  /// The `ordinal`-th robot of a kind (0: the first), or kNoRobot.
  RobotId Find(RobotKind kind, int ordinal = 0) const;
  bool present(RobotKind kind) const { return Find(kind) != kNoRobot; }

  void SetWalk(RobotId robot, const WalkCommand& command);
  /// Head joint targets, clamped to the URDF joint limits; moved at most at the joint's max speed.
  /// Only robots with head_pan and head_tilt joints have a head (InternalError otherwise).
  void SetHeadTarget(RobotId robot, double pan_rad, double tilt_rad);
  /// The head's joints; zeros for a robot without a head.
  HeadState head(RobotId robot) const;
  bool has_head(RobotId robot) const;

  // Ground truth, for rewards that use it, tests and statistics (never for a robot's own beliefs).
  Pose2 RobotPose(RobotId robot) const;
  Vec3 RobotUpAxis(RobotId robot) const;
  Vec3 BallPosition3() const;
  Vec2 BallPosition() const;
  Vec2 BallVelocity() const;
  const WorldStats& stats() const;
  /// Contact points between two robots' bodies at their current poses, from Bullet's narrow phase
  /// (points penetrating or less than 5 mm apart); 0 when they do not touch.
  int ContactPoints(RobotId a, RobotId b) const;

  /// Noisy odometry accumulated since the previous call (body frame at the previous call).
  Odometry TakeOdometry(RobotId robot);
  /// One camera frame of the robot's camera at the current time (occlusion by ray tests). Other
  /// robots are detected as ObjectId::kRobot.
  CameraFrame Capture(RobotId robot);

  /// Teleports a robot (kidnapping, fixed-position training) and clears its velocity.
  void PlaceRobot(RobotId robot, const Pose2& pose);
  /// Moves the ball onto the carpet and sets its velocity; it starts rolling without slipping.
  void PlaceBall(const Vec2& position, const Vec2& velocity = Vec2::Zero());
  /// Moves the ball's centre anywhere (e.g. in the air) with a velocity and no spin.
  void PlaceBall3(const Vec3& position, const Vec3& velocity = Vec3::Zero());

  /// The robot's root link frame (its body) in the field frame, in 3D.
  Eigen::Isometry3d BodyPose3(RobotId robot) const;
  /// The camera frame (x optical axis, y left, z up) in the field frame, from the head or body.
  Eigen::Isometry3d CameraPose(RobotId robot) const;

  // The same by kind, for worlds with one robot of each kind (most tests and tools): the first
  // robot of that kind (InternalError when there is none).
  void SetWalk(RobotKind robot, const WalkCommand& command) { SetWalk(Need(robot), command); }
  void SetHeadTarget(RobotKind robot, double pan_rad, double tilt_rad) {
    SetHeadTarget(Need(robot), pan_rad, tilt_rad);
  }
  HeadState head(RobotKind robot) const { return head(Need(robot)); }
  Pose2 RobotPose(RobotKind robot) const { return RobotPose(Need(robot)); }
  Vec3 RobotUpAxis(RobotKind robot) const { return RobotUpAxis(Need(robot)); }
  Odometry TakeOdometry(RobotKind robot) { return TakeOdometry(Need(robot)); }
  CameraFrame Capture(RobotKind robot) { return Capture(Need(robot)); }
  void PlaceRobot(RobotKind robot, const Pose2& pose) { PlaceRobot(Need(robot), pose); }
  Eigen::Isometry3d BodyPose3(RobotKind robot) const { return BodyPose3(Need(robot)); }
  Eigen::Isometry3d CameraPose(RobotKind robot) const { return CameraPose(Need(robot)); }

  /// Number of physics steps taken.
  std::int64_t steps() const;

  const WorldSpec& spec() const;

 private:
  RobotId Need(RobotKind kind) const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace headstart::sim
