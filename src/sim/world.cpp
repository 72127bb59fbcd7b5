#include "sim/world.hpp"

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <vector>

#include "core/error.hpp"
#include "core/random.hpp"
#include "sim/camera.hpp"
#include "sim/kinematics.hpp"

namespace headstart::sim {

// Physics defaults (PhysicsSpec) and where they come from:
// - 240 Hz, 10 iterations: Bullet's recommended range for small bodies (a 6.5 cm ball moving at
//   5 m/s travels a third of its radius per step).
// - ground_friction 0.8: rubber-soled feet and a rubber ball on needle-felt carpet.
// - ball_restitution 0.5: a size-1 style plastic/foam ball dropped on a post or a robot shell.
// - ball_rolling_friction 0.02: rolling-resistance coefficient of a light ball on carpet (0.01 for
//   billiard cloth, 0.05+ for long grass). A ball pushed at 1 m/s rolls about 2.4 m.
// - ball_linear_damping 0.1 1/s: Bullet's damping multiplies velocity by (1 - d) each second.

void ValidateWorldSpec(const WorldSpec& spec) {
  const auto need = [](bool ok, const std::string& key, const std::string& allowed) {
    if (!ok) throw InputError("world spec: " + key + " " + allowed);
  };
  const PhysicsSpec& p = spec.physics;
  need(std::isfinite(p.physics_hz) && p.physics_hz >= 30.0 && p.physics_hz <= 10000.0,
       "physics.physics_hz", "must be in [30, 10000] Hz");
  need(p.solver_iterations >= 1 && p.solver_iterations <= 1000, "physics.solver_iterations",
       "must be in [1, 1000]");
  need(std::isfinite(p.gravity_mps2) && p.gravity_mps2 >= 0.0, "physics.gravity_mps2",
       "must be >= 0");
  need(std::isfinite(p.ground_friction) && p.ground_friction >= 0.0 && p.ground_friction <= 10.0,
       "physics.ground_friction", "must be in [0, 10]");
  need(std::isfinite(p.ball_restitution) && p.ball_restitution >= 0.0 && p.ball_restitution <= 1.0,
       "physics.ball_restitution", "must be in [0, 1]");
  need(std::isfinite(p.ball_rolling_friction) && p.ball_rolling_friction >= 0.0 &&
           p.ball_rolling_friction <= 1.0,
       "physics.ball_rolling_friction", "must be in [0, 1]");
  need(std::isfinite(p.ball_spinning_friction) && p.ball_spinning_friction >= 0.0 &&
           p.ball_spinning_friction <= 1.0,
       "physics.ball_spinning_friction", "must be in [0, 1]");
  need(std::isfinite(p.ball_linear_damping) && p.ball_linear_damping >= 0.0 &&
           p.ball_linear_damping <= 1.0,
       "physics.ball_linear_damping", "must be in [0, 1] (fraction of velocity lost per second)");
  const FieldSpec& f = spec.field;
  const auto positive = [&](double v, const std::string& key) {
    need(std::isfinite(v) && v > 0.0, key, "must be > 0");
  };
  positive(f.length_m, "field.length_m");
  positive(f.width_m, "field.width_m");
  positive(f.goal_width_m, "field.goal_width_m");
  positive(f.goal_height_m, "field.goal_height_m");
  positive(f.goal_depth_m, "field.goal_depth_m");
  positive(f.post_diameter_m, "field.post_diameter_m");
  positive(f.ball_radius_m, "field.ball_radius_m");
  positive(f.ball_mass_kg, "field.ball_mass_kg");
  positive(f.wall_height_m, "field.wall_height_m");
  need(std::isfinite(f.border_m) && f.border_m > f.goal_depth_m, "field.border_m",
       "must be finite and larger than field.goal_depth_m (the goals stand on the carpet)");
  need(f.goal_width_m + 2.0 * f.post_diameter_m < f.width_m, "field.goal_width_m",
       "must be smaller than field.width_m");
  need(f.goal_depth_m > f.post_diameter_m, "field.goal_depth_m",
       "must exceed field.post_diameter_m");
  for (const RobotModel* m : {&spec.humanoid, &spec.robosapien}) {
    const std::string who = "robot " + RobotName(m->kind) + " (" + m->urdf_path + ")";
    need(!m->links.empty(), who, "has no links (load it with LoadRobotModel)");
    const LocomotionModel& l = m->locomotion;
    need(l.slow_speed_mps >= 0 && l.fast_speed_mps >= l.slow_speed_mps, who + " locomotion speeds",
         "must satisfy 0 <= slow <= fast");
    need(l.max_backward_mps >= 0 && l.max_left_mps >= 0 && l.turn_rate_radps > 0,
         who + " locomotion", "needs backward and sideways limits >= 0 and a turn rate > 0");
    need(l.max_accel_mps2 > 0 && l.max_turn_accel_radps2 > 0, who + " locomotion accelerations",
         "must be > 0");
    need(l.odometry_noise_fraction >= 0, who + " odometry_noise_fraction", "must be >= 0");
    const CameraModel& c = m->camera;
    need(c.horizontal_fov_rad > 0 && c.horizontal_fov_rad < kPi && c.vertical_fov_rad > 0 &&
             c.vertical_fov_rad < kPi,
         who + " camera field of view", "must be in (0, 180) degrees");
    need(c.max_range_m > 0, who + " camera max_range_m", "must be > 0");
    need(c.false_positive_rate >= 0 && c.false_positive_rate <= 50,
         who + " camera false_positive_rate", "must be in [0, 50] per frame");
    need(m->FindLink(c.link) != nullptr, who + " camera link '" + c.link + "'", "is not a link");
  }
  need(spec.humanoid.kind == RobotKind::kHumanoid && spec.robosapien.kind == RobotKind::kRoboSapien,
       "robots", "humanoid and robosapien must be models of their kind");
  for (const RobotPlacement& extra : spec.extra_robots) {
    need(
        std::isfinite(extra.pose.x) && std::isfinite(extra.pose.y) && std::isfinite(extra.pose.phi),
        "robots.extra", "poses must be finite");
    need(extra.team == 0 || extra.team == 1, "robots.extra", "teams must be 0 or 1");
  }
}

std::vector<RobotPlacement> WorldStart::DefaultRobots() {
  return {{RobotKind::kHumanoid, {-1.0, 0.0, 0.0}, 0},
          {RobotKind::kRoboSapien, {1.0, 1.0, kPi}, 1}};
}

std::vector<std::string> RobotLabels(const std::vector<RobotPlacement>& robots) {
  std::vector<std::string> labels;
  int count[2] = {0, 0};
  for (const RobotPlacement& r : robots) {
    const int n = ++count[static_cast<int>(r.kind)];
    labels.push_back(RobotName(r.kind) + (n > 1 ? std::to_string(n) : ""));
  }
  return labels;
}

std::vector<RobotPlacement> WorldRobots(const WorldSpec& spec, const WorldStart& start) {
  std::vector<RobotPlacement> robots = start.robots;
  robots.insert(robots.end(), spec.extra_robots.begin(), spec.extra_robots.end());
  return robots;
}

WorldSpec DefaultWorldSpec(const std::string& assets_dir) {
  WorldSpec spec;
  spec.humanoid = DefaultRobotModel(RobotKind::kHumanoid, assets_dir);
  spec.robosapien = DefaultRobotModel(RobotKind::kRoboSapien, assets_dir);
  return spec;
}

namespace {

// Collision groups. Rays use Bullet's default group (1), so every object that a camera may see
// carries it in its mask. Robots do not touch the ground at all (see BuildRobot).
constexpr int kGroupRay = btBroadphaseProxy::DefaultFilter;
constexpr int kGroupGround = 1 << 1;
constexpr int kGroupObstacle = 1 << 2;
constexpr int kGroupBall = 1 << 3;
constexpr int kGroupRobot = 1 << 4;
// Camera rays run between points above the carpet, so they skip the ground plane (whose ray test
// is the costliest of all the shapes).
constexpr int kMaskGround = kGroupBall;
constexpr int kMaskObstacle = kGroupBall | kGroupRobot | kGroupRay;
constexpr int kMaskBall = kGroupGround | kGroupObstacle | kGroupRobot | kGroupRay;
constexpr int kMaskRobot = kGroupObstacle | kGroupBall | kGroupRobot | kGroupRay;

// Bullet combines friction and restitution of a pair as products, rolling friction as
// rolling_a x friction_b + rolling_b x friction_a. Giving one side the neutral value makes the
// other side's number the pair's number.
constexpr double kBallFriction = 1.0;        // ball-ground sliding friction = ground_friction
constexpr double kObstacleFriction = 0.5;    // painted posts and walls
constexpr double kNeutralRestitution = 1.0;  // posts, walls, robots: pair value = ball_restitution

constexpr double kWallThickness = 0.1;
constexpr double kNetThickness = 0.02;
constexpr double kTipOverCos = 0.70710678118654752;  // cos 45 deg

btVector3 Bt(const Vec3& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }
Vec3 Eig(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

btTransform Bt(const Eigen::Isometry3d& t) {
  const Eigen::Matrix3d& r = t.linear();
  const btMatrix3x3 basis(btScalar(r(0, 0)), btScalar(r(0, 1)), btScalar(r(0, 2)),
                          btScalar(r(1, 0)), btScalar(r(1, 1)), btScalar(r(1, 2)),
                          btScalar(r(2, 0)), btScalar(r(2, 1)), btScalar(r(2, 2)));
  return btTransform(basis, Bt(Vec3(t.translation())));
}

Eigen::Isometry3d Eig(const btTransform& t) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  const btMatrix3x3& b = t.getBasis();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.linear()(r, c) = b[r][c];
  }
  out.translation() = Eig(t.getOrigin());
  return out;
}

bool FiniteBody(const btRigidBody& body) {
  // A sum of finite floats is finite (values near FLT_MAX count as divergence too).
  const btTransform& t = body.getWorldTransform();
  const btMatrix3x3& b = t.getBasis();
  const btVector3 sum =
      t.getOrigin() + b[0] + b[1] + b[2] + body.getLinearVelocity() + body.getAngularVelocity();
  return std::isfinite(sum.x() + sum.y() + sum.z());
}

double Heading(const btTransform& t) {
  const btMatrix3x3& b = t.getBasis();
  return std::atan2(double(b[1][0]), double(b[0][0]));
}

// Shapes lose their collision margin inside their extents; small links need a small margin.
void SetMargin(btCollisionShape& shape, double smallest_half_extent) {
  shape.setMargin(btScalar(std::min(0.004, 0.2 * smallest_half_extent)));
}

std::unique_ptr<btCollisionShape> MakeLinkShape(const LinkModel& link) {
  std::unique_ptr<btConvexInternalShape> shape;
  switch (link.shape) {
    case LinkModel::Shape::kBox:
      shape = std::make_unique<btBoxShape>(Bt(Vec3(0.5 * link.size_m)));
      SetMargin(*shape, 0.5 * link.size_m.minCoeff());
      break;
    case LinkModel::Shape::kCylinder: {
      const double r = link.size_m.x(), half = 0.5 * link.size_m.z();
      shape = std::make_unique<btCylinderShapeZ>(Bt(Vec3(r, r, half)));
      SetMargin(*shape, std::min(r, half));
      break;
    }
    case LinkModel::Shape::kSphere:
      shape = std::make_unique<btSphereShape>(btScalar(link.size_m.x()));
      break;
  }
  return shape;
}

// Half extents of a link's shape in its collision frame.
Vec3 ShapeHalfExtents(const LinkModel& link) {
  switch (link.shape) {
    case LinkModel::Shape::kBox:
      return 0.5 * link.size_m;
    case LinkModel::Shape::kCylinder:
      return {link.size_m.x(), link.size_m.x(), 0.5 * link.size_m.z()};
    case LinkModel::Shape::kSphere:
      break;
  }
  return Vec3::Constant(link.size_m.x());
}

// A link rigidly fixed inside its parent's box (a camera in a head) adds nothing to collisions, and
// leaving it out saves a child per contact test and, when the head moves, per step.
bool InsideFixedParentBox(const RobotModel& model, const KinematicTree& tree, int link) {
  const int joint = tree.ParentJoint(link), parent = tree.ParentLink(link);
  if (joint < 0 || model.joints[joint].type != JointModel::Type::kFixed) return false;
  if (model.links[parent].shape != LinkModel::Shape::kBox) return false;
  const Eigen::Isometry3d in_parent =
      tree.CollisionInBase(parent).inverse() * tree.CollisionInBase(link);
  const Vec3 half = ShapeHalfExtents(model.links[link]),
             parent_half = ShapeHalfExtents(model.links[parent]);
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3 sign((corner & 1) ? 1 : -1, (corner & 2) ? 1 : -1, (corner & 4) ? 1 : -1);
    const Vec3 p = in_parent * Vec3(sign.cwiseProduct(half));
    if ((p.cwiseAbs() - parent_half).maxCoeff() > 1e-9) return false;
  }
  return true;
}

