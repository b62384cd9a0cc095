// The real stir and pour segments of the bimacs_zed take (pipeline/
// real_actions.h): cut from the ground truth, paired with the anchors of the
// held object and its target, with the tool moving more than the target.
#include "anchoring/pipeline/real_actions.h"

#include <gtest/gtest.h>

#include <fstream>

#include "anchoring/testing/data.h"

namespace anchoring::pipeline {
namespace {

constexpr const char* kTake = "trajectories/bimacs_zed/zed_derived_data/subject_2/task_1_k_cooking/take_0/3d_objects";
constexpr const char* kTruth = "trajectories/bimacs_zed/zed_data_ground_truth/subject_2/task_1_k_cooking/take_0.json";

// The spread of a trajectory's positions: the root mean squared distance from their mean.
double Spread(const std::vector<Eigen::Vector3f>& p) {
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();
  for (const auto& x : p) mean += x;
  mean /= static_cast<float>(p.size());
  double sq = 0;
  for (const auto& x : p) sq += (x - mean).squaredNorm();
  return std::sqrt(sq / p.size());
}

TEST(RealActionsTest, TheTakesStirAndPourArePairedWithTheirAnchors) {
  ANCHORING_SHARED_DATA_OR_SKIP(take, kTake);
  ANCHORING_SHARED_DATA_OR_SKIP(truth, kTruth);
  Result<std::vector<RealSegment>> segments = BimacsActionSegments(take, truth);
  ASSERT_TRUE(segments.ok()) << segments.status();
  ASSERT_EQ(segments->size(), 2u);
  std::map<std::string, const RealSegment*> by_action;
  for (const RealSegment& s : *segments) by_action[s.action] = &s;
  ASSERT_TRUE(by_action.count("stir") && by_action.count("pour"));
  const RealSegment& stir = *by_action["stir"];
  EXPECT_EQ(stir.hand, "right_hand");
  EXPECT_EQ(stir.first_frame, 103);
  EXPECT_EQ(stir.end_frame, 430);
  EXPECT_EQ(stir.anchor_a, "whisk-1");
  EXPECT_EQ(stir.anchor_b, "bowl-1");
  EXPECT_EQ(stir.trajectory.t.size(), 430u - 103u);
  EXPECT_GT(Spread(stir.trajectory.a), 2 * Spread(stir.trajectory.b)) << "the whisk stirs, the bowl stands";
  const RealSegment& pour = *by_action["pour"];
  EXPECT_EQ(pour.hand, "left_hand");
  EXPECT_EQ(pour.tool, "bottle_1");
  EXPECT_EQ(pour.anchor_a, "bottel-1") << "the detector's spelling";
  EXPECT_EQ(pour.anchor_b, "bowl-1");
  EXPECT_EQ(pour.first_frame, 245);
  EXPECT_EQ(pour.end_frame, 362);
}

TEST(RealActionsTest, AMissingOrMalformedTruthIsRefusedWithTheReason) {
  ANCHORING_SHARED_DATA_OR_SKIP(take, kTake);
  const std::filesystem::path bad = std::filesystem::temp_directory_path() / "anchord_real_actions_bad.json";
  std::ofstream(bad) << R"({"right_hand": [0, [10, 0, "bowl_1"]]})";
  Result<std::vector<RealSegment>> malformed = BimacsActionSegments(take, bad);
  std::filesystem::remove(bad);
  ASSERT_FALSE(malformed.ok());
  EXPECT_EQ(malformed.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(malformed.status().message().find("right_hand"), std::string::npos) << malformed.status();
  Result<std::vector<RealSegment>> missing = BimacsActionSegments(take, "/nonexistent/take.json");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace anchoring::pipeline
