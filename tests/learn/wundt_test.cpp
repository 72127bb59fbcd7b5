#include "learn/wundt.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.hpp"

namespace headstart::learn {
namespace {

TEST(Wundt, PaperParametersSpanMinusOneToOneHalf) {
  const WundtParams paper;
  double low = 1e9, high = -1e9, at_high = -1.0;
  for (int i = 0; i <= 100000; ++i) {
    const double n = i * 0.01;
    const double m = Wundt(paper, n);
    low = std::min(low, m);
    if (m > high) {
      high = m;
      at_high = n;
    }
  }
  // Closed-form values: M(0) = -1 + 1.5 / (1 + e^5) - 0.5 / (1 + e^20), the maximum near N = 130.
  EXPECT_NEAR(low, -0.98996072, 1e-7);
  EXPECT_NEAR(high, 0.49904264, 1e-7);
  EXPECT_NEAR(at_high, 130.5, 0.5);
  EXPECT_GE(low, -1.0);
  EXPECT_LE(high, 0.5);
  EXPECT_NEAR(Wundt(paper, 1000.0), 0.0, 1e-9);  // too novel: m0 + m1 - m2
  EXPECT_NEAR(Wundt(paper, 50.0), -1.0 + 0.75 - 0.5 / (1.0 + std::exp(15.0)), 1e-12);
}

TEST(Wundt, IsFiniteForExtremeNovelty) {
  const WundtParams paper;
  EXPECT_NEAR(Wundt(paper, 1e300), 0.0, 1e-12);
  EXPECT_NEAR(Wundt(paper, -1e300), -1.0, 1e-12);
}

TEST(Quantile, InterpolatesBetweenOrderStatistics) {
  EXPECT_DOUBLE_EQ(Quantile({3.0, 1.0, 2.0, 4.0}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(Quantile({3.0, 1.0, 2.0, 4.0}, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(Quantile({3.0, 1.0, 2.0, 4.0}, 1.0), 4.0);
  EXPECT_THROW(Quantile({}, 0.5), InternalError);
  EXPECT_THROW(Quantile({1.0}, 1.5), InternalError);
}

TEST(CalibrateWundt, PlacesN1AndN2AtTheRequestedQuantiles) {
  std::vector<double> sample;
  for (int i = 0; i <= 100; ++i) sample.push_back(100.0 - i);  // 0..100, unsorted
  const WundtParams params = CalibrateWundt(sample);
  EXPECT_DOUBLE_EQ(params.n1, 25.0);
  EXPECT_DOUBLE_EQ(params.n2, 90.0);
  EXPECT_DOUBLE_EQ(params.rho2, 15.0 / 65.0);
  EXPECT_DOUBLE_EQ(params.rho1, 15.0 / 65.0);  // 5 / 25 = 0.2 is below 0.23
  EXPECT_EQ(params.m0, -1.0);
  EXPECT_EQ(params.m1, 1.5);
  EXPECT_EQ(params.m2, 0.5);

  WundtCalibration other;
  other.low_quantile = 0.1;
  other.high_quantile = 0.5;
  const WundtParams shifted = CalibrateWundt(sample, other);
  EXPECT_DOUBLE_EQ(shifted.n1, 10.0);
  EXPECT_DOUBLE_EQ(shifted.n2, 50.0);
  EXPECT_DOUBLE_EQ(shifted.rho1, 0.5);  // floor 5 / N1 wins over 15 / 40
}

TEST(CalibrateWundt, ReproducesThePaperAndIsScaleFree) {
  // 1001 novelties whose quartile and 90th percentile are the paper's N1 = 50 and N2 = 200
  // (indices 250 and 900 are exact quantile positions).
  std::vector<double> sample;
  for (int i = 0; i <= 1000; ++i) {
    const double q = i / 1000.0;
    sample.push_back(q <= 0.25 ? 200.0 * q : 50.0 + (q - 0.25) * 150.0 / 0.65);
  }
  const WundtParams fitted = CalibrateWundt(sample);
  EXPECT_NEAR(fitted.n1, 50.0, 1e-9);
  EXPECT_NEAR(fitted.n2, 200.0, 1e-9);
  EXPECT_NEAR(fitted.rho1, 0.1, 1e-12);
  EXPECT_NEAR(fitted.rho2, 0.1, 1e-12);

  // Scaling the novelties leaves the motivation of a scaled novelty unchanged.
  std::vector<double> scaled = sample;
  for (double& value : scaled) value *= 0.01;
  const WundtParams small = CalibrateWundt(scaled);
  for (const double n : {0.0, 30.0, 75.0, 130.0, 250.0, 600.0}) {
    EXPECT_NEAR(Wundt(small, 0.01 * n), Wundt(fitted, n), 1e-9) << n;
  }
  // Not flat and not a step at the sample's scale: across 10 % of the N1..N2 gap around N1 the
  // curve rises by a third of m1 (a step would rise by all of m1 = 1.5, a flat curve by ~0).
  const double gap = fitted.n2 - fitted.n1;
  const double rise = Wundt(fitted, fitted.n1 + 0.05 * gap) - Wundt(fitted, fitted.n1 - 0.05 * gap);
  EXPECT_GT(rise, 0.3);
  EXPECT_LT(rise, 0.75);
  EXPECT_LT(Wundt(fitted, 0.0), -0.98);
  EXPECT_GT(Wundt(fitted, 130.0), 0.45);
}

TEST(CalibrateWundt, RejectsUnusableSamples) {
  EXPECT_THROW(CalibrateWundt({1.0}), InternalError);
  EXPECT_THROW(CalibrateWundt(std::vector<double>(50, 3.0)), InputError);
  EXPECT_THROW(CalibrateWundt({1.0, -2.0, 3.0}), InternalError);
  EXPECT_THROW(CalibrateWundt({1.0, std::nan(""), 3.0}), InternalError);
  WundtCalibration reversed;
  reversed.low_quantile = 0.9;
  reversed.high_quantile = 0.2;
  EXPECT_THROW(CalibrateWundt({1.0, 2.0, 3.0}, reversed), InputError);
}

}  // namespace
}  // namespace headstart::learn