// A cylinder or sphere centred on the axes of every revolute joint above it (the neck on the pan
// axis) looks the same in every pose, so its collision child needs no update when the joints move.
bool SymmetricUnderItsJoints(const RobotModel& model, const KinematicTree& tree, int link) {
  const LinkModel& shape = model.links[link];
  if (shape.shape == LinkModel::Shape::kBox) return false;
  const Eigen::Isometry3d frame = tree.CollisionInBase(link);
  for (int at = link; tree.ParentJoint(at) >= 0; at = tree.ParentLink(at)) {
    const JointModel& joint = model.joints[tree.ParentJoint(at)];
    if (joint.type != JointModel::Type::kRevolute) continue;
    const Vec3 axis = tree.LinkInBase(at).linear() * joint.axis;
    const Vec3 offset = frame.translation() - tree.LinkInBase(at).translation();
    if (offset.cross(axis).norm() > 1e-9) return false;  // centre off the axis
    if (shape.shape == LinkModel::Shape::kCylinder &&
        frame.linear().col(2).cross(axis).norm() > 1e-9) {
      return false;
    }
  }
  return true;
}

// A robot's compound whose local AABB is fixed once to cover every head pose: moving the head
// then costs a few child-transform updates, not an AABB pass over every link per step. Its AABB
// tree of children lets camera rays skip the links they miss (half the cost of a frame).
class RobotCompound : public btCompoundShape {
 public:
  explicit RobotCompound(int children) : btCompoundShape(true, children) {}
  void FreezeAabb(const btVector3& lo, const btVector3& hi) {
    m_localAabbMin = lo;
    m_localAabbMax = hi;
    frozen_ = true;
  }
  void recalculateLocalAabb() override {
    if (!frozen_) btCompoundShape::recalculateLocalAabb();
  }

 private:
  bool frozen_ = false;
};

// Closest hit along a ray, skipping one body (the observing robot sees past its own shell).
struct RayIgnoringBody : public btCollisionWorld::ClosestRayResultCallback {
  RayIgnoringBody(const btVector3& from, const btVector3& to, const btCollisionObject* ignore)
      : ClosestRayResultCallback(from, to), ignore_(ignore) {}
  bool needsCollision(btBroadphaseProxy* proxy) const override {
    if (proxy->m_clientObject == ignore_) return false;
    return ClosestRayResultCallback::needsCollision(proxy);
  }

