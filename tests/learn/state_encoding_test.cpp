#include "learn/state_encoding.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "core/error.hpp"

namespace headstart::learn {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(SquashEncoder, SigmoidAndGrowthFollowTheirFormulas) {
  const SquashEncoder sigmoid{SquashEncoder::Kind::kSigmoid, 10.0, 2.0, 1.5};
  EXPECT_DOUBLE_EQ(sigmoid.Apply(1.5), 5.0);
  EXPECT_DOUBLE_EQ(sigmoid.Apply(2.0), 10.0 / (1.0 + std::exp(-1.0)));
  EXPECT_EQ(sigmoid.Apply(-1e6), 0.0);
  EXPECT_EQ(sigmoid.Apply(1e6), 10.0);

  const SquashEncoder growth{SquashEncoder::Kind::kGrowth, 10.0, 0.5, 0.0};
  EXPECT_EQ(growth.Apply(0.0), 0.0);
  EXPECT_EQ(growth.Apply(-3.0), 0.0);
  EXPECT_DOUBLE_EQ(growth.Apply(2.0), 10.0 * (1.0 - std::exp(-1.0)));
  EXPECT_LE(growth.Apply(1e9), 10.0);

  EXPECT_THROW(growth.Apply(kNaN), InternalError);
  EXPECT_THROW((SquashEncoder{SquashEncoder::Kind::kGrowth, 0.0, 1.0, 0.0}.Apply(1.0)), InputError);
  EXPECT_THROW((SquashEncoder{SquashEncoder::Kind::kSigmoid, 1.0, -1.0, 0.0}.Apply(1.0)),
               InputError);
}

TEST(ContinuousEncoding, AppliesOneEncoderPerDimension) {
  const ContinuousEncoding encoding{{{SquashEncoder::Kind::kSigmoid, 10.0, 1.0, 0.0},
                                     {SquashEncoder::Kind::kGrowth, 10.0, 1.0, 0.0}}};
  const VecX out = encoding.Apply(std::vector<double>{0.0, 0.0});
  EXPECT_EQ(out, Vec2(5.0, 0.0));
  EXPECT_THROW(encoding.Apply(std::vector<double>{1.0}), InternalError);
}

TEST(BinEncoder, BinsByAscendingEdgesAndClampsOutside) {
  const BinEncoder bins{{0.0, 0.5, 1.0, 2.0}, false};
  EXPECT_EQ(bins.Bins(), 3);
  EXPECT_EQ(bins.Bin(0.0), 0);
  EXPECT_EQ(bins.Bin(0.49), 0);
  EXPECT_EQ(bins.Bin(0.5), 1);
  EXPECT_EQ(bins.Bin(1.999), 2);
  EXPECT_EQ(bins.Bin(2.0), 2);
  EXPECT_EQ(bins.Bin(-5.0), 0);
  EXPECT_EQ(bins.Bin(50.0), 2);
  EXPECT_EQ(bins.Bin(std::numeric_limits<double>::infinity()), 2);
  EXPECT_DOUBLE_EQ(bins.Representative(1), 0.75);
  EXPECT_THROW(bins.Bin(kNaN), InternalError);
  EXPECT_THROW(bins.Representative(3), InternalError);
}

TEST(BinEncoder, NaNGoesToTheNotSeenBin) {
  const BinEncoder bins{{-1.0, 0.0, 1.0}, true};
  EXPECT_EQ(bins.Bins(), 3);
  EXPECT_EQ(bins.Bin(kNaN), 2);
  EXPECT_TRUE(std::isnan(bins.Representative(2)));
  EXPECT_EQ(bins.Bin(bins.Representative(2)), 2);
}

TEST(BinEncoder, RejectsBadEdges) {
  EXPECT_THROW((BinEncoder{{1.0}, false}.Validate()), InputError);
  EXPECT_THROW((BinEncoder{{0.0, 0.0, 1.0}, false}.Validate()), InputError);
  EXPECT_THROW((BinEncoder{{0.0, 2.0, 1.0}, false}.Validate()), InputError);
  EXPECT_THROW((BinEncoder{{0.0, kNaN}, false}.Validate()), InputError);
}

TabularEncoding DribbleLikeEncoding() {
  // Ball angle (4 bins + not seen), ball distance (3 bins + not seen), goal angle (2 bins).
  return TabularEncoding({{{-3.2, -1.0, 0.0, 1.0, 3.2}, true},
                          {{0.0, 0.3, 1.0, 8.0}, true},
                          {{-3.2, 0.0, 3.2}, false}});
}

TEST(TabularEncoding, MixedRadixIndexWithFirstDimensionMostSignificant) {
  const TabularEncoding encoding = DribbleLikeEncoding();
  EXPECT_EQ(encoding.states(), 5 * 4 * 2);
  EXPECT_EQ(encoding.Index(std::vector<int>{0, 0, 1}), 1);
  EXPECT_EQ(encoding.Index(std::vector<int>{0, 1, 0}), 2);
  EXPECT_EQ(encoding.Index(std::vector<int>{1, 0, 0}), 8);
  EXPECT_EQ(encoding.Index(std::vector<int>{4, 3, 1}), 39);
  EXPECT_EQ(encoding.Encode(std::vector<double>{0.5, kNaN, -0.1}), (2 * 4 + 3) * 2 + 0);
  EXPECT_THROW(encoding.Index(std::vector<int>{5, 0, 0}), InternalError);
  EXPECT_THROW(encoding.Index(std::vector<int>{0, 0}), InternalError);
  EXPECT_THROW(encoding.BinsOf(40), InternalError);
  EXPECT_THROW(encoding.Encode(std::vector<double>{0.5, 0.5, kNaN}), InternalError);
}

TEST(TabularEncoding, RoundTripsEveryState) {
  const TabularEncoding encoding = DribbleLikeEncoding();
  for (int index = 0; index < encoding.states(); ++index) {
    const std::vector<int> bins = encoding.BinsOf(index);
    EXPECT_EQ(encoding.Index(bins), index);
    // value -> bin -> representative -> same bin, NaN included.
    const std::vector<double> values = encoding.Representatives(index);
    EXPECT_EQ(encoding.Bins(values), bins);
    EXPECT_EQ(encoding.Encode(values), index);
  }
}

TEST(TabularEncoding, RejectsInvalidOrOversizedEncodings) {
  EXPECT_THROW(TabularEncoding({}), InputError);
  EXPECT_THROW(TabularEncoding({{{1.0, 0.0}, false}}), InputError);
  std::vector<double> many(1001);
  for (int i = 0; i <= 1000; ++i) many[static_cast<std::size_t>(i)] = i;
  EXPECT_THROW(TabularEncoding({{many, false}, {many, false}, {many, false}}), InputError);
}

}  // namespace
}  // namespace headstart::learn
