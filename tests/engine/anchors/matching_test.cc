#include "anchoring/anchors/matching.h"

#include <gtest/gtest.h>

#include <cmath>

namespace anchoring::anchors {
namespace {

constexpr double kTolerance = 1e-9;

// Eq. 1: 1 / exp(|phi_i - phi_x| / (phi_i phi_x)) for equal symbols, else 0.
TEST(CategoryMatchTest, IsEquationOne) {
  EXPECT_NEAR(CategoryMatch("coffee_mug", 0.5, "coffee_mug", 0.5), 1.0, kTolerance);
  EXPECT_NEAR(CategoryMatch("coffee_mug", 0.4, "coffee_mug", 0.8), std::exp(-0.4 / 0.32), kTolerance);
  EXPECT_NEAR(CategoryMatch("orange", 0.4383, "orange", 0.4352), std::exp(-0.0031 / (0.4383 * 0.4352)), kTolerance);
  EXPECT_EQ(CategoryMatch("coffee_mug", 0.9, "orange", 0.9), 0.0);
  EXPECT_EQ(CategoryMatch("coffee_mug", 0.0, "coffee_mug", 0.5), 0.0);  // Eq. 1 would divide by zero
}

// Eq. 2: 1 / exp(L2) of the two positions, in metres.
TEST(PositionMatchTest, IsEquationTwo) {
  const Eigen::Vector3f a(0.1f, 0.2f, 1.0f);
  EXPECT_NEAR(PositionMatch(a, a), 1.0, kTolerance);
  EXPECT_NEAR(PositionMatch(a, a + Eigen::Vector3f(0.3f, 0.4f, 0.0f)), std::exp(-0.5), 1e-6);
  // th_pos = 0.9 is a radius of ln(1/0.9) = 10.54 cm.
  EXPECT_GT(PositionMatch(a, a + Eigen::Vector3f(0.105f, 0, 0)), 0.9);
  EXPECT_LT(PositionMatch(a, a + Eigen::Vector3f(0.106f, 0, 0)), 0.9);
}

}  // namespace
}  // namespace anchoring::anchors