 private:
  const btCollisionObject* ignore_;
};

double Clamp(double v, double lo, double hi) { return std::min(std::max(v, lo), hi); }

double MoveToward(double current, double target, double max_step) {
  return current + Clamp(target - current, -max_step, max_step);
}

}  // namespace

struct World::Impl {
  struct Robot {
    RobotKind kind = RobotKind::kHumanoid;
    int team = 0;
    std::string label;
    const RobotModel* model = nullptr;
    std::unique_ptr<RobotCompound> compound;
    std::unique_ptr<btRigidBody> body;
    std::unique_ptr<KinematicTree> tree;
    std::vector<int> child_link;       // compound child -> link index
    std::vector<int> moving_children;  // children whose shape changes with the joints
    std::vector<double> joint_positions;
    double stance_z = 0.0;
    int camera_link = -1;
    // Locomotion: the commanded target and the ramped command applied to the body.
    WalkCommand target, current;
    // Pose after the last step (heading unwrapped) for odometry and statistics.
    double x = 0, y = 0, heading = 0;
    // Odometry reference: the pose at the last TakeOdometry, and the motion since.
    double ref_x = 0, ref_y = 0, ref_heading = 0;
    double path_m = 0, turned_rad = 0;
    double walked_m = 0;
    int tip_overs = 0;
    bool tipped = false;
    RandomStream odometry_rng, camera_rng;
    // Head (kinematic servos, see StepHead); only robots with head_pan and head_tilt joints.
    int pan_joint = -1, tilt_joint = -1;
    double pan_target = 0, tilt_target = 0;
    HeadState head;
    bool has_head() const { return pan_joint >= 0; }
    std::deque<CameraFrame> delayed;  // frames captured but not yet delivered (camera latency)
  };

  std::shared_ptr<const WorldSpec> spec;
  double dt = 0;
  std::int64_t step_count = 0;
  std::function<void()> step_hook;  // SetStepHook; empty unless a recorder listens
  WorldStats stats;
  bool ball_in_goal = false;
  Vec2 ball_last{0, 0};

  // Bullet objects. Declaration order matters: members are destroyed in reverse, so the dynamics
  // world goes first (it unregisters every object), then bodies, shapes and the world's parts.
  std::unique_ptr<btDefaultCollisionConfiguration> configuration;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btRigidBody>> statics;
  std::array<btRigidBody*, kPostCount> posts{};
  std::unique_ptr<btRigidBody> ball;
  std::vector<std::unique_ptr<Robot>> robots;  // by RobotId
  std::unique_ptr<btDiscreteDynamicsWorld> world;
  struct Candidate {
    ObjectId id;
    const btCollisionObject* object;
    Vec3 point;
  };
  std::vector<Candidate> candidates;  // Capture's objects, sized once

  Impl(std::shared_ptr<const WorldSpec> world_spec, const WorldStart& start, std::uint64_t seed);

  Robot& GetRobot(RobotId id) {
    HEADSTART_DEMAND(id >= 0 && id < static_cast<int>(robots.size()),
                     "robot " + std::to_string(id) + " is not in this world");
    return *robots[static_cast<std::size_t>(id)];
  }
  const Robot& GetRobot(RobotId id) const {
    HEADSTART_DEMAND(id >= 0 && id < static_cast<int>(robots.size()),
                     "robot " + std::to_string(id) + " is not in this world");
    return *robots[static_cast<std::size_t>(id)];
  }

  btRigidBody* AddStatic(std::unique_ptr<btCollisionShape> shape, const Vec3& position,
                         double friction, double restitution, int group, int mask);
  void AddBox(const Vec3& centre, const Vec3& half_extents);
  void BuildField();
  void BuildBall(const WorldStart& start);
  void BuildRobot(const RobotPlacement& placement, int stream, const std::string& label,
                  std::uint64_t seed);
  void FreezeHeadSweep(Robot& r);

  void PlaceRobot(Robot& robot, const Pose2& pose);
  void DriveRobot(Robot& robot);
  void AfterStepRobot(Robot& robot);
  void StepHead(Robot& robot);
  void AfterStepBall();
  void Step();
  Eigen::Isometry3d CameraPose(const Robot& robot) const;
  CameraFrame Capture(Robot& robot);
  CameraFrame CaptureNow(Robot& robot);
};

World::Impl::Impl(std::shared_ptr<const WorldSpec> world_spec, const WorldStart& start,
                  std::uint64_t seed)
    : spec(std::move(world_spec)) {
  HEADSTART_DEMAND(spec != nullptr, "a world needs a spec");
  ValidateWorldSpec(*spec);
  const PhysicsSpec& physics = spec->physics;
  dt = 1.0 / physics.physics_hz;

  // Small pools: a field has a few dozen contact pairs at most, and the default 4096-entry pools
  // cost more to build than the rest of the world. Bullet falls back to the heap if they run out.
  btDefaultCollisionConstructionInfo info;
  info.m_defaultMaxPersistentManifoldPoolSize = 64;
  info.m_defaultMaxCollisionAlgorithmPoolSize = 64;
  configuration = std::make_unique<btDefaultCollisionConfiguration>(info);
  dispatcher = std::make_unique<btCollisionDispatcher>(configuration.get());
  broadphase = std::make_unique<btDbvtBroadphase>();
  solver = std::make_unique<btSequentialImpulseConstraintSolver>();
  world = std::make_unique<btDiscreteDynamicsWorld>(dispatcher.get(), broadphase.get(),
                                                    solver.get(), configuration.get());
  world->setGravity(btVector3(0, 0, btScalar(-physics.gravity_mps2)));
  // Static colliders never move: only moving bodies get their AABB recomputed each step.
  world->setForceUpdateAllAabbs(false);
  world->getDispatchInfo().m_deterministicOverlappingPairs = true;
  // Bullet ignores a continuous-collision hit when the step's motion into the surface is below this
  // (default 4 cm, i.e. 9.6 m/s at 240 Hz); 1 mm lets the ball's sweep act at kicking speeds.
  world->getDispatchInfo().m_allowedCcdPenetration = btScalar(0.001);
  btContactSolverInfo& solver_info = world->getSolverInfo();
  solver_info.m_numIterations = physics.solver_iterations;
  solver_info.m_solverMode &= ~SOLVER_RANDMIZE_ORDER;

  BuildField();
  BuildBall(start);
  const std::vector<RobotPlacement> placements = WorldRobots(*spec, start);
  const std::vector<std::string> labels = RobotLabels(placements);
  int of_kind[2] = {0, 0};
  for (std::size_t i = 0; i < placements.size(); ++i) {
    const int kind = static_cast<int>(placements[i].kind);
    // Noise streams numbered kind + 2 x ordinal: a world of one humanoid and one RoboSapien draws
    // what it always drew, whichever of them is present.
    BuildRobot(placements[i], kind + 2 * of_kind[kind]++, labels[i], seed);
  }
  stats.robots.resize(robots.size());
  candidates.resize(static_cast<std::size_t>(kPostCount) + robots.size());
}

btRigidBody* World::Impl::AddStatic(std::unique_ptr<btCollisionShape> shape, const Vec3& position,
                                    double friction, double restitution, int group, int mask) {
  btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, shape.get());
  info.m_startWorldTransform.setIdentity();
  info.m_startWorldTransform.setOrigin(Bt(position));
  info.m_friction = btScalar(friction);
  info.m_restitution = btScalar(restitution);
  auto body = std::make_unique<btRigidBody>(info);
  world->addRigidBody(body.get(), group, mask);
  shapes.push_back(std::move(shape));
  statics.push_back(std::move(body));
  return statics.back().get();
}

