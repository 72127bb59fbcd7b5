// Cost of one filter step: pose filter and ball filter predict + update, grid localiser motion and
// sighting updates. Sightings and odometry are drawn up front so that only the filters are timed.

#include <benchmark/benchmark.h>

#include <vector>

#include "core/random.hpp"
#include "perception/ball_filter.hpp"
#include "perception/grid_localiser.hpp"
#include "perception/pose_filter.hpp"

namespace headstart::perception {
namespace {

constexpr int kTable = 1024;

Detection Sighting(ObjectId object, const Pose2& robot, const Vec2& point, RandomStream& random,
                   bool side_known) {
  const RangeBearing rb = ToRangeBearing(robot, point);
  Detection d;
  d.object = object;
  d.range_sigma_m = 0.05 + 0.05 * rb.range;
  d.bearing_sigma_rad = 0.03;
  d.range_m = rb.range + random.Normal(0.0, d.range_sigma_m);
  d.bearing_rad = WrapAngle(rb.bearing + random.Normal(0.0, d.bearing_sigma_rad));
  d.side_known = side_known;
  return d;
}

std::vector<Detection> PostSightings(const FieldSpec& field, const Pose2& robot, bool side_known) {
  RandomStream random(DeriveSeed(1, "bench_posts"));
  std::vector<Detection> table;
  for (int i = 0; i < kTable; ++i) {
    const int post = i % kPostCount;
    table.push_back(
        Sighting(static_cast<ObjectId>(post), robot, field.PostPosition(post), random, side_known));
  }
  return table;
}

void PoseFilterPredictUpdate(benchmark::State& state, bool side_known) {
  const FieldSpec field;
  const Pose2 robot{0.5, -0.4, 0.3};
  const std::vector<Detection> sightings = PostSightings(field, robot, side_known);
  PoseFilter filter(field, {}, robot);
  std::size_t i = 0;
  for (auto _ : state) {
    filter.Predict({0.0, 0.0, 0.0}, 0.02);  // the robot stands: the table's sightings stay valid
    benchmark::DoNotOptimize(filter.Update(sightings[i++ % kTable]));
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["accepted"] = filter.counters().ukf.accepted;
}

void BM_PoseFilterPredictUpdate(benchmark::State& state) { PoseFilterPredictUpdate(state, true); }
void BM_PoseFilterPredictUpdateSideUnknown(benchmark::State& state) {
  PoseFilterPredictUpdate(state, false);
}

void BM_BallFilterPredictUpdate(benchmark::State& state) {
  const Pose2 robot{-1.0, 0.0, 0.0};
  const PoseEstimate pose{robot, Eigen::Vector3d(0.01, 0.01, 0.003).asDiagonal()};
  RandomStream random(DeriveSeed(1, "bench_ball"));
  std::vector<Detection> sightings;
  for (int i = 0; i < kTable; ++i) {
    sightings.push_back(Sighting(ObjectId::kBall, robot, Vec2(0.5, 0.3), random, true));
  }
  BallFilter filter;
  filter.Update(sightings[0], pose);
  std::size_t i = 0;
  for (auto _ : state) {
    filter.Predict(0.02);
    benchmark::DoNotOptimize(filter.Update(sightings[i++ % kTable], pose));
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_GridLocaliserSightingUpdate(benchmark::State& state) {
  const FieldSpec field;
  const Pose2 robot{0.5, -0.4, 0.3};
  const std::vector<Detection> sightings = PostSightings(field, robot, state.range(0) != 0);
  GridLocaliser grid(field);
  std::size_t i = 0;
  for (auto _ : state) {
    // Keep the belief from collapsing onto one cell, which would make later updates cheaper.
    if (i % 16 == 0) {
      state.PauseTiming();
      grid.ResetUniform();
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(grid.Update(sightings[i++ % kTable]));
  }
  state.SetItemsProcessed(state.iterations());
}

// A localised belief (as while dribbling, or after a lost robot's first scans): the sightings
// agree with it, so it stays on a few cells and the updates visit only those.
void BM_GridLocaliserSightingUpdateLocalised(benchmark::State& state) {
  const FieldSpec field;
  const Pose2 robot{0.5, -0.4, 0.3};
  const std::vector<Detection> sightings = PostSightings(field, robot, state.range(0) != 0);
  GridLocaliser grid(field);
  grid.Reset(robot, 0.2, 0.2);
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(grid.Update(sightings[i++ % kTable]));
  state.SetItemsProcessed(state.iterations());
}

void BM_GridLocaliserMotionUpdate(benchmark::State& state) {
  const FieldSpec field;
  GridLocaliser grid(field);
  // Each reading exceeds half a cell, so every Predict shifts and blurs the whole grid.
  const Odometry step{0.12, 0.02, 0.05};
  for (auto _ : state) grid.Predict(step);
  state.SetItemsProcessed(state.iterations());
  state.counters["motion_updates"] = grid.counters().motion_updates;
}

// A localised belief walking, as while dribbling: small odometry readings (a motion update every
// few) and a sighting every third step; back at the start, not timed, every 200 steps.
void BM_GridLocaliserWalkLocalised(benchmark::State& state) {
  const FieldSpec field;
  RandomStream random(DeriveSeed(1, "bench_walk"));
  GridLocaliser grid(field);
  std::int64_t i = 0;
  for (auto _ : state) {
    if (i % 200 == 0) {
      state.PauseTiming();
      grid.Reset(Pose2{3.0, 1.8, 0.4}, 0.2, 0.2);  // walking into a corner: the walls hold mass
      state.ResumeTiming();
    }
    grid.Predict({0.03, 0.004 * static_cast<double>(i % 3), 0.02 * static_cast<double>(i % 7 - 3)});
    if (i % 3 == 0) {
      const int post = static_cast<int>(i % kPostCount);
      const Pose2 at = grid.Estimate().mean;
      benchmark::DoNotOptimize(grid.Update(
          Sighting(static_cast<ObjectId>(post), at, field.PostPosition(post), random, true)));
    }
    ++i;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["motion_updates"] = grid.counters().motion_updates;
}

// Estimate of a belief that changed since the last one (a sighting in between is not timed);
// asked again without a change, Estimate returns the stored moments.
void BM_GridLocaliserEstimate(benchmark::State& state) {
  const FieldSpec field;
  const Pose2 robot{0.5, -0.4, 0.3};
  const std::vector<Detection> sightings = PostSightings(field, robot, true);
  GridLocaliser grid(field);
  std::size_t i = 0;
  for (auto _ : state) {
    state.PauseTiming();
    if (i % 16 == 0) grid.ResetUniform();
    grid.Update(sightings[i++ % kTable]);
    state.ResumeTiming();
    benchmark::DoNotOptimize(grid.Estimate());
  }
  state.SetItemsProcessed(state.iterations());
}

BENCHMARK(BM_PoseFilterPredictUpdate);
BENCHMARK(BM_PoseFilterPredictUpdateSideUnknown);
BENCHMARK(BM_BallFilterPredictUpdate);
BENCHMARK(BM_GridLocaliserSightingUpdate)->Arg(1)->Arg(0)->ArgName("side_known");
BENCHMARK(BM_GridLocaliserSightingUpdateLocalised)->Arg(1)->Arg(0)->ArgName("side_known");
BENCHMARK(BM_GridLocaliserMotionUpdate);
BENCHMARK(BM_GridLocaliserWalkLocalised);
BENCHMARK(BM_GridLocaliserEstimate);

}  // namespace
}  // namespace headstart::perception

BENCHMARK_MAIN();
