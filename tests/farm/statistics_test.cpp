#include "farm/statistics.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace headstart::farm {
namespace {

TEST(Statistics, MeanAndStudentTHalfWidth) {
  // n = 4, sd = 1.2910, t(0.975, 3) = 3.1824: half width = 3.1824 * 1.2910 / 2.
  const MeanCi stat = MeanWithCi({1.0, 2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(stat.mean, 2.5);
  EXPECT_NEAR(stat.half_width, 3.182446 * std::sqrt(5.0 / 3.0) / 2.0, 1e-5);
  EXPECT_EQ(stat.count, 4);
}

TEST(Statistics, NanValuesAreIgnoredAndOneValueHasNoInterval) {
  const MeanCi stat = MeanWithCi({std::nan(""), 3.0});
  EXPECT_DOUBLE_EQ(stat.mean, 3.0);
  EXPECT_TRUE(std::isnan(stat.half_width));
  EXPECT_TRUE(std::isnan(MeanWithCi({}).mean));
}

TEST(Statistics, WilsonShareStaysInsideZeroOne) {
  // 0 of 5 and 5 of 5: a Student-t interval would be 0 +- 0; Wilson gives [0, 0.43] and [0.57, 1].
  const Interval none = WilsonShare({0, 0, 0, 0, 0});
  EXPECT_EQ(none.value, 0.0);
  EXPECT_EQ(none.lo, 0.0);
  EXPECT_NEAR(none.hi, 0.4345, 1e-4);
  const Interval all = WilsonShare({1, 1, 1, 1, 1});
  EXPECT_NEAR(all.lo, 0.5655, 1e-4);
  EXPECT_EQ(all.hi, 1.0);
  // 3 of 10: the textbook value [0.108, 0.603].
  const Interval some = WilsonShare({1, 1, 1, 0, 0, 0, 0, 0, 0, 0});
  EXPECT_NEAR(some.lo, 0.1078, 1e-4);
  EXPECT_NEAR(some.hi, 0.6032, 1e-4);
}

TEST(Statistics, InterquartileMeanTrimsAQuarterAtEachEnd) {
  // n = 8: trims 2 at each end, like scipy.stats.trim_mean(x, 0.25).
  EXPECT_DOUBLE_EQ(InterquartileMean({100, 1, 2, 3, 4, 5, 6, -100}), 3.5);
  EXPECT_DOUBLE_EQ(InterquartileMean({1, 2, 3}), 2.0);  // n < 4: nothing trimmed
  EXPECT_DOUBLE_EQ(InterquartileMean({std::nan(""), 1, 3}), 2.0);
}

TEST(Statistics, BootstrapIsRepeatableAndBracketsTheEstimate) {
  const std::vector<double> rates = {0.2, 0.4, 0.5, 0.55, 0.6, 0.9};
  const Interval a = Bootstrap(rates, SeedStatistic::kMean, 42);
  const Interval b = Bootstrap(rates, SeedStatistic::kMean, 42);
  EXPECT_EQ(a.lo, b.lo);
  EXPECT_EQ(a.hi, b.hi);
  EXPECT_LT(a.lo, a.value);
  EXPECT_GT(a.hi, a.value);
  EXPECT_GE(a.lo, 0.2);  // a percentile interval never leaves the range of the data
  EXPECT_LE(a.hi, 0.9);
  const Interval iqm = Bootstrap(rates, SeedStatistic::kInterquartileMean, 42);
  EXPECT_DOUBLE_EQ(iqm.value, InterquartileMean(rates));
  EXPECT_TRUE(std::isnan(Bootstrap({0.5}, SeedStatistic::kMean, 1).lo));
}

TEST(Statistics, SeedFigureColumnsNameTheirIntervals) {
  SeedFigureColumns share("surpassed", FigureKind::kShare);
  share.AddRow({1, 0, 1}, "g");
  io::Table table;
  share.AppendTo(table);
  for (const char* name : {"surpassed_mean", "surpassed_mean_lo", "surpassed_mean_hi",
                           "surpassed_iqm", "surpassed_iqm_lo", "surpassed_iqm_hi"}) {
    EXPECT_NE(table.Find(name), nullptr) << name;
  }
  SeedFigureColumns measure("episodes", FigureKind::kMeasure, false);
  measure.AddRow({10, 20}, "g");
  io::Table other;
  measure.AppendTo(other);
  ASSERT_EQ(other.columns.size(), 2u);
  EXPECT_EQ(other.columns[1].name, "episodes_ci95");
}

}  // namespace
}  // namespace headstart::farm