void World::Impl::AddBox(const Vec3& centre, const Vec3& half_extents) {
  auto shape = std::make_unique<btBoxShape>(Bt(half_extents));
  SetMargin(*shape, half_extents.minCoeff());
  AddStatic(std::move(shape), centre, kObstacleFriction, kNeutralRestitution, kGroupObstacle,
            kMaskObstacle);
}

void World::Impl::BuildField() {
  const FieldSpec& f = spec->field;
  const PhysicsSpec& p = spec->physics;

  // Carpet: rolling and spinning resistance live on the ground so that they act on ball-carpet
  // contacts only (the ball's own sliding friction is 1, see kBallFriction).
  {
    auto plane = std::make_unique<btStaticPlaneShape>(btVector3(0, 0, 1), btScalar(0));
    btRigidBody* ground = AddStatic(std::move(plane), Vec3::Zero(), p.ground_friction, 0.0,
                                    kGroupGround, kMaskGround);
    ground->setRollingFriction(btScalar(p.ball_rolling_friction * f.ball_radius_m));
    ground->setSpinningFriction(btScalar(p.ball_spinning_friction * f.ball_radius_m));
  }

  // Boundary wall around the carpet.
  const double hx = 0.5 * f.length_m + f.border_m, hy = 0.5 * f.width_m + f.border_m;
  const double t = 0.5 * kWallThickness, hz = 0.5 * f.wall_height_m;
  AddBox({hx + t, 0, hz}, {t, hy + 2 * t, hz});
  AddBox({-hx - t, 0, hz}, {t, hy + 2 * t, hz});
  AddBox({0, hy + t, hz}, {hx, t, hz});
  AddBox({0, -hy - t, hz}, {hx, t, hz});

  // Goals: posts and crossbar as cylinders, a net (back, sides, roof) as thin boxes.
  const double pr = 0.5 * f.post_diameter_m;
  const double post_height = f.goal_height_m + f.post_diameter_m;
  const double net_t = 0.5 * kNetThickness;
  for (int goal = 0; goal < 2; ++goal) {
    const double side = goal == 0 ? -1.0 : 1.0;
    for (int k = 0; k < 2; ++k) {
      const int index = 2 * goal + k;
      const Vec2 at = f.PostPosition(index);
      auto post = std::make_unique<btCylinderShapeZ>(Bt(Vec3(pr, pr, 0.5 * post_height)));
      SetMargin(*post, pr);
      posts[index] =
          AddStatic(std::move(post), {at.x(), at.y(), 0.5 * post_height}, kObstacleFriction,
                    kNeutralRestitution, kGroupObstacle, kMaskObstacle);
      posts[index]->setUserIndex(index);
    }
    const double line_x = side * 0.5 * f.length_m;
    auto bar = std::make_unique<btCylinderShape>(  // Y axis: along the goal line
        Bt(Vec3(pr, 0.5 * f.goal_width_m + f.post_diameter_m, pr)));
    SetMargin(*bar, pr);
    AddStatic(std::move(bar), {line_x, 0, f.goal_height_m + pr}, kObstacleFriction,
              kNeutralRestitution, kGroupObstacle, kMaskObstacle);
    const double inner_y = 0.5 * f.goal_width_m + pr;  // net hangs on the posts' centre line
    const double net_half_x = 0.5 * (f.goal_depth_m - pr);
    const double net_mid_x = side * (0.5 * f.length_m + pr + net_half_x);
    const double net_hz = 0.5 * f.goal_height_m;
    AddBox({side * (0.5 * f.length_m + f.goal_depth_m + net_t), 0, net_hz},
           {net_t, inner_y + net_t, net_hz});
    AddBox({net_mid_x, inner_y + net_t, net_hz}, {net_half_x, net_t, net_hz});
    AddBox({net_mid_x, -inner_y - net_t, net_hz}, {net_half_x, net_t, net_hz});
    AddBox({net_mid_x, 0, f.goal_height_m + net_t}, {net_half_x, inner_y, net_t});
  }
}

void World::Impl::BuildBall(const WorldStart& start) {
  const FieldSpec& f = spec->field;
  const PhysicsSpec& p = spec->physics;
  auto sphere = std::make_unique<btSphereShape>(btScalar(f.ball_radius_m));
  btVector3 inertia(0, 0, 0);
  sphere->calculateLocalInertia(btScalar(f.ball_mass_kg), inertia);
  btRigidBody::btRigidBodyConstructionInfo info(btScalar(f.ball_mass_kg), nullptr, sphere.get(),
                                                inertia);
  info.m_startWorldTransform.setIdentity();
  info.m_friction = btScalar(kBallFriction);
  info.m_restitution = btScalar(p.ball_restitution);
  // Damp spin as much as travel: drag slows the whole rolling motion, not only the centre.
  info.m_linearDamping = btScalar(p.ball_linear_damping);
  info.m_angularDamping = btScalar(p.ball_linear_damping);
  ball = std::make_unique<btRigidBody>(info);
  ball->setActivationState(DISABLE_DEACTIVATION);
  // Continuous collision: whenever the ball moves more than a tenth of its radius in a step
  // (1.6 m/s), sweep a sphere 3% smaller than it against the static colliders, so that a hard shot
  // neither passes a post, net or wall nor sinks into one by more than 2 mm. (A sweep inside the
  // ball keeps resting contacts, the carpet under it, from counting as hits.)
  ball->setCcdMotionThreshold(btScalar(0.1 * f.ball_radius_m));
  ball->setCcdSweptSphereRadius(btScalar(0.97 * f.ball_radius_m));
  ball->setUserIndex(static_cast<int>(ObjectId::kBall));
  shapes.push_back(std::move(sphere));
  world->addRigidBody(ball.get(), kGroupBall, kMaskBall);
  HEADSTART_DEMAND(start.ball_position.allFinite() && start.ball_velocity.allFinite(),
                   "ball start must be finite");
  const double r = f.ball_radius_m;
  const Vec2 v = start.ball_velocity;
  ball->setWorldTransform(btTransform(
      btQuaternion::getIdentity(), Bt(Vec3(start.ball_position.x(), start.ball_position.y(), r))));
  ball->setLinearVelocity(Bt(Vec3(v.x(), v.y(), 0)));
  ball->setAngularVelocity(Bt(Vec3(-v.y() / r, v.x() / r, 0)));
  world->updateSingleAabb(ball.get());
  ball_last = start.ball_position;
}

