// Cost of the simulation: one physics step of the field World against the same bodies in a bare
// btDiscreteDynamicsWorld (same dt, one internal step, same solver iterations, deactivation off),
// one camera frame per robot, and building a World.

#include <benchmark/benchmark.h>
#include <btBulletDynamicsCommon.h>

#include <memory>
#include <vector>

#include "sim/kinematics.hpp"
#include "sim/world.hpp"

namespace headstart::sim {
namespace {

std::shared_ptr<const WorldSpec> Spec() {
  static const std::shared_ptr<const WorldSpec> spec = std::make_shared<const WorldSpec>(
      DefaultWorldSpec(std::string(HEADSTART_SOURCE_DIR) + "/assets"));
  return spec;
}

// The scene every step benchmark runs: the humanoid walks a circle, the RoboSapien turns on the
// spot, the ball rolls away and comes to rest.
WorldStart BenchStart() {
  WorldStart start;
  start.robots[0].pose = {-1.0, 0.0, 0.0};  // the humanoid
  start.robots[1].pose = {1.0, 1.0, kPi};   // the RoboSapien
  start.ball_position = {0.5, -1.0};
  start.ball_velocity = {0.8, -0.3};
  return start;
}
constexpr WalkCommand kHumanoidWalk{0.25, 0.0, 0.8};
constexpr WalkCommand kRoboSapienWalk{0.0, 0.0, 0.6};

// ---- the bare Bullet world with the same bodies ------------------------------------------------

btVector3 Bt(const Vec3& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }

struct BareWorld {
  btDefaultCollisionConstructionInfo info;
  std::unique_ptr<btDefaultCollisionConfiguration> configuration;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btRigidBody>> bodies;
  btRigidBody* humanoid = nullptr;
  btRigidBody* robosapien = nullptr;
  std::unique_ptr<btDiscreteDynamicsWorld> world;
  btScalar dt;

  ~BareWorld() {
    for (auto& body : bodies) world->removeRigidBody(body.get());
  }

  btRigidBody* Add(std::unique_ptr<btCollisionShape> shape, double mass, const btVector3& inertia,
                   const btTransform& at, double friction, double restitution, int group,
                   int mask) {
    btRigidBody::btRigidBodyConstructionInfo ci(btScalar(mass), nullptr, shape.get(), inertia);
    ci.m_startWorldTransform = at;
    ci.m_friction = btScalar(friction);
    ci.m_restitution = btScalar(restitution);
    bodies.push_back(std::make_unique<btRigidBody>(ci));
    shapes.push_back(std::move(shape));
    btRigidBody* body = bodies.back().get();
    if (mass > 0) body->setActivationState(DISABLE_DEACTIVATION);  // statics sleep, as in World
    world->addRigidBody(body, group, mask);
    return body;
  }
  btRigidBody* AddBox(const Vec3& centre, const Vec3& half) {
    btTransform at(btQuaternion::getIdentity(), Bt(centre));
    auto box = std::make_unique<btBoxShape>(Bt(half));
    box->setMargin(btScalar(std::min(0.004, 0.2 * half.minCoeff())));
    return Add(std::move(box), 0, btVector3(0, 0, 0), at, 0.5, 1.0, 4, 1 | 8 | 16);
  }

  btRigidBody* AddRobot(const RobotModel& model, const Pose2& pose) {
    KinematicTree tree(model);
    auto compound = std::make_unique<btCompoundShape>(true);
    double min_z = 0;
    for (int l = 0; l < tree.link_count(); ++l) {
      const LinkModel& link = model.links[l];
      std::unique_ptr<btCollisionShape> shape;
      if (link.shape == LinkModel::Shape::kBox) {
        shape = std::make_unique<btBoxShape>(Bt(Vec3(0.5 * link.size_m)));
      } else if (link.shape == LinkModel::Shape::kCylinder) {
        shape = std::make_unique<btCylinderShapeZ>(
            Bt(Vec3(link.size_m.x(), link.size_m.x(), 0.5 * link.size_m.z())));
      } else {
        shape = std::make_unique<btSphereShape>(btScalar(link.size_m.x()));
      }
      shape->setMargin(btScalar(std::min(0.004, 0.1 * link.size_m.minCoeff())));
      const Eigen::Isometry3d frame = tree.CollisionInBase(l);
      const Eigen::Quaterniond q(frame.linear());
      const btTransform child(
          btQuaternion(btScalar(q.x()), btScalar(q.y()), btScalar(q.z()), btScalar(q.w())),
          Bt(Vec3(frame.translation())));
      btVector3 lo, hi;
      shape->getAabb(child, lo, hi);
      min_z = std::min(min_z, double(lo.z()));
      compound->addChildShape(child, shape.get());
      shapes.push_back(std::move(shape));
    }
    btVector3 inertia;
    compound->calculateLocalInertia(btScalar(model.total_mass_kg()), inertia);
    const btTransform at(btQuaternion(btVector3(0, 0, 1), btScalar(pose.phi)),
                         btVector3(btScalar(pose.x), btScalar(pose.y), btScalar(-min_z + 0.001)));
    btRigidBody* body =
        Add(std::move(compound), model.total_mass_kg(), inertia, at, 0.0, 1.0, 16, 1 | 4 | 8 | 16);
    body->setAngularFactor(btVector3(0, 0, 1));
    body->setLinearFactor(btVector3(1, 1, 0));
    return body;
  }

