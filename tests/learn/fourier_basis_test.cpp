#include "learn/fourier_basis.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"
#include "core/random.hpp"

namespace headstart::learn {
namespace {

TEST(FourierBasis, DecoupledHasOneSharedConstantAndMkPlusOneFeatures) {
  const FourierBasis basis(3, 5, 10.0);
  EXPECT_EQ(basis.size(), 3 * 5 + 1);
  EXPECT_EQ(basis.coefficients().rows(), 16);
  EXPECT_EQ(basis.coefficients().cols(), 3);
  EXPECT_EQ(basis.coefficients().row(0).squaredNorm(), 0.0);
  // Row 1 + i k + (j - 1) is j e_i.
  EXPECT_EQ(basis.coefficients()(1 + 2 * 5 + 3, 2), 4.0);
  EXPECT_EQ(basis.coefficients().row(1 + 2 * 5 + 3).sum(), 4.0);
  for (int row = 1; row < basis.size(); ++row) {
    EXPECT_EQ((basis.coefficients().row(row).array() != 0.0).count(), 1) << row;
  }
}

TEST(FourierBasis, FullSetHasKPlusOneToTheMFeaturesInMixedRadixOrder) {
  const FourierBasis basis(2, 3, 1.0, FourierSet::kFull);
  EXPECT_EQ(basis.size(), 16);
  // Row 6 = 1 * 4 + 2: c = (1, 2), first dimension most significant.
  EXPECT_EQ(basis.coefficients()(6, 0), 1.0);
  EXPECT_EQ(basis.coefficients()(6, 1), 2.0);
  EXPECT_EQ(FourierBasis(3, 2, 1.0, FourierSet::kFull).size(), 27);
}

TEST(FourierBasis, RefusesBadParametersAndOversizedFullSets) {
  EXPECT_THROW(FourierBasis(0, 3, 1.0), InternalError);
  EXPECT_THROW(FourierBasis(2, 0, 1.0), InputError);
  EXPECT_THROW(FourierBasis(2, 3, 0.0), InputError);
  EXPECT_THROW(FourierBasis(2, 3, std::nan("")), InputError);
  EXPECT_THROW(FourierBasis(10, 30, 10.0, FourierSet::kFull), InputError);
  EXPECT_NO_THROW(FourierBasis(10, 30, 10.0, FourierSet::kDecoupled));
}

TEST(FourierBasis, FeaturesAtHandComputedPoint) {
  // m = 2, k = 2, tau = 1, x = (0.25, 0.5): [1, cos(pi/4), cos(pi/2), cos(pi/2), cos(pi)].
  const FourierBasis basis(2, 2, 1.0);
  const VecX phi = basis.Evaluate(Vec2(0.25, 0.5));
  ASSERT_EQ(phi.size(), 5);
  EXPECT_NEAR(phi[0], 1.0, 1e-15);
  EXPECT_NEAR(phi[1], std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(phi[2], 0.0, 1e-15);
  EXPECT_NEAR(phi[3], 0.0, 1e-15);
  EXPECT_NEAR(phi[4], -1.0, 1e-15);

  // Full set, same point: row for c = (1, 1) is cos(pi (0.25 + 0.5)) = -sqrt(1/2).
  const FourierBasis full(2, 2, 1.0, FourierSet::kFull);
  EXPECT_NEAR(full.Evaluate(Vec2(0.25, 0.5))[1 * 3 + 1], -std::sqrt(0.5), 1e-15);
}

TEST(FourierBasis, RecurrenceMatchesDirectCosineAtPaperSize) {
  const FourierBasis basis(10, 30, 10.0);
  RandomStream random(11);
  VecX fast(basis.size()), direct(basis.size());
  for (int trial = 0; trial < 200; ++trial) {
    VecX x(10);
    for (int i = 0; i < 10; ++i) x[i] = random.Uniform(0.0, 10.0);
    if (trial == 0) x.setZero();
    if (trial == 1) x.setConstant(10.0);
    basis.Evaluate(x, fast);
    basis.EvaluateDirect(x, direct);
    EXPECT_LT((fast - direct).cwiseAbs().maxCoeff(), 1e-12) << "trial " << trial;
  }
}

TEST(FourierBasis, RecurrenceMatchesDirectCosineForOddAndLargeDimensionCounts) {
  RandomStream random(12);
  for (const int dims : {1, 3, 7, 21}) {
    const FourierBasis basis(dims, 9, 3.0);
    VecX x(dims);
    for (int i = 0; i < dims; ++i) x[i] = random.Uniform(-1.0, 4.0);
    VecX fast(basis.size()), direct(basis.size());
    basis.Evaluate(x, fast);
    basis.EvaluateDirect(x, direct);
    EXPECT_LT((fast - direct).cwiseAbs().maxCoeff(), 1e-12) << dims << " dimensions";
  }
}

TEST(FourierBasis, InputsOutsideTheRangeAreClamped) {
  const FourierBasis basis(2, 4, 2.0);
  EXPECT_EQ(basis.Evaluate(Vec2(-3.0, 5.0)), basis.Evaluate(Vec2(0.0, 2.0)));
  const FourierBasis full(2, 2, 2.0, FourierSet::kFull);
  EXPECT_EQ(full.Evaluate(Vec2(-3.0, 5.0)), full.Evaluate(Vec2(0.0, 2.0)));
}

TEST(FourierBasis, StepScaleIsInverseCoefficientNorm) {
  const FourierBasis basis(2, 3, 1.0);
  EXPECT_EQ(basis.step_scale()[0], 1.0);
  EXPECT_DOUBLE_EQ(basis.step_scale()[3], 1.0 / 3.0);  // c = 3 e_0
  const FourierBasis full(2, 3, 1.0, FourierSet::kFull);
  EXPECT_DOUBLE_EQ(full.step_scale()[1 * 4 + 1], 1.0 / std::sqrt(2.0));  // c = (1, 1)
}

TEST(FourierBasis, GradientMatchesClosedFormAndFiniteDifferences) {
  // m = 1, k = 2, tau = 1, w = (0, 1, 1): F = cos(pi x) + cos(2 pi x),
  // dF/dx = -pi sin(pi x) - 2 pi sin(2 pi x); at x = 0.25: -pi sqrt(1/2) - 2 pi.
  const FourierBasis line(1, 2, 1.0);
  VecX w(3);
  w << 0.0, 1.0, 1.0;
  EXPECT_NEAR(line.Gradient(VecX::Constant(1, 0.25), w)[0], -kPi * std::sqrt(0.5) - 2.0 * kPi,
              1e-12);

  RandomStream random(3);
  for (const FourierSet set : {FourierSet::kDecoupled, FourierSet::kFull}) {
    const FourierBasis basis(3, 4, 2.0, set);
    VecX weights(basis.size());
    for (int c = 0; c < basis.size(); ++c) weights[c] = random.Normal();
    VecX x(3);
    for (int i = 0; i < 3; ++i) x[i] = random.Uniform(0.2, 1.8);
    const VecX gradient = basis.Gradient(x, weights);
    const double h = 1e-6;
    for (int i = 0; i < 3; ++i) {
      VecX plus = x, minus = x;
      plus[i] += h;
      minus[i] -= h;
      const double numeric =
          (weights.dot(basis.Evaluate(plus)) - weights.dot(basis.Evaluate(minus))) / (2.0 * h);
      EXPECT_NEAR(gradient[i], numeric, 1e-6) << "dimension " << i;
    }
  }
}

TEST(FourierBasis, SizeMismatchThrows) {
  const FourierBasis basis(2, 3, 1.0);
  VecX out(basis.size() + 1);
  EXPECT_THROW(basis.Evaluate(Vec2(0.1, 0.2), out), InternalError);
  EXPECT_THROW(basis.Evaluate(Vec3(0.1, 0.2, 0.3)), InternalError);
  EXPECT_THROW(basis.Gradient(Vec2(0.1, 0.2), VecX::Zero(3)), InternalError);
}

}  // namespace
}  // namespace headstart::learn
