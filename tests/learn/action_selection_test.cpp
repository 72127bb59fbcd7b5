#include "learn/action_selection.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/error.hpp"
#include "core/random.hpp"

namespace headstart::learn {
namespace {

VecX Values(std::initializer_list<double> list) {
  VecX v(static_cast<Eigen::Index>(list.size()));
  Eigen::Index i = 0;
  for (const double x : list) v[i++] = x;
  return v;
}

TEST(SelectGreedy, BreaksTiesByLowestIndexAndSkipsDisallowed) {
  EXPECT_EQ(SelectGreedy(Values({1, 4, 4, 2}), AllowAll(4)), 1);
  EXPECT_EQ(SelectGreedy(Values({1, 4, 4, 2}), ActionMask{true, false, true, true}), 2);
  EXPECT_EQ(SelectGreedy(Values({9, 1}), ActionMask{false, true}), 1);
  EXPECT_DOUBLE_EQ(MaxAllowed(Values({9, 1, 3}), ActionMask{false, true, true}), 3.0);
}

TEST(SelectGreedy, RejectsBadMasks) {
  EXPECT_THROW(SelectGreedy(Values({1, 2}), ActionMask{false, false}), InternalError);
  EXPECT_THROW(SelectGreedy(Values({1, 2}), ActionMask{true}), InternalError);
  EXPECT_THROW(AllowAll(0), InternalError);
}

TEST(SelectEpsilonGreedy, NeverPicksADisallowedActionAndExploresAtRateEpsilon) {
  const VecX values = Values({5, 1, 0, 9, 2});
  const ActionMask allowed{true, true, false, false, true};  // best allowed: 0
  RandomStream random(8);
  const int draws = 40000;
  std::vector<int> counts(5, 0);
  for (int n = 0; n < draws; ++n) {
    ++counts[static_cast<std::size_t>(SelectEpsilonGreedy(values, allowed, 0.3, random))];
  }
  EXPECT_EQ(counts[2], 0);
  EXPECT_EQ(counts[3], 0);
  // P(0) = 0.7 + 0.3 / 3 = 0.8; P(1) = P(4) = 0.1. Tolerance 5 sigma.
  const double sigma = std::sqrt(0.8 * 0.2 / draws);
  EXPECT_NEAR(counts[0] / static_cast<double>(draws), 0.8, 5 * sigma);
  EXPECT_NEAR(counts[1] / static_cast<double>(draws), 0.1, 5 * sigma);
  for (int n = 0; n < 2000; ++n) {
    const int a = SelectEpsilonGreedy(values, allowed, 1.0, random);
    EXPECT_TRUE(allowed[static_cast<std::size_t>(a)]);
  }
  EXPECT_THROW(SelectEpsilonGreedy(values, allowed, 1.5, random), InputError);
}

TEST(SelectSoftmax, FrequenciesMatchBoltzmannProbabilities) {
  const VecX values = Values({1.0, 2.0, 0.5, 3.0});
  const ActionMask allowed{true, true, true, false};
  const double temperature = 0.7;
  double sum = 0.0;
  VecX expected = VecX::Zero(4);
  for (int a = 0; a < 3; ++a) sum += expected[a] = std::exp(values[a] / temperature);
  expected /= sum;
  const VecX probabilities = SoftmaxProbabilities(values, allowed, temperature);
  EXPECT_LT((probabilities - expected).cwiseAbs().maxCoeff(), 1e-12);

  RandomStream random(21);
  const int draws = 100000;
  VecX frequency = VecX::Zero(4);
  for (int n = 0; n < draws; ++n)
    frequency[SelectSoftmax(values, allowed, temperature, random)] += 1;
  frequency /= draws;
  EXPECT_EQ(frequency[3], 0.0);
  for (int a = 0; a < 3; ++a) {
    const double sigma = std::sqrt(expected[a] * (1 - expected[a]) / draws);
    EXPECT_NEAR(frequency[a], expected[a], 5 * sigma) << "action " << a;
  }
}

TEST(SelectSoftmax, IsStableForLargeValuesAndRejectsBadTemperature) {
  const VecX probabilities = SoftmaxProbabilities(Values({1000.0, 1001.0}), AllowAll(2), 1.0);
  EXPECT_TRUE(probabilities.allFinite());
  EXPECT_NEAR(probabilities[1], 1.0 / (1.0 + std::exp(-1.0)), 1e-12);
  const VecX tiny = SoftmaxProbabilities(Values({0.0, 1.0}), AllowAll(2), 1e-6);
  EXPECT_EQ(tiny[1], 1.0);
  EXPECT_THROW(SoftmaxProbabilities(Values({0.0, 1.0}), AllowAll(2), 0.0), InputError);
}

TEST(SelectUniform, IsUniformOverAllowedAndRepeatsForTheSameSeed) {
  const ActionMask allowed{false, true, true, false, true};
  RandomStream random(4), twin(4);
  const int draws = 30000;
  std::vector<int> counts(5, 0);
  for (int n = 0; n < draws; ++n) {
    const int a = SelectUniform(allowed, random);
    EXPECT_EQ(a, SelectUniform(allowed, twin));
    ++counts[static_cast<std::size_t>(a)];
  }
  EXPECT_EQ(counts[0] + counts[3], 0);
  const double sigma = std::sqrt((1.0 / 3) * (2.0 / 3) / draws);
  for (const int a : {1, 2, 4})
    EXPECT_NEAR(counts[static_cast<std::size_t>(a)] / double(draws), 1.0 / 3, 5 * sigma);
}

TEST(SelectionRule, DispatchesOnKindWithScheduledParameter) {
  const VecX values = Values({0.0, 1.0});
  RandomStream random(1);
  SelectionRule rule;
  EXPECT_EQ(rule.Select(values, AllowAll(2), 0, random), 1);
  // Epsilon decays linearly from 1 to 0 over 10 steps: at step 10 the rule is greedy.
  rule.kind = SelectionRule::Kind::kEpsilonGreedy;
  rule.parameter = Schedule::Linear(1.0, 0.0, 10);
  for (int n = 0; n < 100; ++n) EXPECT_EQ(rule.Select(values, AllowAll(2), 10, random), 1);
  rule.kind = SelectionRule::Kind::kUniform;
  EXPECT_EQ(rule.Select(values, ActionMask{true, false}, 0, random), 0);
}

}  // namespace
}  // namespace headstart::learn