  explicit BareWorld(const WorldSpec& spec, const WorldStart& start) {
    const FieldSpec& f = spec.field;
    const PhysicsSpec& p = spec.physics;
    dt = btScalar(1.0 / p.physics_hz);
    info.m_defaultMaxPersistentManifoldPoolSize = 64;
    info.m_defaultMaxCollisionAlgorithmPoolSize = 64;
    configuration = std::make_unique<btDefaultCollisionConfiguration>(info);
    dispatcher = std::make_unique<btCollisionDispatcher>(configuration.get());
    broadphase = std::make_unique<btDbvtBroadphase>();
    solver = std::make_unique<btSequentialImpulseConstraintSolver>();
    world = std::make_unique<btDiscreteDynamicsWorld>(dispatcher.get(), broadphase.get(),
                                                      solver.get(), configuration.get());
    world->setGravity(btVector3(0, 0, btScalar(-p.gravity_mps2)));
    world->setForceUpdateAllAabbs(false);
    world->getSolverInfo().m_numIterations = p.solver_iterations;
    world->getDispatchInfo().m_deterministicOverlappingPairs = true;
    world->getDispatchInfo().m_allowedCcdPenetration = btScalar(0.001);

    btRigidBody* ground =
        Add(std::make_unique<btStaticPlaneShape>(btVector3(0, 0, 1), btScalar(0)), 0,
            btVector3(0, 0, 0), btTransform::getIdentity(), p.ground_friction, 0.0, 2, 1 | 8);
    ground->setRollingFriction(btScalar(p.ball_rolling_friction * f.ball_radius_m));
    ground->setSpinningFriction(btScalar(p.ball_spinning_friction * f.ball_radius_m));
    const double hx = 0.5 * f.length_m + f.border_m, hy = 0.5 * f.width_m + f.border_m,
                 hz = 0.5 * f.wall_height_m;
    AddBox({hx + 0.05, 0, hz}, {0.05, hy + 0.1, hz});
    AddBox({-hx - 0.05, 0, hz}, {0.05, hy + 0.1, hz});
    AddBox({0, hy + 0.05, hz}, {hx, 0.05, hz});
    AddBox({0, -hy - 0.05, hz}, {hx, 0.05, hz});
    const double pr = 0.5 * f.post_diameter_m, post_h = f.goal_height_m + f.post_diameter_m;
    for (int goal = 0; goal < 2; ++goal) {
      const double side = goal == 0 ? -1.0 : 1.0;
      for (int k = 0; k < 2; ++k) {
        const Vec2 at = f.PostPosition(2 * goal + k);
        auto post = std::make_unique<btCylinderShapeZ>(
            btVector3(btScalar(pr), btScalar(pr), btScalar(0.5 * post_h)));
        post->setMargin(btScalar(std::min(0.004, 0.2 * pr)));
        Add(std::move(post), 0, btVector3(0, 0, 0),
            btTransform(btQuaternion::getIdentity(), Bt(Vec3(at.x(), at.y(), 0.5 * post_h))), 0.5,
            1.0, 4, 1 | 8 | 16);
      }
      const double x = side * 0.5 * f.length_m;
      auto bar = std::make_unique<btCylinderShape>(btVector3(
          btScalar(pr), btScalar(0.5 * f.goal_width_m + f.post_diameter_m), btScalar(pr)));
      bar->setMargin(btScalar(std::min(0.004, 0.2 * pr)));
      Add(std::move(bar), 0, btVector3(0, 0, 0),
          btTransform(btQuaternion::getIdentity(), Bt(Vec3(x, 0, f.goal_height_m + pr))), 0.5, 1.0,
          4, 1 | 8 | 16);
      const double inner_y = 0.5 * f.goal_width_m + pr, half_x = 0.5 * (f.goal_depth_m - pr);
      const double mid_x = side * (0.5 * f.length_m + pr + half_x), nz = 0.5 * f.goal_height_m;
      AddBox({side * (0.5 * f.length_m + f.goal_depth_m + 0.01), 0, nz},
             {0.01, inner_y + 0.01, nz});
      AddBox({mid_x, inner_y + 0.01, nz}, {half_x, 0.01, nz});
      AddBox({mid_x, -inner_y - 0.01, nz}, {half_x, 0.01, nz});
      AddBox({mid_x, 0, f.goal_height_m + 0.01}, {half_x, inner_y, 0.01});
    }
    auto sphere = std::make_unique<btSphereShape>(btScalar(f.ball_radius_m));
    btVector3 inertia;
    sphere->calculateLocalInertia(btScalar(f.ball_mass_kg), inertia);
    btRigidBody* ball = Add(
        std::move(sphere), f.ball_mass_kg, inertia,
        btTransform(btQuaternion::getIdentity(),
                    Bt(Vec3(start.ball_position.x(), start.ball_position.y(), f.ball_radius_m))),
        1.0, p.ball_restitution, 8, 1 | 2 | 4 | 16);
    ball->setDamping(btScalar(p.ball_linear_damping), btScalar(p.ball_linear_damping));
    ball->setCcdMotionThreshold(btScalar(0.1 * f.ball_radius_m));
    ball->setCcdSweptSphereRadius(btScalar(0.97 * f.ball_radius_m));
    ball->setLinearVelocity(Bt(Vec3(start.ball_velocity.x(), start.ball_velocity.y(), 0)));
    humanoid = AddRobot(spec.humanoid, start.robots[0].pose);
    robosapien = AddRobot(spec.robosapien, start.robots[1].pose);
  }

