#include "core/random.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"

namespace headstart {
namespace {

TEST(RandomStream, SameSeedSameDrawsDifferentSeedDiverges) {
  RandomStream a(42), b(42), c(43);
  bool diverged = false;
  for (int i = 0; i < 100; ++i) {
    const double va = a.Normal(), vb = b.Normal(), vc = c.Normal();
    EXPECT_EQ(va, vb);
    diverged |= (va != vc);
  }
  EXPECT_TRUE(diverged);
}

TEST(RandomStream, DerivedSeedsDependOnEveryPart) {
  EXPECT_NE(DeriveSeed(1, "world"), DeriveSeed(1, "camera"));
  EXPECT_NE(DeriveSeed(1, "world", 0), DeriveSeed(1, "world", 1));
  EXPECT_NE(DeriveSeed(1, "world", 0, 0), DeriveSeed(1, "world", 0, 1));
  EXPECT_NE(DeriveSeed(1, "world"), DeriveSeed(2, "world"));
  EXPECT_EQ(DeriveSeed(7, "x", 3, 4), DeriveSeed(7, "x", 3, 4));
}

TEST(RandomStream, StateRoundTripContinuesTheSameSequence) {
  RandomStream a(9);
  for (int i = 0; i < 10; ++i) a.Uniform();
  RandomStream b;
  b.SetState(a.State());
  for (int i = 0; i < 10; ++i) EXPECT_EQ(a.Uniform(), b.Uniform());
}

TEST(RandomStream, MomentsOfNormalAndUniform) {
  RandomStream r(5);
  const int n = 200000;
  double sum = 0, sum_sq = 0, usum = 0;
  for (int i = 0; i < n; ++i) {
    const double v = r.Normal(1.0, 2.0);
    sum += v;
    sum_sq += v * v;
    usum += r.Uniform();
  }
  const double mean = sum / n;
  EXPECT_NEAR(mean, 1.0, 0.03);
  EXPECT_NEAR(std::sqrt(sum_sq / n - mean * mean), 2.0, 0.03);
  EXPECT_NEAR(usum / n, 0.5, 0.01);
}

TEST(RandomStream, IndexStaysInRangeAndCoversIt) {
  RandomStream r(3);
  int counts[5] = {};
  for (int i = 0; i < 5000; ++i) {
    const auto k = r.Index(5);
    ASSERT_LT(k, 5u);
    ++counts[k];
  }
  for (int c : counts) EXPECT_GT(c, 800);
}

TEST(RandomStream, BadStateTextIsRejected) {
  RandomStream r;
  EXPECT_THROW(r.SetState("not a state"), InputError);
}

}  // namespace
}  // namespace headstart
