// Where `anchord evaluate tracking` says a track first lost its object
// (pipeline::FirstLoss, issue 4): on hand-built frame records, each case's
// answer worked out here.
#include "anchoring/pipeline/tracking_evaluation.h"

#include <gtest/gtest.h>

#include <vector>

namespace anchoring::pipeline {
namespace {

using What = FollowedFrame::What;

FollowedFrame Scored(int frame, double error_m, double visible = 0.8, bool held = false) {
  FollowedFrame f;
  f.frame = frame;
  f.error_m = error_m;
  f.visible_fraction = visible;
  f.held = held;
  return f;
}

FollowedFrame Lost(int frame, What what) {
  FollowedFrame f;
  f.frame = frame;
  f.what = what;
  return f;
}

// Frames 0..n-1 at 5 mm.
std::vector<FollowedFrame> Steady(int n) {
  std::vector<FollowedFrame> frames;
  for (int k = 0; k < n; ++k) frames.push_back(Scored(k, 0.005));
  return frames;
}

TEST(FirstLossTest, ATrackThatStaysOnItsObjectHasNone) {
  EXPECT_FALSE(FirstLoss(Steady(50)).has_value());
  EXPECT_FALSE(FirstLoss({}).has_value());
}

TEST(FirstLossTest, ADriftShorterThanTheOnsetRunIsNotALoss) {
  std::vector<FollowedFrame> frames = Steady(40);
  for (int k = 10; k < 10 + kOnsetFrames - 1; ++k) frames[k].error_m = 0.03;
  EXPECT_FALSE(FirstLoss(frames).has_value());
}

TEST(FirstLossTest, ALastingDriftStartsWhereTheErrorFirstStaysOver) {
  std::vector<FollowedFrame> frames = Steady(60);
  frames[12].error_m = 0.02;  // a brief excursion first: not the onset
  for (int k = 30; k < 60; ++k) frames[k] = Scored(k, 0.02 + 0.001 * k, 0.2);
  frames[30].no_depth_fraction = 0.5;
  frames[30].step_m = 0.02;
  frames[31].estimate_fits_better = true;  // a frame later: not the onset's
  const std::optional<LossOnset> onset = FirstLoss(frames);
  ASSERT_TRUE(onset.has_value());
  EXPECT_EQ(onset->frame, 30);
  EXPECT_EQ(onset->how, "drifted");
  EXPECT_DOUBLE_EQ(onset->visible_fraction, 0.2);
  EXPECT_DOUBLE_EQ(onset->no_depth_fraction, 0.5);
  EXPECT_DOUBLE_EQ(onset->step_m, 0.02);
  EXPECT_FALSE(onset->held_before);
  EXPECT_FALSE(onset->estimate_fits_better);
  frames[30].estimate_fits_better = true;
  EXPECT_TRUE(FirstLoss(frames)->estimate_fits_better);
}

TEST(FirstLossTest, ADriftIntoTheEndOfTheScenarioCountsThoughShorterThanTheRun) {
  std::vector<FollowedFrame> frames = Steady(40);
  for (int k = 36; k < 40; ++k) frames[k].error_m = 0.05;
  const std::optional<LossOnset> onset = FirstLoss(frames);
  ASSERT_TRUE(onset.has_value());
  EXPECT_EQ(onset->frame, 36);
}

TEST(FirstLossTest, ADroppedOrRelearntTrackIsLostAtOnce) {
  std::vector<FollowedFrame> frames = Steady(20);
  frames.push_back(Lost(20, What::kEnded));
  std::optional<LossOnset> onset = FirstLoss(frames);
  ASSERT_TRUE(onset.has_value());
  EXPECT_EQ(onset->frame, 20);
  EXPECT_EQ(onset->how, "ended");

  frames = Steady(20);
  for (int k = 15; k < 20; ++k) frames[k].error_m = 0.04;  // drifting, but dropped before the run is complete
  frames.push_back(Lost(20, What::kRelearntOff));
  frames.push_back(Lost(21, What::kRelearntOff));
  onset = FirstLoss(frames);
  ASSERT_TRUE(onset.has_value());
  EXPECT_EQ(onset->frame, 15) << "the drift that ran into the loss";
  EXPECT_EQ(onset->how, "drifted");
}

TEST(FirstLossTest, AHoldWithinTheLookbackIsReported) {
  std::vector<FollowedFrame> frames = Steady(40);
  for (int k = 20; k < 40; ++k) frames[k].error_m = 0.03;
  frames[20 - kHeldLookbackFrames].held = true;
  std::optional<LossOnset> onset = FirstLoss(frames);
  ASSERT_TRUE(onset.has_value());
  EXPECT_TRUE(onset->held_before);

  frames[20 - kHeldLookbackFrames].held = false;
  frames[20 - kHeldLookbackFrames - 1].held = true;  // one frame too early
  onset = FirstLoss(frames);
  ASSERT_TRUE(onset.has_value());
  EXPECT_FALSE(onset->held_before);
}

}  // namespace
}  // namespace anchoring::pipeline
