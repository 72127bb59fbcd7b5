#include "learn/encoding_text.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"

namespace headstart::learn {
namespace {

TEST(EncodingText, TabularRoundTripKeepsEveryEdgeExactly) {
  const TabularEncoding encoding(
      {BinEncoder{{-3.14159, -0.1, 0.1, 3.14159}, true}, BinEncoder{{0.0, 1.0 / 3.0, 2.0}, false}});
  const std::string text = EncodingText(encoding, {"ball_bearing", "ball_distance"});
  const ParsedEncoding parsed = ParseEncodingText(text);
  ASSERT_TRUE(parsed.tabular());
  EXPECT_EQ(parsed.names, (std::vector<std::string>{"ball_bearing", "ball_distance"}));
  ASSERT_EQ(parsed.bins.size(), 2u);
  EXPECT_EQ(parsed.bins[0].edges, encoding.encoders()[0].edges);
  EXPECT_TRUE(parsed.bins[0].has_not_seen_bin);
  EXPECT_EQ(parsed.bins[1].edges[1], 1.0 / 3.0);
  EXPECT_FALSE(parsed.bins[1].has_not_seen_bin);
}

TEST(EncodingText, ContinuousRoundTrip) {
  ContinuousEncoding encoding;
  encoding.dims = {SquashEncoder{SquashEncoder::Kind::kSigmoid, 10.0, 0.7, 2.5},
                   SquashEncoder{SquashEncoder::Kind::kGrowth, 10.0, 0.1, 0.0}};
  const ParsedEncoding parsed =
      ParseEncodingText(EncodingText(encoding, {"goal_a_distance", "pose_uncertainty"}));
  ASSERT_FALSE(parsed.tabular());
  ASSERT_EQ(parsed.squashes.size(), 2u);
  EXPECT_EQ(parsed.squashes[0].b, 2.5);
  EXPECT_EQ(parsed.squashes[1].kind, SquashEncoder::Kind::kGrowth);
  EXPECT_EQ(parsed.squashes[1].a, 0.1);
}

TEST(EncodingText, MalformedTextIsRefusedNamingTheLine) {
  for (const std::string text : {"bins x 1 0\n", "sigmoid x 10 1\n", "cubes x 1 2\n",
                                 "bins x 0 nan\n", "bins x 0 1\nsigmoid y 10 1 0\n", ""}) {
    EXPECT_THROW(ParseEncodingText(text), InputError) << text;
  }
  try {
    ParseEncodingText("bins a 0 1\nbins b 2 1\n");
    FAIL();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("line 2"), std::string::npos) << error.what();
  }
}

TEST(EncodingText, NamesMustMatchAndBeWords) {
  const TabularEncoding encoding({BinEncoder{{0.0, 1.0}, false}});
  EXPECT_THROW(EncodingText(encoding, {}), InternalError);
  EXPECT_THROW(EncodingText(encoding, {"two words"}), InternalError);
}

}  // namespace
}  // namespace headstart::learn
