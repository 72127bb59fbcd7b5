// Costs of the learning steps of one head-task decision at the paper's size: m = 10 state entries,
// Fourier order k = 30 (301 features), 5 actions.

#include <benchmark/benchmark.h>

#include <vector>

#include "core/random.hpp"
#include "learn/action_selection.hpp"
#include "learn/fourier_basis.hpp"
#include "learn/linear_q.hpp"
#include "learn/novelty.hpp"

namespace headstart::learn {
namespace {

constexpr int kDims = 10;
constexpr int kOrder = 30;
constexpr int kActions = 5;
constexpr double kTau = 10.0;

// Inputs drawn once so the loops time only the learning code.
std::vector<VecX> RandomStates(int count) {
  RandomStream random(99);
  std::vector<VecX> states;
  for (int n = 0; n < count; ++n) {
    VecX s(kDims);
    for (int i = 0; i < kDims; ++i) s[i] = random.Uniform(0.0, kTau);
    states.push_back(s);
  }
  return states;
}

std::vector<VecX> RandomFeatures(const FourierBasis& basis, int count) {
  std::vector<VecX> features;
  for (const VecX& s : RandomStates(count)) features.push_back(basis.Evaluate(s));
  return features;
}

void BM_FourierDecoupledRecurrence(benchmark::State& state) {
  const FourierBasis basis(kDims, kOrder, kTau);
  const std::vector<VecX> inputs = RandomStates(256);
  VecX out(basis.size());
  std::size_t i = 0;
  for (auto _ : state) {
    basis.Evaluate(inputs[i++ & 255], out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_FourierDecoupledRecurrence);

void BM_FourierDecoupledNaiveCos(benchmark::State& state) {
  const FourierBasis basis(kDims, kOrder, kTau);
  const std::vector<VecX> inputs = RandomStates(256);
  VecX out(basis.size());
  std::size_t i = 0;
  for (auto _ : state) {
    basis.EvaluateDirect(inputs[i++ & 255], out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_FourierDecoupledNaiveCos);

void BM_LinearQValuesAllActions(benchmark::State& state) {
  const FourierBasis basis(kDims, kOrder, kTau);
  const std::vector<VecX> features = RandomFeatures(basis, 256);
  RandomStream random(1);
  MatX weights(kActions, basis.size());
  for (Eigen::Index i = 0; i < weights.size(); ++i) weights.data()[i] = random.Normal();
  const LinearQ q(weights, basis.step_scale());
  VecX values(kActions);
  std::size_t i = 0;
  for (auto _ : state) {
    q.Values(features[i++ & 255], values);
    benchmark::DoNotOptimize(values.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_LinearQValuesAllActions);

void BM_LinearQUpdate(benchmark::State& state) {
  const FourierBasis basis(kDims, kOrder, kTau);
  const std::vector<VecX> features = RandomFeatures(basis, 256);
  LinearQ q(kActions, basis.size(), basis.step_scale());
  const ActionMask allowed = AllowAll(kActions);
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t n = i++;
    benchmark::DoNotOptimize(q.Update(features[n & 255], static_cast<int>(n % kActions), 0.5,
                                      features[(n + 1) & 255], allowed, false, 1e-3, 0.9));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_LinearQUpdate);

void BM_NoveltyStep(benchmark::State& state) {
  const FourierBasis basis(kDims, kOrder, kTau);
  const std::vector<VecX> features = RandomFeatures(basis, 256);
  const std::vector<VecX> next_states = RandomStates(256);
  NoveltyModel model(kActions, kDims, basis.size(), 1e-3, basis.step_scale());
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t n = i++;
    benchmark::DoNotOptimize(
        model.Step(features[n & 255], static_cast<int>(n % kActions), next_states[(n + 7) & 255]));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_NoveltyStep);

}  // namespace
}  // namespace headstart::learn

BENCHMARK_MAIN();