void World::Impl::BuildRobot(const RobotPlacement& placement, int stream, const std::string& label,
                             std::uint64_t seed) {
  auto robot = std::make_unique<Robot>();
  Robot& r = *robot;
  const RobotKind kind = placement.kind;
  r.kind = kind;
  r.team = placement.team;
  r.label = label;
  r.model = &spec->model(kind);
  const RobotModel& model = *r.model;
  r.tree = std::make_unique<KinematicTree>(model);
  r.joint_positions.assign(model.joints.size(), 0.0);
  r.camera_link = r.tree->LinkIndex(model.camera.link);
  HEADSTART_DEMAND(r.camera_link >= 0, "camera link checked by ValidateWorldSpec");

  // The base body is one compound of every link's collision shape in the root link's frame.
  r.compound = std::make_unique<RobotCompound>(static_cast<int>(model.links.size()));
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  for (int l = 0; l < static_cast<int>(model.links.size()); ++l) {
    const LinkModel& link = model.links[l];
    std::unique_ptr<btCollisionShape> shape = MakeLinkShape(link);
    const btTransform child = Bt(r.tree->CollisionInBase(l));
    if (!InsideFixedParentBox(model, *r.tree, l)) {
      r.compound->addChildShape(child, shape.get());
      const int index = r.compound->getNumChildShapes() - 1;
      r.child_link.push_back(l);
      if (r.tree->LinkMoves(l) && !SymmetricUnderItsJoints(model, *r.tree, l)) {
        r.moving_children.push_back(index);
      }
      shapes.push_back(std::move(shape));
    }
    // Inertia about the root origin: each link's principal inertia (axes taken as the link's) moved
    // by the parallel-axis theorem.
    const Eigen::Isometry3d& link_in_base = r.tree->LinkInBase(l);
    const Vec3 c = link_in_base * link.com_m;
    const Eigen::Matrix3d rot = link_in_base.linear();
    inertia += rot * link.inertia_diagonal.asDiagonal() * rot.transpose() +
               link.mass_kg * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
  }
  r.stance_z = StanceHeight(model);
  if (!r.moving_children.empty()) FreezeHeadSweep(r);

  // Upright by construction: rotation only about the vertical (angular factor 0,0,1) and no
  // vertical motion (linear factor 1,1,0) at stance height, so a robot cannot tip over, bounce or
  // sink. The walking gait itself is not simulated: the tasks need where the body goes and what it
  // pushes, and this keeps robots out of ground contacts (most of a step's solver work) while the
  // body still collides with the ball, posts, walls and the other robot with its real mass.
  // Friction 0: the body is driven by setting its velocity each step, and carpet friction would
  // only eat into the commanded speed.
  const double mass = model.total_mass_kg();
  btRigidBody::btRigidBodyConstructionInfo info(
      btScalar(mass), nullptr, r.compound.get(),
      btVector3(btScalar(inertia(0, 0)), btScalar(inertia(1, 1)), btScalar(inertia(2, 2))));
  info.m_startWorldTransform.setIdentity();
  info.m_friction = 0;
  info.m_restitution = btScalar(kNeutralRestitution);
  r.body = std::make_unique<btRigidBody>(info);
  r.body->setAngularFactor(btVector3(0, 0, 1));
  r.body->setLinearFactor(btVector3(1, 1, 0));
  r.body->setActivationState(DISABLE_DEACTIVATION);
  r.body->setUserIndex(static_cast<int>(ObjectId::kRobot));
  world->addRigidBody(r.body.get(), kGroupRobot, kMaskRobot);

  r.odometry_rng =
      RandomStream(DeriveSeed(seed, "sim.odometry", static_cast<std::uint64_t>(stream)));
  r.camera_rng = RandomStream(DeriveSeed(seed, "sim.camera", static_cast<std::uint64_t>(stream)));

  if (kind == RobotKind::kHumanoid) {
    r.pan_joint = r.tree->JointIndex("head_pan");
    r.tilt_joint = r.tree->JointIndex("head_tilt");
    HEADSTART_DEMAND(r.pan_joint >= 0 && r.tilt_joint >= 0,
                     "head joints checked by LoadRobotModel");
  }
  robots.push_back(std::move(robot));
  PlaceRobot(r, placement.pose);
  r.ref_x = r.x;
  r.ref_y = r.y;
  r.ref_heading = r.heading;
}

// Bounds every pose of the moving links without sampling: a point of a link moved by revolute
// joints J1 (topmost) .. Jk stays within |J1 - J2| + ... + |Jk-1 - Jk| + |point - Jk| of J1's
// origin, since each joint rotates about its own origin. The compound's AABB becomes the union of
// the resting links and those spheres.
void World::Impl::FreezeHeadSweep(Robot& r) {
  const RobotModel& model = *r.model;
  const KinematicTree& tree = *r.tree;
  btVector3 lo, hi;
  r.compound->getAabb(btTransform::getIdentity(), lo, hi);
  for (const int child : r.moving_children) {
    const int link = r.child_link[child];
    std::vector<Vec3> joints;  // revolute joint origins from this link up to the root
    for (int at = link; tree.ParentJoint(at) >= 0; at = tree.ParentLink(at)) {
      if (model.joints[tree.ParentJoint(at)].type == JointModel::Type::kRevolute) {
        joints.push_back(
            tree.LinkInBase(at).translation());  // a joint's frame is its child's frame
      }
    }
    btVector3 child_lo, child_hi;
    r.compound->getChildShape(child)->getAabb(Bt(tree.CollisionInBase(link)), child_lo, child_hi);
    double radius = 0.0;
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3 p((corner & 1) ? child_hi.x() : child_lo.x(),
                   (corner & 2) ? child_hi.y() : child_lo.y(),
                   (corner & 4) ? child_hi.z() : child_lo.z());
      radius = std::max(radius, (p - joints.front()).norm());
    }
    for (std::size_t k = 1; k < joints.size(); ++k) radius += (joints[k] - joints[k - 1]).norm();
    const Vec3 centre = joints.back();
    lo.setMin(Bt(Vec3(centre.array() - radius)));
    hi.setMax(Bt(Vec3(centre.array() + radius)));
  }
  r.compound->FreezeAabb(lo, hi);
}

void World::Impl::PlaceRobot(Robot& r, const Pose2& pose) {
  HEADSTART_DEMAND(std::isfinite(pose.x) && std::isfinite(pose.y) && std::isfinite(pose.phi),
                   "robot pose must be finite");
  // Keep the odometry since the last reading, so a teleport (kidnapping) does not show in it.
  const double c = std::cos(r.ref_heading), s = std::sin(r.ref_heading);
  const double pending_x = c * (r.x - r.ref_x) + s * (r.y - r.ref_y);
  const double pending_y = -s * (r.x - r.ref_x) + c * (r.y - r.ref_y);
  const double pending_phi = r.heading - r.ref_heading;

  btTransform t(btQuaternion(btVector3(0, 0, 1), btScalar(pose.phi)),
                btVector3(btScalar(pose.x), btScalar(pose.y), btScalar(r.stance_z)));
  r.body->setWorldTransform(t);
  r.body->setLinearVelocity(btVector3(0, 0, 0));
  r.body->setAngularVelocity(btVector3(0, 0, 0));
  r.body->clearForces();
  r.current = WalkCommand{};
  world->updateSingleAabb(r.body.get());
  if (r.body->getBroadphaseHandle()) {
    broadphase->getOverlappingPairCache()->cleanProxyFromPairs(r.body->getBroadphaseHandle(),
                                                               dispatcher.get());
  }
  r.x = t.getOrigin().x();
  r.y = t.getOrigin().y();
  r.heading = Heading(t);
  r.ref_heading = r.heading - pending_phi;
  const double rc = std::cos(r.ref_heading), rs = std::sin(r.ref_heading);
  r.ref_x = r.x - (rc * pending_x - rs * pending_y);
  r.ref_y = r.y - (rs * pending_x + rc * pending_y);
}

void World::Impl::DriveRobot(Robot& r) {
  const LocomotionModel& loco = r.model->locomotion;
  const double dv = loco.max_accel_mps2 * dt, dw = loco.max_turn_accel_radps2 * dt;
  r.current.forward_mps = MoveToward(r.current.forward_mps, r.target.forward_mps, dv);
  r.current.left_mps = MoveToward(r.current.left_mps, r.target.left_mps, dv);
  r.current.turn_radps = MoveToward(r.current.turn_radps, r.target.turn_radps, dw);
  // Body axes in the field frame are the basis columns: no trigonometry per step.
  const btMatrix3x3& b = r.body->getWorldTransform().getBasis();
  const btScalar f = btScalar(r.current.forward_mps), l = btScalar(r.current.left_mps);
  r.body->setLinearVelocity(btVector3(f * b[0][0] + l * b[0][1], f * b[1][0] + l * b[1][1], 0));
  r.body->setAngularVelocity(btVector3(0, 0, btScalar(r.current.turn_radps)));
}

