// Anchoring on real trajectories: the bimacs_zed take (a person stirs with a
// whisk in a bowl and pours from a bottle), through the external-detections
// source and the whole pipeline. Each object must keep one anchor for the
// whole take (issue 5).
#include <gtest/gtest.h>

#include <map>

#include "anchoring/pipeline/engine.h"
#include "anchoring/pipeline/source_factory.h"
#include "anchoring/testing/data.h"

namespace anchoring::pipeline {
namespace {

TEST(BimacsAnchoringTest, BowlWhiskAndBottleKeepOneAnchorEach) {
  ANCHORING_SHARED_DATA_OR_SKIP(take, "trajectories/bimacs_zed/zed_derived_data/subject_2/task_1_k_cooking/take_0");
  auto source = MakeFrameSource("detections:" + take.string(), sensor::RecordedSourceOptions{});
  ASSERT_TRUE(source.ok()) << source.status();
  FakeClock clock;
  EngineOptions options;
  options.playback = {*sensor::Rate::Parse("max"), false};
  options.log_stats = false;
  auto engine = Engine::Open(std::move(source).value(), options, clock);
  ASSERT_TRUE(engine.ok()) << engine.status();
  (*engine)->Start();
  ASSERT_TRUE((*engine)->WaitForSourceEnd(std::chrono::seconds(30)));
  EXPECT_EQ((*engine)->status().frames_received, 588u);

  std::map<std::string, std::vector<std::string>> by_category;
  for (const anchors::Anchor& a : (*engine)->anchors()->anchors) {
    by_category[a.category].push_back(a.anchor_id.value());
    std::cout << a.anchor_id << " observations=" << a.observations << " state=" << anchors::AnchorStateName(a.state)
              << "\n";
  }
  for (const char* object : {"bowl", "whisk", "bottel"}) {  // "bottel": the data's own spelling
    ASSERT_EQ(by_category[object].size(), 1u) << object;
  }
  for (const char* object : {"bowl-1", "whisk-1", "bottel-1"}) {
    const anchors::Anchor* a = (*engine)->anchors()->Find(AnchorId(object));
    ASSERT_NE(a, nullptr) << object;
    EXPECT_EQ(a->observations, 588u) << object << " was not matched in every frame";
  }
}

}  // namespace
}  // namespace anchoring::pipeline
