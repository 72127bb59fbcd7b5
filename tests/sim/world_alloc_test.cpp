// World::Step must not allocate: the head-actuation experiment steps worlds tens of millions of
// times. Every operator new of this program and every Bullet allocation is counted. Bullet itself
// makes one small temporary per step: the sorted copy of the overlapping pairs that
// m_deterministicOverlappingPairs asks for
// (btHashedOverlappingPairCache::processAllOverlappingPairs).

#include <LinearMath/btAlignedAllocator.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <new>

#include "sim/world.hpp"
#include "sim_test_util.hpp"

namespace {
long g_news = 0;
long g_bullet_allocs = 0;

void* CountedMalloc(std::size_t size) {
  ++g_news;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* CountedAligned(std::size_t size, std::align_val_t align) {
  ++g_news;
  const std::size_t a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void* BulletAlloc(size_t size, int alignment) {
  ++g_bullet_allocs;
  return std::aligned_alloc(static_cast<std::size_t>(alignment),
                            (size + static_cast<std::size_t>(alignment) - 1) /
                                static_cast<std::size_t>(alignment) *
                                static_cast<std::size_t>(alignment));
}
void BulletFree(void* p) { std::free(p); }
}  // namespace

void* operator new(std::size_t size) { return CountedMalloc(size); }
void* operator new[](std::size_t size) { return CountedMalloc(size); }
void* operator new(std::size_t size, std::align_val_t align) { return CountedAligned(size, align); }
void* operator new[](std::size_t size, std::align_val_t align) {
  return CountedAligned(size, align);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace headstart::sim {
namespace {

TEST(WorldAllocations, StepAllocatesNothingOnceWarm) {
  btAlignedAllocSetCustomAligned(BulletAlloc, BulletFree);
  World world(testing::DefaultSpec(), WorldStart{}, 3);
  world.SetWalk(RobotKind::kHumanoid, {0.25, 0.0, 0.8});
  world.SetWalk(RobotKind::kRoboSapien, {0.0, 0.0, 0.6});
  world.PlaceBall({0.0, -1.0}, {0.5, 0.2});
  world.Advance(2.0);
  const long news = g_news, bullet = g_bullet_allocs;
  for (int i = 0; i < 2400; ++i) {
    if (i % 60 == 0)
      world.SetHeadTarget(RobotKind::kHumanoid, i % 120 ? 1.5 : -1.5, i % 180 ? 0.4 : -0.2);
    world.Step();
    if (i % 8 == 0) world.TakeOdometry(RobotKind::kHumanoid);
  }
  EXPECT_EQ(g_news - news, 0);
  EXPECT_LE(g_bullet_allocs - bullet, 2400);  // that one temporary, nothing more
  EXPECT_GT(g_bullet_allocs, 0);              // the counter works: building the world allocated
}

TEST(WorldAllocations, StepOfAWorldOfFiveRobotsAllocatesNothingOnceWarm) {
  btAlignedAllocSetCustomAligned(BulletAlloc, BulletFree);
  WorldStart start;
  start.robots.push_back({RobotKind::kRoboSapien, {-2.0, -1.0, 0.0}, 1});
  start.robots.push_back({RobotKind::kHumanoid, {2.0, 1.0, kPi}, 1});
  start.robots.push_back({RobotKind::kRoboSapien, {0.0, 1.5, 0.0}, 0});
  World world(testing::DefaultSpec(), start, 3);
  // Every robot turns on the spot: no new contact pairs appear (Bullet grows its pair arrays
  // when they do, once; that is not a per-step cost).
  for (RobotId r = 0; r < world.robot_count(); ++r)
    world.SetWalk(r, {0.0, 0.0, r % 2 ? 0.6 : -0.6});
  world.PlaceBall({0.0, -1.0}, {0.5, 0.2});
  world.Advance(2.0);
  const long news = g_news, bullet = g_bullet_allocs;
  for (int i = 0; i < 2400; ++i) {
    if (i % 60 == 0) world.SetHeadTarget(3, i % 120 ? 1.5 : -1.5, 0.3);
    world.Step();
    if (i % 8 == 0) world.TakeOdometry(i % 5);
  }
  EXPECT_EQ(g_news - news, 0);
  EXPECT_LE(g_bullet_allocs - bullet, 2400);
}

}  // namespace
}  // namespace headstart::sim