void World::Impl::AfterStepRobot(Robot& r) {
  const btTransform& t = r.body->getWorldTransform();
  const double x = t.getOrigin().x(), y = t.getOrigin().y();
  const double step = std::hypot(x - r.x, y - r.y);
  const double turn = AngleDifference(Heading(t), WrapAngle(r.heading));
  r.x = x;
  r.y = y;
  r.heading += turn;
  r.path_m += step;
  r.turned_rad += std::abs(turn);
  r.walked_m += step;
  const bool tipped = t.getBasis()[2][2] < kTipOverCos;
  if (tipped && !r.tipped) {
    ++stats.tip_overs;
    ++r.tip_overs;
  }
  r.tipped = tipped;
}

// The head servos are kinematic: each step a joint moves toward its (clamped) target by at most
// max speed x dt, and the head's collision children follow. Servos (Dynamixel) are position
// controlled, so this is what the real head does; a motorised btHingeConstraint would let impacts
// push the joint past its limits (limits are soft in the solver) and would cost a constraint row
// per joint per iteration on every step.
void World::Impl::StepHead(Robot& r) {
  const RobotModel& model = *r.model;
  const JointModel& pan = model.joints[r.pan_joint];
  const JointModel& tilt = model.joints[r.tilt_joint];
  const double old_pan = r.joint_positions[r.pan_joint], old_tilt = r.joint_positions[r.tilt_joint];
  const double new_pan = MoveToward(old_pan, r.pan_target, pan.max_speed_radps * dt);
  const double new_tilt = MoveToward(old_tilt, r.tilt_target, tilt.max_speed_radps * dt);
  r.head.pan_rate_radps = (new_pan - old_pan) / dt;
  r.head.tilt_rate_radps = (new_tilt - old_tilt) / dt;
  if (new_pan == old_pan && new_tilt == old_tilt) return;
  r.joint_positions[r.pan_joint] = new_pan;
  r.joint_positions[r.tilt_joint] = new_tilt;
  r.head.pan_rad = new_pan;
  r.head.tilt_rad = new_tilt;
  r.tree->Update(r.joint_positions);
  for (const int child : r.moving_children) {
    r.compound->updateChildTransform(child, Bt(r.tree->CollisionInBase(r.child_link[child])),
                                     false);
  }
  r.compound->recalculateLocalAabb();
}

void World::Impl::AfterStepBall() {
  const FieldSpec& f = spec->field;
  const btVector3& p = ball->getWorldTransform().getOrigin();
  const double x = p.x(), y = p.y(), z = p.z(), r = f.ball_radius_m;
  stats.ball_travel_m += std::hypot(x - ball_last.x(), y - ball_last.y());
  ball_last = {x, y};
  const bool past_goal_line = std::abs(x) > 0.5 * f.length_m + r;
  const bool in_goal = past_goal_line && std::abs(y) < 0.5 * f.goal_width_m && z < f.goal_height_m;
  if (in_goal && !ball_in_goal) ++(x < 0 ? stats.goals_a : stats.goals_b);
  ball_in_goal = in_goal;
  if (!in_goal && (past_goal_line || std::abs(y) > 0.5 * f.width_m + r)) stats.ball_out = true;
}

void World::Impl::Step() {
  if (stats.diverged) return;
  for (auto& r : robots) DriveRobot(*r);
  for (auto& r : robots) {
    if (r->has_head()) StepHead(*r);
  }
  const btScalar step = btScalar(dt);
  world->stepSimulation(step, 1, step);
  ++step_count;

  bool finite = FiniteBody(*ball);
  for (auto& r : robots) finite = finite && FiniteBody(*r->body);
  if (!finite) {
    stats.diverged = true;
    return;
  }
  for (std::size_t i = 0; i < robots.size(); ++i) {
    AfterStepRobot(*robots[i]);
    stats.robots[i].walked_m = robots[i]->walked_m;
    stats.robots[i].tip_overs = robots[i]->tip_overs;
  }
  AfterStepBall();
}

Eigen::Isometry3d World::Impl::CameraPose(const Robot& r) const {
  Eigen::Isometry3d camera = r.tree->LinkInBase(r.camera_link);
  camera.translation() += camera.linear() * r.model->camera.offset_m;
  return Eig(r.body->getWorldTransform()) * camera;
}

// Latency: the frame taken now joins a queue; the caller gets the oldest frame that is at least
// latency_s old (older undelivered ones are dropped, as a vision pipeline drops stale images).
CameraFrame World::Impl::Capture(Robot& r) {
  const double latency = r.model->camera.latency_s;
  if (!(latency > 0.0)) return CaptureNow(r);
  r.delayed.push_back(CaptureNow(r));
  const double due = double(step_count) * dt - latency + 1e-9;
  while (r.delayed.size() >= 2 && r.delayed[1].time_s <= due) r.delayed.pop_front();
  if (r.delayed.front().time_s > due) {
    CameraFrame empty;  // nothing delivered yet
    empty.time_s = double(step_count) * dt;
    return empty;
  }
  CameraFrame frame = std::move(r.delayed.front());
  r.delayed.pop_front();
  return frame;
}

