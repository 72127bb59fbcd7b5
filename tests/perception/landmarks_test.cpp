#include "perception/landmarks.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace headstart::perception {
namespace {

Detection Post(ObjectId id, bool side_known) {
  Detection d;
  d.object = id;
  d.side_known = side_known;
  return d;
}

TEST(Landmarks, CandidatesAreTheOwnPostOrBothPostsOfTheGoal) {
  EXPECT_EQ(PostCandidates(Post(ObjectId::kPost2, true)), std::vector<int>({1}));
  EXPECT_EQ(PostCandidates(Post(ObjectId::kPost2, false)), std::vector<int>({0, 1}));
  EXPECT_EQ(PostCandidates(Post(ObjectId::kPost3, false)), std::vector<int>({2, 3}));
  EXPECT_EQ(PostCandidates(Post(ObjectId::kPost4, true)), std::vector<int>({3}));
  EXPECT_TRUE(PostCandidates(Post(ObjectId::kBall, true)).empty());
  EXPECT_TRUE(PostCandidates(Post(ObjectId::kRobot, false)).empty());
}

TEST(Landmarks, NoiseIsRaisedToTheFloorButNanStaysNan) {
  Detection d = Post(ObjectId::kPost1, true);
  d.range_sigma_m = 0.0;
  d.bearing_sigma_rad = 0.1;
  const Eigen::Matrix2d noise = RangeBearingNoise(d, {0.02, 0.01});
  EXPECT_DOUBLE_EQ(noise(0, 0), 0.02 * 0.02);
  EXPECT_DOUBLE_EQ(noise(1, 1), 0.1 * 0.1);
  EXPECT_DOUBLE_EQ(noise(0, 1), 0.0);
  d.bearing_sigma_rad = NAN;
  EXPECT_FALSE(RangeBearingNoise(d, {}).allFinite());
}

}  // namespace
}  // namespace headstart::perception