  static void Drive(btRigidBody* body, const WalkCommand& c) {
    const btMatrix3x3& b = body->getWorldTransform().getBasis();
    const btScalar f = btScalar(c.forward_mps), l = btScalar(c.left_mps);
    body->setLinearVelocity(btVector3(f * b[0][0] + l * b[0][1], f * b[1][0] + l * b[1][1], 0));
    body->setAngularVelocity(btVector3(0, 0, btScalar(c.turn_radps)));
  }

  void Step() {
    Drive(humanoid, kHumanoidWalk);
    Drive(robosapien, kRoboSapienWalk);
    world->stepSimulation(dt, 1, dt);
  }
};

// ---- benchmarks --------------------------------------------------------------------------------

void WarmWorld(World& world) {
  world.SetWalk(RobotKind::kHumanoid, kHumanoidWalk);
  world.SetWalk(RobotKind::kRoboSapien, kRoboSapienWalk);
  world.Advance(2.0);
}

void BM_WorldStep(benchmark::State& state) {
  World world(Spec(), BenchStart(), 1);
  WarmWorld(world);
  for (auto _ : state) world.Step();
  benchmark::DoNotOptimize(world.BallPosition3());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_WorldStep);

void BM_WorldStepHeadScanning(benchmark::State& state) {
  World world(Spec(), BenchStart(), 1);
  WarmWorld(world);
  std::int64_t i = 0;
  for (auto _ : state) {
    // A new target every 0.25 s, alternating sides: the head is moving most of the time.
    if (i++ % 60 == 0)
      world.SetHeadTarget(RobotKind::kHumanoid, (i / 60) % 2 ? 1.5 : -1.5,
                          (i / 60) % 3 ? 0.4 : -0.2);
    world.Step();
  }
  benchmark::DoNotOptimize(world.head(RobotKind::kHumanoid));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_WorldStepHeadScanning);

void BM_BareBulletStep(benchmark::State& state) {
  BareWorld bare(*Spec(), BenchStart());
  for (int i = 0; i < 480; ++i) bare.Step();
  for (auto _ : state) bare.Step();
  benchmark::DoNotOptimize(bare.humanoid->getWorldTransform());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_BareBulletStep);

// A scene where each camera has several objects in view.
World CaptureScene() {
  WorldStart start;
  start.robots[0].pose = {1.0, 0.0,
                          0.0};  // the humanoid faces goal B: both posts, the ball, the RoboSapien
  start.robots[1].pose = {2.3, -0.5, 2.6};  // the RoboSapien faces the humanoid and the ball
  start.ball_position = {1.9, 0.3};
  return World(Spec(), start, 1);
}

void BM_CaptureHumanoid(benchmark::State& state) {
  World world = CaptureScene();
  std::size_t seen = 0;
  for (auto _ : state) seen += world.Capture(RobotKind::kHumanoid).detections.size();
  state.counters["detections_per_frame"] = double(seen) / double(state.iterations());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CaptureHumanoid);

void BM_CaptureRoboSapien(benchmark::State& state) {
  World world = CaptureScene();
  std::size_t seen = 0;
  for (auto _ : state) seen += world.Capture(RobotKind::kRoboSapien).detections.size();
  state.counters["detections_per_frame"] = double(seen) / double(state.iterations());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CaptureRoboSapien);

void BM_WorldBuild(benchmark::State& state) {
  const auto spec = Spec();
  const WorldStart start = BenchStart();
  std::uint64_t seed = 0;
  for (auto _ : state) {
    World world(spec, start, seed++);
    benchmark::DoNotOptimize(world.time_s());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_WorldBuild);

void BM_BareBulletBuild(benchmark::State& state) {
  const auto spec = Spec();
  const WorldStart start = BenchStart();
  for (auto _ : state) {
    BareWorld bare(*spec, start);
    benchmark::DoNotOptimize(bare.dt);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_BareBulletBuild);

}  // namespace
}  // namespace headstart::sim

BENCHMARK_MAIN();