CameraFrame World::Impl::CaptureNow(Robot& r) {
  CameraFrame frame;
  frame.time_s = double(step_count) * dt;
  if (stats.diverged) return frame;
  const CameraModel& camera = r.model->camera;
  const double head_speed =
      r.has_head() ? std::hypot(r.head.pan_rate_radps, r.head.tilt_rate_radps) : 0.0;
  if (BlurredOut(camera, head_speed))
    return frame;  // motion blur: nothing recognisable in this frame
  const LocomotionModel& legs = r.model->locomotion;
  ViewConditions view;
  view.head_speed_radps = head_speed;
  view.walk_fraction = std::max(
      std::abs(r.current.forward_mps) / std::max({legs.slow_speed_mps, legs.fast_speed_mps, 1e-9}),
      std::abs(r.current.turn_radps) / std::max(legs.turn_rate_radps, 1e-9));
  const FieldSpec& f = spec->field;
  const Eigen::Isometry3d camera_in_world = CameraPose(r);
  const Eigen::Isometry3d world_in_camera = camera_in_world.inverse();
  const Pose2 body{r.x, r.y, WrapAngle(r.heading)};
  const btVector3 from = Bt(Vec3(camera_in_world.translation()));

  int count = 0;
  for (int i = 0; i < kPostCount; ++i) {
    const Vec2 at = f.PostPosition(i);
    candidates[static_cast<std::size_t>(count++)] = {
        static_cast<ObjectId>(i), posts[i], {at.x(), at.y(), 0.5 * f.goal_height_m}};
  }
  candidates[static_cast<std::size_t>(count++)] = {ObjectId::kBall, ball.get(),
                                                   Eig(ball->getWorldTransform().getOrigin())};
  for (const auto& other : robots) {
    if (other.get() == &r) continue;
    candidates[static_cast<std::size_t>(count++)] = {
        ObjectId::kRobot, other->body.get(), Eig(other->body->getWorldTransform().getOrigin())};
  }

  frame.detections.reserve(8);
  std::array<bool, kPostCount> post_seen{};
  for (int i = 0; i < count; ++i) {
    const Candidate& c = candidates[static_cast<std::size_t>(i)];
    const Vec3 in_camera = world_in_camera * c.point;
    if (!InFieldOfView(camera, in_camera)) continue;
    RayIgnoringBody ray(from, Bt(c.point), r.body.get());
    world->rayTest(from, Bt(c.point), ray);
    if (ray.hasHit() && ray.m_collisionObject != c.object) {  // something is in the way
      frame.occluded.push_back(c.id);
      continue;
    }
    const RangeBearing truth = ToRangeBearing(body, c.point.head<2>());
    view.off_axis =
        std::abs(std::atan2(in_camera.y(), in_camera.x())) / (0.5 * camera.horizontal_fov_rad);
    if (!r.camera_rng.Bernoulli(DetectionProbability(camera, truth.range, view))) continue;
    Detection d;
    d.object = c.id;
    d.range_sigma_m = RangeSigma(camera, truth.range);
    d.bearing_sigma_rad = BearingSigma(camera, truth.range);
    d.range_m = std::max(0.0, truth.range + r.camera_rng.Normal(0.0, d.range_sigma_m));
    d.bearing_rad = WrapAngle(truth.bearing + r.camera_rng.Normal(0.0, d.bearing_sigma_rad));
    if (static_cast<int>(c.id) < kPostCount) post_seen[static_cast<int>(c.id)] = true;
    frame.detections.push_back(d);
  }
  // Posts of one goal look alike: the side is known only when the other post is seen too.
  for (Detection& d : frame.detections) {
    const int id = static_cast<int>(d.object);
    if (id < kPostCount) d.side_known = post_seen[id ^ 1];
    if (id < kPostCount && d.side_known && camera.side_lost_probability > 0.0) {
      d.side_known = !r.camera_rng.Bernoulli(camera.side_lost_probability);
    }
  }
  if (camera.wrong_goal_probability > 0.0) {
    // Goal colours confused: both posts of that goal are reported as the point-mirrored posts of
    // the other goal, a consistent wrong picture (the field is point-symmetric).
    for (int goal = 0; goal < 2; ++goal) {
      if (!post_seen[2 * goal] && !post_seen[2 * goal + 1]) continue;
      if (!r.camera_rng.Bernoulli(camera.wrong_goal_probability)) continue;
      for (Detection& d : frame.detections) {
        const int id = static_cast<int>(d.object);
        if (id < kPostCount && id / 2 == goal) {
          d.object = static_cast<ObjectId>(kPostCount - 1 - id);
          d.false_positive = true;
        }
      }
    }
  }
  if (camera.clutter_ball_rate > 0.0) {
    // Ball-coloured things beyond the lines (shirts, bags, the far carpet edge): a Poisson count
    // per frame, each on a ray in the horizontal field of view, 0.1-1.5 m past the field edge.
    const double limit = std::exp(-camera.clutter_ball_rate);
    int n = 0;
    for (double product = r.camera_rng.Uniform(); product > limit;
         product *= r.camera_rng.Uniform())
      ++n;
    const Vec3 axis = camera_in_world.linear().col(0);
    const double heading = std::atan2(axis.y(), axis.x());
    for (int k = 0; k < n; ++k) {
      const double ray = heading + r.camera_rng.Uniform(-0.5, 0.5) * camera.horizontal_fov_rad;
      const double beyond = r.camera_rng.Uniform(0.1, 1.5);
      const double edge =
          DistanceToFieldEdge(body.position(), ray, 0.5 * f.length_m, 0.5 * f.width_m);
      const Vec3 point(body.x + (edge + beyond) * std::cos(ray),
                       body.y + (edge + beyond) * std::sin(ray), f.ball_radius_m);
      if (!InFieldOfView(camera, world_in_camera * point)) continue;
      const RangeBearing rb = ToRangeBearing(body, point.head<2>());
      Detection d;
      d.object = ObjectId::kBall;
      d.range_sigma_m = RangeSigma(camera, rb.range);
      d.bearing_sigma_rad = BearingSigma(camera, rb.range);
      d.range_m = std::max(0.0, rb.range + r.camera_rng.Normal(0.0, d.range_sigma_m));
      d.bearing_rad = WrapAngle(rb.bearing + r.camera_rng.Normal(0.0, d.bearing_sigma_rad));
      d.false_positive = true;
      frame.detections.push_back(d);
    }
  }

  if (camera.false_positive_rate > 0.0) {
    // Poisson count by multiplying uniforms (Knuth); the rate is small.
    const double limit = std::exp(-camera.false_positive_rate);
    int n = 0;
    for (double product = r.camera_rng.Uniform(); product > limit;
         product *= r.camera_rng.Uniform())
      ++n;
    const Vec3 axis = camera_in_world.linear().col(0);
    const double camera_heading = std::atan2(axis.y(), axis.x()) - body.phi;
    for (int k = 0; k < n; ++k) {
      Detection d;
      d.object = static_cast<ObjectId>(r.camera_rng.Index(kLookTargetCount));
      const double range = r.camera_rng.Uniform(0.2, camera.max_range_m);
      d.range_m = range;
      d.bearing_rad =
          WrapAngle(camera_heading + r.camera_rng.Uniform(-0.5, 0.5) * camera.horizontal_fov_rad);
      d.range_sigma_m = RangeSigma(camera, range);
      d.bearing_sigma_rad = BearingSigma(camera, range);
      d.side_known = false;
      d.false_positive = true;
      frame.detections.push_back(d);
    }
  }
  return frame;
}

// ---------------------------------------------------------------------------------------------

World::World(std::shared_ptr<const WorldSpec> spec, const WorldStart& start, std::uint64_t seed)
    : impl_(std::make_unique<Impl>(std::move(spec), start, seed)) {}

World::~World() = default;

void World::Step() {
  impl_->Step();
  if (impl_->step_hook) impl_->step_hook();
}

std::int64_t StepsCovering(double seconds, double dt_s) {
  return static_cast<std::int64_t>(std::ceil(seconds / dt_s - 1e-9));
}

void World::Advance(double seconds) {
  const std::int64_t n = StepsCovering(seconds, impl_->dt);
  for (std::int64_t i = 0; i < n; ++i) Step();
}

void World::SetStepHook(std::function<void()> hook) { impl_->step_hook = std::move(hook); }

double World::time_s() const { return double(impl_->step_count) * impl_->dt; }
double World::dt_s() const { return impl_->dt; }
std::int64_t World::steps() const { return impl_->step_count; }

int World::robot_count() const { return static_cast<int>(impl_->robots.size()); }
RobotKind World::kind(RobotId robot) const { return impl_->GetRobot(robot).kind; }
int World::team(RobotId robot) const { return impl_->GetRobot(robot).team; }
const std::string& World::label(RobotId robot) const { return impl_->GetRobot(robot).label; }
const RobotModel& World::model(RobotId robot) const { return *impl_->GetRobot(robot).model; }

RobotId World::Find(RobotKind kind, int ordinal) const {
  for (std::size_t i = 0; i < impl_->robots.size(); ++i) {
    if (impl_->robots[i]->kind == kind && ordinal-- == 0) return static_cast<RobotId>(i);
  }
  return kNoRobot;
}

RobotId World::Need(RobotKind kind) const {
  const RobotId id = Find(kind);
  HEADSTART_DEMAND(id != kNoRobot, RobotName(kind) + " is not in this world");
  return id;
}

