#include "learn/linear_q.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "core/error.hpp"
#include "core/random.hpp"
#include "learn/fourier_basis.hpp"

namespace headstart::learn {
namespace {

using Reward = std::function<double(const VecX&)>;

// A stationary MDP on [0, 1]^m: every action leads to a uniform random next state, whatever the
// state. Then max_a Q(s', a) has the same mean M for every s, M = E[max_a r_a] + gamma M, so
// Q(s, a) = r_a(s) + gamma E[max_a r_a] / (1 - gamma): a bootstrapped value with a closed form.
struct StationaryMdp {
  std::vector<Reward> rewards;
  double gamma = 0.5;
  double mean_max_reward = 0.0;  // E[max_a r_a(s)], by quadrature in the test

  double TrueQ(const VecX& s, int a) const {
    return rewards[static_cast<std::size_t>(a)](s) + gamma * mean_max_reward / (1.0 - gamma);
  }
};

VecX RandomState(int dims, RandomStream& random) {
  VecX s(dims);
  for (int i = 0; i < dims; ++i) s[i] = random.Uniform();
  return s;
}

// Off-policy training with uniform behaviour and a step size decaying linearly to alpha / 20 (to
// average out the noise of the random bootstrap targets), then the RMS error of Q against the
// closed form over `probes` fresh random states and all actions.
double TrainAndMeasureRms(const StationaryMdp& mdp, const FourierBasis& basis, int samples,
                          double alpha, int probes) {
  const int actions = static_cast<int>(mdp.rewards.size());
  LinearQ q(actions, basis.size(), basis.step_scale());
  RandomStream random(2024);
  const ActionMask all = AllowAll(actions);
  VecX phi(basis.size()), next_phi(basis.size());
  VecX s = RandomState(basis.dims(), random);
  const Schedule step = Schedule::Linear(alpha, alpha / 20.0, samples);
  for (int n = 0; n < samples; ++n) {
    const int a = SelectUniform(all, random);
    const VecX next = RandomState(basis.dims(), random);
    basis.Evaluate(s, phi);
    basis.Evaluate(next, next_phi);
    q.Update(phi, a, mdp.rewards[static_cast<std::size_t>(a)](s), next_phi, all, false,
             step.Value(n), mdp.gamma);
    s = next;
  }
  double sum = 0.0;
  for (int n = 0; n < probes; ++n) {
    const VecX probe = RandomState(basis.dims(), random);
    basis.Evaluate(probe, phi);
    for (int a = 0; a < actions; ++a) {
      const double error = q.Value(phi, a) - mdp.TrueQ(probe, a);
      sum += error * error;
    }
  }
  return std::sqrt(sum / (probes * actions));
}

TEST(LinearQ, FourierQLearnsKnownOneDimensionalValueFunction) {
  StationaryMdp mdp;
  mdp.rewards = {[](const VecX& s) { return std::sin(kPi * s[0]); },
                 [](const VecX& s) { return s[0]; }};
  const int grid = 100000;
  for (int i = 0; i < grid; ++i) {
    const double x = (i + 0.5) / grid;
    mdp.mean_max_reward += std::max(std::sin(kPi * x), x) / grid;
  }
  // Order 8 cosines leave a truncation error of roughly 5e-3 RMS on these two rewards (their even
  // extensions have kinks, so coefficients fall as 1/j^2); the decayed step keeps SGD noise to the
  // same order (measured 0.012 in all). Q spans [0.76, 1.76]: 0.04 is a 4 % error, while a
  // missing bootstrap (offset gamma M / (1 - gamma) = 0.76) or a broken update misses it by far.
  const FourierBasis basis(1, 8, 1.0);
  const double rms = TrainAndMeasureRms(mdp, basis, 60000, 0.02, 2000);
  EXPECT_LT(rms, 0.04);
}

TEST(LinearQ, FourierQLearnsKnownTwoDimensionalValueFunction) {
  StationaryMdp mdp;
  mdp.gamma = 0.6;
  // Coupled in x and y, exactly representable by the full order-2 set.
  mdp.rewards = {[](const VecX& s) { return std::cos(kPi * (s[0] + s[1])); },
                 [](const VecX& s) { return 0.5 * std::cos(2.0 * kPi * s[0]) + 0.3; },
                 [](const VecX&) { return 0.1; }};
  const int grid = 600;
  for (int i = 0; i < grid; ++i) {
    for (int j = 0; j < grid; ++j) {
      VecX s(2);
      s << (i + 0.5) / grid, (j + 0.5) / grid;
      double best = mdp.rewards[0](s);
      for (const Reward& r : mdp.rewards) best = std::max(best, r(s));
      mdp.mean_max_reward += best / (grid * grid);
    }
  }
  // The targets lie in the span of the basis, so all that remains is SGD noise from the random
  // bootstrap targets, damped by the decayed step (measured 0.007). Q spans [-0.41, 1.59];
  // 0.025 is ~1 % of it, far below the error of a basis or an update that cannot couple x and y.
  const FourierBasis basis(2, 2, 1.0, FourierSet::kFull);
  const double rms = TrainAndMeasureRms(mdp, basis, 80000, 0.01, 2000);
  EXPECT_LT(rms, 0.025);
}

TEST(LinearQ, TerminalTransitionsIgnoreTheNextStateAndMasksLimitTheMax) {
  LinearQ q(2, 2);
  MatX weights(2, 2);
  weights << 1.0, 0.0,  // Q(., 0) = phi_0
      0.0, 10.0;        // Q(., 1) = 10 phi_1
  q.SetWeights(weights);
  const VecX phi = Vec2(1.0, 0.0);
  const VecX next = Vec2(0.0, 1.0);
  // Terminal: target = reward = 3, Q(phi, 0) = 1, error 2.
  EXPECT_DOUBLE_EQ(q.Update(phi, 0, 3.0, next, AllowAll(2), true, 0.5, 0.9), 2.0);
  EXPECT_DOUBLE_EQ(q.Value(phi, 0), 2.0);
  // Not terminal, action 1 disallowed next: max = Q(next, 0) = 0, so target = 1.
  EXPECT_DOUBLE_EQ(q.Update(phi, 0, 1.0, next, ActionMask{true, false}, false, 1.0, 0.9), -1.0);
  EXPECT_DOUBLE_EQ(q.Value(phi, 0), 1.0);
  // With action 1 allowed the bootstrap sees 10.
  EXPECT_DOUBLE_EQ(q.MaxValue(next, AllowAll(2)), 10.0);
  EXPECT_DOUBLE_EQ(q.Update(phi, 0, 0.0, next, AllowAll(2), false, 1.0, 0.5), 4.0);
}

TEST(LinearQ, StepScaleScalesEachFeature) {
  VecX scale(2);
  scale << 1.0, 0.25;
  LinearQ q(1, 2, scale);
  q.Update(Vec2(1.0, 1.0), 0, 1.0, Vec2(0.0, 0.0), AllowAll(1), true, 1.0, 0.0);
  EXPECT_DOUBLE_EQ(q.weights()(0, 0), 1.0);
  EXPECT_DOUBLE_EQ(q.weights()(0, 1), 0.25);
}

TEST(LinearQ, WeightsRoundTripAndShapesAreChecked) {
  LinearQ q(3, 4);
  MatX weights(3, 4);
  weights << 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12;
  q.SetWeights(weights);
  const LinearQ restored(q.weights());
  EXPECT_EQ(restored.weights(), weights);
  VecX values;
  restored.Values(VecX::Ones(4), values);
  EXPECT_EQ(values, Vec3(10, 26, 42));
  EXPECT_THROW(q.SetWeights(MatX::Zero(4, 3)), InternalError);
  EXPECT_THROW(q.Value(VecX::Ones(3), 0), InternalError);
  EXPECT_THROW(q.Value(VecX::Ones(4), 3), InternalError);
  EXPECT_THROW(LinearQ(0, 4), InternalError);
  EXPECT_THROW(LinearQ(2, 4, VecX::Ones(3)), InternalError);
  EXPECT_THROW(q.MaxValue(VecX::Ones(4), ActionMask{false, false, false}), InternalError);
}

TEST(LinearApproximator, ConvergesToATargetAndReportsTheError) {
  LinearApproximator approximator(3);
  const VecX phi = Vec3(1.0, 0.5, -0.5);
  EXPECT_DOUBLE_EQ(approximator.Update(phi, 2.0, 0.1), 2.0);
  for (int n = 0; n < 200; ++n) approximator.Update(phi, 2.0, 0.3);
  EXPECT_NEAR(approximator.Value(phi), 2.0, 1e-9);
  const LinearApproximator restored(approximator.weights());
  EXPECT_EQ(restored.Value(phi), approximator.Value(phi));
  EXPECT_THROW(approximator.SetWeights(VecX::Zero(2)), InternalError);
}

}  // namespace
}  // namespace headstart::learn
