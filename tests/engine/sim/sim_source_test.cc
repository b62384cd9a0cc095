#include "anchoring/sim/sim_source.h"

#include <gtest/gtest.h>

#include <cstring>

#include "anchoring/core/ground_truth.h"

namespace anchoring::sim {
namespace {

constexpr double kFps = 30.0;
constexpr double kStampTolerance = 2e-6;  // s (stamps are whole microseconds)

// A quarter-VGA camera with the intrinsics scaled to match, so that playing
// whole scenarios stays quick.
ScenarioOptions SmallCamera() {
  ScenarioOptions options;
  options.camera.width = 160;
  options.camera.height = 120;
  options.camera.intrinsics = Intrinsics{525.0 / 4, 525.0 / 4, 159.5 / 4, 119.5 / 4};
  return options;
}

SimSourceOptions Options(std::vector<std::string> scenarios, bool endless) {
  SimSourceOptions options;
  options.scenarios = std::move(scenarios);
  options.seed = 5;
  options.scenario = SmallCamera();
  options.endless = endless;
  return options;
}

bool SameBits(const Frame& a, const Frame& b) {
  return a.points.size() == b.points.size() &&
         std::memcmp(a.points.data(), b.points.data(), a.points.size() * sizeof(Eigen::Vector3f)) == 0 &&
         a.colors == b.colors && a.truth->labels == b.truth->labels;
}

// description() names the scenarios in play order and the first seed.
TEST(SimSourceTest, DescribesItsScenariosAndSeed) {
  SimSourceOptions options;
  EXPECT_EQ(SimSource(options).description(), "sim:pour,stir,put,grate,slice (seed 1)");
  options.scenarios = {"stir"};
  options.seed = 7;
  EXPECT_EQ(SimSource(options).description(), "sim:stir (seed 7)");
}

// Open() rejects unknown names and an empty list (exact text, detail
// "source"); Next() before Open() is a failed precondition.
TEST(SimSourceTest, RejectsUnknownScenariosAndUseBeforeOpen) {
  SimSource unknown(Options({"pour", "fry"}, false));
  const Status s = unknown.Open();
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "unknown scenario 'fry'; use pour, stir, put, grate or slice");
  EXPECT_EQ(s.details().at("field"), "source");
  SimSource closed(Options({"pour"}, false));
  EXPECT_EQ(closed.Next().status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(SimSource(Options({}, false)).Open().code(), StatusCode::kInvalidArgument);
}

// A finite list plays every frame of each scenario in order, with stamps at
// the frame rate that run on across the change of scenario, then ends. The
// first frame of each scenario is a new scene: nothing continues across it.
TEST(SimSourceTest, PlaysScenariosInOrderOnOneTimeLine) {
  SimSource source(Options({"put", "pour"}, false));
  ASSERT_TRUE(source.Open().ok());
  const int put_frames = Scenario::Make("put", 5, SmallCamera())->FrameCount(kFps);
  const int pour_frames = Scenario::Make("pour", 5, SmallCamera())->FrameCount(kFps);
  ASSERT_EQ(source.frame_count(), static_cast<std::size_t>(put_frames + pour_frames));
  for (int n = 0; n < put_frames + pour_frames; ++n) {
    Result<Frame> frame = source.Next();
    ASSERT_TRUE(frame.ok()) << frame.status();
    EXPECT_EQ(frame->sequence, static_cast<std::uint64_t>(n));
    EXPECT_NEAR(ToSeconds(frame->stamp), n / kFps, kStampTolerance);
    EXPECT_EQ(frame->truth->scenario, n < put_frames ? "put" : "pour");
    EXPECT_EQ(frame->truth->seed, 5u);
    EXPECT_EQ(frame->width, 160);
    EXPECT_EQ(frame->new_scene, n == 0 || n == put_frames) << n;
  }
  EXPECT_EQ(source.Next().status().code(), StatusCode::kOutOfRange);
}

// Endless play goes on after the last scenario with the next seed; Rewind
// starts again from the first frame of seed 5, bit for bit, at stamp 0.
TEST(SimSourceTest, EndlessPlayMovesToTheNextSeedAndRewinds) {
  SimSource source(Options({"put"}, true));
  ASSERT_TRUE(source.Open().ok());
  EXPECT_EQ(source.frame_count(), std::nullopt);
  const int frames = Scenario::Make("put", 5, SmallCamera())->FrameCount(kFps);
  const Frame first = source.Next().value();
  for (int n = 1; n < frames; ++n) ASSERT_TRUE(source.Next().ok());
  const Frame next_round = source.Next().value();
  EXPECT_EQ(next_round.truth->seed, 6u);
  EXPECT_EQ(next_round.truth->scenario, "put");
  EXPECT_TRUE(next_round.new_scene);
  EXPECT_NEAR(ToSeconds(next_round.stamp), frames / kFps, kStampTolerance);
  ASSERT_TRUE(source.Rewind().ok());
  const Frame again = source.Next().value();
  EXPECT_TRUE(SameBits(first, again));
  EXPECT_EQ(ToSeconds(again.stamp), 0.0);
}

// The source's frames are the scenario's frames: the same bits as rendering
// the scenario directly (what `anchord simulate` records).
TEST(SimSourceTest, FramesEqualTheScenarioRenderedDirectly) {
  SimSource source(Options({"stir"}, false));
  ASSERT_TRUE(source.Open().ok());
  const Scenario scenario = Scenario::Make("stir", 5, SmallCamera()).value();
  Renderer renderer;
  for (int k = 0; k < 3; ++k) {
    const Frame from_source = source.Next().value();
    EXPECT_TRUE(SameBits(from_source, RenderScenarioFrame(scenario, k, kFps, renderer)));
  }
}

}  // namespace
}  // namespace anchoring::sim