void World::SetWalk(RobotId robot, const WalkCommand& command) {
  HEADSTART_DEMAND(std::isfinite(command.forward_mps) && std::isfinite(command.left_mps) &&
                       std::isfinite(command.turn_radps),
                   "walk command must be finite");
  Impl::Robot& r = impl_->GetRobot(robot);
  const LocomotionModel& m = r.model->locomotion;
  WalkCommand target;
  if (r.kind == RobotKind::kHumanoid) {
    target.forward_mps = Clamp(command.forward_mps, -m.max_backward_mps,
                               std::max(m.slow_speed_mps, m.fast_speed_mps));
    target.left_mps = Clamp(command.left_mps, -m.max_left_mps, m.max_left_mps);
    target.turn_radps = Clamp(command.turn_radps, -m.turn_rate_radps, m.turn_rate_radps);
  } else {
    // Gaits: nearest of (0, slow, fast) forward and (-rate, 0, rate) turning; a turn takes
    // precedence because the toy turns on the spot and cannot do both.
    const double fwd = command.forward_mps;
    target.forward_mps = fwd < 0.5 * m.slow_speed_mps                        ? 0.0
                         : fwd < 0.5 * (m.slow_speed_mps + m.fast_speed_mps) ? m.slow_speed_mps
                                                                             : m.fast_speed_mps;
    const double turn = command.turn_radps;
    target.turn_radps = std::abs(turn) < 0.5 * m.turn_rate_radps ? 0.0
                        : turn > 0                               ? m.turn_rate_radps
                                                                 : -m.turn_rate_radps;
    if (target.turn_radps != 0.0) target.forward_mps = 0.0;
  }
  r.target = target;
}

void World::SetHeadTarget(RobotId robot, double pan_rad, double tilt_rad) {
  HEADSTART_DEMAND(!std::isnan(pan_rad) && !std::isnan(tilt_rad), "head target must not be NaN");
  Impl::Robot& r = impl_->GetRobot(robot);
  HEADSTART_DEMAND(r.has_head(), r.label + " has no head");
  const JointModel& pan = r.model->joints[r.pan_joint];
  const JointModel& tilt = r.model->joints[r.tilt_joint];
  r.pan_target = Clamp(pan_rad, pan.lower_rad, pan.upper_rad);
  r.tilt_target = Clamp(tilt_rad, tilt.lower_rad, tilt.upper_rad);
}

HeadState World::head(RobotId robot) const { return impl_->GetRobot(robot).head; }
bool World::has_head(RobotId robot) const { return impl_->GetRobot(robot).has_head(); }

Pose2 World::RobotPose(RobotId robot) const {
  const btTransform& t = impl_->GetRobot(robot).body->getWorldTransform();
  return {t.getOrigin().x(), t.getOrigin().y(), Heading(t)};
}

Vec3 World::RobotUpAxis(RobotId robot) const {
  const btMatrix3x3& b = impl_->GetRobot(robot).body->getWorldTransform().getBasis();
  return {b[0][2], b[1][2], b[2][2]};
}

Vec3 World::BallPosition3() const { return Eig(impl_->ball->getWorldTransform().getOrigin()); }
Vec2 World::BallPosition() const { return BallPosition3().head<2>(); }
Vec2 World::BallVelocity() const { return Eig(impl_->ball->getLinearVelocity()).head<2>(); }
const WorldStats& World::stats() const { return impl_->stats; }

namespace {

// Counts the contact points Bullet's narrow phase finds between two bodies at their current poses.
struct ContactCounter : btCollisionWorld::ContactResultCallback {
  int points = 0;
  btScalar addSingleResult(btManifoldPoint& /*point*/, const btCollisionObjectWrapper* /*a*/,
                           int /*part_a*/, int /*index_a*/, const btCollisionObjectWrapper* /*b*/,
                           int /*part_b*/, int /*index_b*/) override {
    ++points;
    return 0;
  }
};

}  // namespace

int World::ContactPoints(RobotId a, RobotId b) const {
  // A fresh narrow-phase test at the bodies' current poses: the step's own contact manifolds were
  // made before the step moved the bodies, and a pushing pair alternates between touching and
  // just-resolved poses from one step to the next.
  constexpr btScalar kTouchDistance = btScalar(0.005);  // m: touching within 5 mm
  btRigidBody* body_a = impl_->GetRobot(a).body.get();
  btRigidBody* body_b = impl_->GetRobot(b).body.get();
  btVector3 min_a, max_a, min_b, max_b;
  body_a->getAabb(min_a, max_a);
  body_b->getAabb(min_b, max_b);
  const btVector3 touching(kTouchDistance, kTouchDistance, kTouchDistance);
  if (!TestAabbAgainstAabb2(min_a - touching, max_a + touching, min_b, max_b))
    return 0;  // far apart: no test
  ContactCounter counter;
  counter.m_closestDistanceThreshold = kTouchDistance;
  impl_->world->contactPairTest(body_a, body_b, counter);
  return counter.points;
}

Odometry World::TakeOdometry(RobotId robot) {
  Impl::Robot& r = impl_->GetRobot(robot);
  const double c = std::cos(r.ref_heading), s = std::sin(r.ref_heading);
  const double dx = r.x - r.ref_x, dy = r.y - r.ref_y;
  Odometry odo;
  odo.dx_m = c * dx + s * dy;
  odo.dy_m = -s * dx + c * dy;
  odo.dphi_rad = r.heading - r.ref_heading;
  // Error grows with the motion of this reading: translation sigma = fraction x path, heading sigma
  // = fraction x (turned angle + path, 1 rad per metre), as slipping feet scuff both.
  const double k = r.model->locomotion.odometry_noise_fraction;
  if (k > 0.0 && (r.path_m > 0.0 || r.turned_rad > 0.0)) {
    odo.dx_m += r.odometry_rng.Normal(0.0, k * r.path_m);
    odo.dy_m += r.odometry_rng.Normal(0.0, k * r.path_m);
    odo.dphi_rad += r.odometry_rng.Normal(0.0, k * (r.turned_rad + r.path_m));
  }
  r.ref_x = r.x;
  r.ref_y = r.y;
  r.ref_heading = r.heading;
  r.path_m = 0.0;
  r.turned_rad = 0.0;
  return odo;
}

CameraFrame World::Capture(RobotId robot) { return impl_->Capture(impl_->GetRobot(robot)); }

void World::PlaceRobot(RobotId robot, const Pose2& pose) {
  impl_->PlaceRobot(impl_->GetRobot(robot), pose);
}

void World::PlaceBall(const Vec2& position, const Vec2& velocity) {
  const double r = impl_->spec->field.ball_radius_m;
  PlaceBall3(Vec3(position.x(), position.y(), r), Vec3(velocity.x(), velocity.y(), 0.0));
  impl_->ball->setAngularVelocity(Bt(Vec3(-velocity.y() / r, velocity.x() / r, 0.0)));
}

void World::PlaceBall3(const Vec3& position, const Vec3& velocity) {
  // Non-finite values pass through on purpose: the next Step reports them as a divergence.
  btRigidBody& ball = *impl_->ball;
  ball.setWorldTransform(btTransform(btQuaternion::getIdentity(), Bt(position)));
  ball.setLinearVelocity(Bt(velocity));
  ball.setAngularVelocity(btVector3(0, 0, 0));
  ball.clearForces();
  if (position.allFinite()) {
    impl_->world->updateSingleAabb(&ball);
    impl_->broadphase->getOverlappingPairCache()->cleanProxyFromPairs(ball.getBroadphaseHandle(),
                                                                      impl_->dispatcher.get());
  }
  impl_->ball_last = position.head<2>();
  impl_->ball_in_goal = false;
}

Eigen::Isometry3d World::BodyPose3(RobotId robot) const {
  return Eig(impl_->GetRobot(robot).body->getWorldTransform());
}

Eigen::Isometry3d World::CameraPose(RobotId robot) const {
  return impl_->CameraPose(impl_->GetRobot(robot));
}

const WorldSpec& World::spec() const { return *impl_->spec; }

}  // namespace headstart::sim
