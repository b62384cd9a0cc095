#include "anchoring/core/frame.h"

#include <gtest/gtest.h>

namespace anchoring {
namespace {

// Back-projection puts pixel (u, v) at depth z on the ray through the intrinsics.
TEST(FrameTest, FromDepthBackProjectsThroughIntrinsics) {
  const Intrinsics k{500.0, 400.0, 2.0, 1.0};
  std::vector<float> depth = {0, 1.0f, 2.0f, 0, 0, 0, 0, 0, 0, 0, 0, 4.0f};  // 4x3
  Frame f = Frame::FromDepth(4, 3, k, depth, std::vector<Rgb8>(12));
  EXPECT_TRUE(std::isnan(f.depth(0, 0)));
  EXPECT_FLOAT_EQ(f.point(1, 0).x(), (1 - 2.0f) * 1.0f / 500.0f);
  EXPECT_FLOAT_EQ(f.point(1, 0).y(), (0 - 1.0f) * 1.0f / 400.0f);
  EXPECT_FLOAT_EQ(f.point(3, 2).x(), (3 - 2.0f) * 4.0f / 500.0f);
  EXPECT_FLOAT_EQ(f.point(3, 2).y(), (2 - 1.0f) * 4.0f / 400.0f);
  EXPECT_EQ(f.valid_point_count(), 3u);
}

TEST(FrameTest, MismatchedSizesAreProgrammerErrors) {
  EXPECT_THROW(Frame::FromDepth(4, 3, Intrinsics{}, std::vector<float>(11), std::vector<Rgb8>(12)), ProgrammerError);
  EXPECT_THROW(Frame::Organized(0, 3, Intrinsics{}), ProgrammerError);
}

}  // namespace
}  // namespace anchoring
