#pragma once
// One Bullet world of the soccer field: ground, boundary wall, two goals, a ball and up to two
// robots (a KidSize humanoid and a RoboSapien). Bullet stays behind this header (pimpl): callers
// see Eigen, our poses and ids only. A world is built for one episode and thrown away; in-place
// resets of a Bullet world are not deterministic, fresh worlds are.

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>

#include "core/field.hpp"
#include "core/geometry.hpp"
#include "core/observation.hpp"
#include "sim/robot_model.hpp"

namespace headstart::sim {

/// Physics parameters of the world. Defaults are documented where they are set (world.cpp) and in
/// the config help.
struct PhysicsSpec {
  double physics_hz = 240.0;        // fixed step, Hz
  int solver_iterations = 10;       // sequential-impulse iterations per step
  double gravity_mps2 = 9.81;       // m/s^2
  double ground_friction = 0.8;     // carpet, Coulomb coefficient
  double ball_restitution = 0.5;    // bounce of the ball off posts and robots
  double ball_rolling_friction = 0.02;   // rolling-resistance coefficient (Bullet gets it x radius, m)
  double ball_spinning_friction = 0.01;  // the same for spin about the vertical (x radius, m)
  double ball_linear_damping = 0.1;      // 1/s, air drag and carpet pile
};

/// Everything constant about a world, built once per run and shared read-only by every job.
struct WorldSpec {
  FieldSpec field;
  PhysicsSpec physics;
  RobotModel humanoid;      // from assets/robots/kidsize.urdf plus locomotion parameters
  RobotModel robosapien;    // from assets/robots/robosapien.urdf plus locomotion parameters
};

/// Where things start in one episode. A robot that is not present is not built.
struct WorldStart {
  bool humanoid_present = true;
  Pose2 humanoid_pose{-1.0, 0.0, 0.0};
  bool robosapien_present = true;
  Pose2 robosapien_pose{1.0, 1.0, kPi};
  Vec2 ball_position{0.0, 0.0};
  Vec2 ball_velocity{0.0, 0.0};
};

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

/// Figures of one world since it was built, for the episodes table.
struct WorldStats {
  double humanoid_walked_m = 0.0;
  double robosapien_walked_m = 0.0;
  double ball_travel_m = 0.0;
  int goals_a = 0;              // ball fully over goal A's line between the posts
  int goals_b = 0;
  bool ball_out = false;        // ball left the field over a line outside a goal
  bool diverged = false;        // a non-finite value appeared in the physics; the episode must end
  int tip_overs = 0;            // a robot's up axis leaned past 45 degrees
};

/// Throws InputError naming the field (e.g. "physics.physics_hz") and what is allowed when a value
/// of the spec cannot make a world.
void ValidateWorldSpec(const WorldSpec& spec);

/// Default field and physics with both robots from assets_dir/robots/*.urdf. Throws InputError
/// like LoadRobotModel.
WorldSpec DefaultWorldSpec(const std::string& assets_dir);

class World;

/// Sees every world built on its thread while a ScopedWorldObserver holds it: recorders (replays,
/// live viewers) get each physics step and camera frame without any task passing them along. With
/// none held a world only tests one pointer per step.
class WorldObserver {
 public:
  virtual ~WorldObserver() = default;
  /// After a world is built (its initial state).
  virtual void OnBuilt(const World& world) = 0;
  /// After every step and every Place* (the state changed).
  virtual void OnState(const World& world) = 0;
  /// After every camera frame a robot captured.
  virtual void OnCapture(const World& world, RobotKind robot, const CameraFrame& frame) = 0;
};

/// Holds `observer` for the worlds built on this thread until it goes out of scope (then the
/// previous one, if any, again). Not owned.
class ScopedWorldObserver {
 public:
  explicit ScopedWorldObserver(WorldObserver* observer);
  ~ScopedWorldObserver();
  ScopedWorldObserver(const ScopedWorldObserver&) = delete;
  ScopedWorldObserver& operator=(const ScopedWorldObserver&) = delete;

 private:
  WorldObserver* previous_;
};

class World {
 public:
  /// Builds the world. seed drives odometry noise and camera noise. Throws InputError when
  /// ValidateWorldSpec does.
  World(std::shared_ptr<const WorldSpec> spec, const WorldStart& start, std::uint64_t seed);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// Advances one fixed physics step (1 / physics_hz). After a divergence it does nothing.
  void Step();
  /// Advances whole steps covering at least `seconds`.
  void Advance(double seconds);
  double time_s() const;
  double dt_s() const;

  void SetWalk(RobotKind robot, const WalkCommand& command);
  /// Head joint targets, clamped to the URDF joint limits; moved at most at the joint's max speed.
  void SetHeadTarget(double pan_rad, double tilt_rad);
  HeadState head() const;

  // Ground truth, for rewards that use it, tests and statistics (never for a robot's own beliefs).
  Pose2 RobotPose(RobotKind robot) const;
  Vec3 RobotUpAxis(RobotKind robot) const;
  Vec3 BallPosition3() const;
  Vec2 BallPosition() const;
  Vec2 BallVelocity() const;
  const WorldStats& stats() const;

  /// Noisy odometry accumulated since the previous call (body frame at the previous call).
  Odometry TakeOdometry(RobotKind robot);
  /// One camera frame of the robot's camera at the current time (occlusion by ray tests).
  CameraFrame Capture(RobotKind robot);

  /// Teleports a robot (kidnapping, fixed-position training) and clears its velocity.
  void PlaceRobot(RobotKind robot, const Pose2& pose);
  /// Moves the ball onto the carpet and sets its velocity; it starts rolling without slipping.
  void PlaceBall(const Vec2& position, const Vec2& velocity = Vec2::Zero());
  /// Moves the ball's centre anywhere (e.g. in the air) with a velocity and no spin.
  void PlaceBall3(const Vec3& position, const Vec3& velocity = Vec3::Zero());

  bool present(RobotKind robot) const;
  /// The robot's root link frame (its body) in the field frame, in 3D.
  Eigen::Isometry3d BodyPose3(RobotKind robot) const;
  /// The camera frame (x optical axis, y left, z up) in the field frame, from the head or body.
  Eigen::Isometry3d CameraPose(RobotKind robot) const;
  /// Number of physics steps taken.
  std::int64_t steps() const;

  const WorldSpec& spec() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace headstart::sim
