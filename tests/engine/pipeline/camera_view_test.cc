// The camera view (issue 9, the dashboard's camera image): after each frame
// the Engine keeps the frame's colour image and one box per anchor observed
// in it, under that anchor's symbol. On the simulated kitchen, with real
// perception and anchoring.
#include <gtest/gtest.h>

#include <thread>

#include "anchoring/pipeline/camera_view.h"
#include "anchoring/pipeline/engine.h"
#include "anchoring/pipeline/source_factory.h"
#include "anchoring/sensor/image_codec.h"

namespace anchoring::pipeline {
namespace {

TEST(CameraViewTest, TheLastFrameWithABoxUnderEachObservedAnchor) {
  Result<std::unique_ptr<sensor::FrameSource>> source = MakeFrameSource("sim:stir", {}, 3);
  ASSERT_TRUE(source.ok()) << source.status();
  EngineOptions options;
  options.log_stats = false;
  options.playback = {*sensor::Rate::Parse("max"), false};
  SystemClock clock;
  Result<std::unique_ptr<Engine>> engine = Engine::Open(std::move(source).value(), options, clock);
  ASSERT_TRUE(engine.ok()) << engine.status();
  EXPECT_EQ((*engine)->camera(), nullptr);  // before the first frame
  EXPECT_FALSE((*engine)->status().last_frame_age_s.has_value());
  (*engine)->Start();
  for (int i = 0; i < 3000 && (*engine)->status().frames_received < 15; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  (*engine)->Stop();
  const EngineStatus status = (*engine)->status();
  ASSERT_GE(status.frames_received, 15u);
  ASSERT_TRUE(status.last_frame_age_s.has_value());
  EXPECT_GE(*status.last_frame_age_s, 0.0);
  ASSERT_TRUE(status.table_plane.has_value());  // the kitchen's table
  EXPECT_GT(status.table_plane->head<3>().norm(), 0.9f);

  const std::shared_ptr<const CameraView> view = (*engine)->camera();
  const std::shared_ptr<const anchors::AnchorSet> anchors = (*engine)->anchors();
  ASSERT_NE(view, nullptr);
  EXPECT_EQ(view->frame, status.frames_received);
  EXPECT_EQ(view->stamp, anchors->stamp);
  ASSERT_EQ(view->width, 640);
  ASSERT_EQ(view->height, 480);
  ASSERT_EQ(view->pixels.size(), 640u * 480u);
  std::size_t lit = 0;
  for (const Rgb8& p : view->pixels) lit += (p.r | p.g | p.b) != 0;
  EXPECT_GT(lit, view->pixels.size() / 2) << "the rendered kitchen, not a black image";

  // Every object on the table is seen in every frame of the stir's start,
  // so each box names an anchor seen in this very frame, and that anchor's
  // centroid projects inside its box.
  ASSERT_GE(view->boxes.size(), 3u);
  const Intrinsics k;
  for (const CameraView::Box& b : view->boxes) {
    const anchors::Anchor* a = anchors->Find(b.anchor_id);
    ASSERT_NE(a, nullptr) << b.anchor_id;
    EXPECT_EQ(b.category, a->category);
    EXPECT_EQ(a->last_seen, view->stamp) << b.anchor_id;
    EXPECT_GT(b.box.width, 0);
    EXPECT_GT(b.box.height, 0);
    EXPECT_GE(b.box.x, 0);
    EXPECT_GE(b.box.y, 0);
    EXPECT_LE(b.box.x + b.box.width, 640);
    EXPECT_LE(b.box.y + b.box.height, 480);
    const Eigen::Vector3f p = a->last_position();
    const double u = k.fx * p.x() / p.z() + k.cx, v = k.fy * p.y() / p.z() + k.cy;
    EXPECT_GE(u, b.box.x - 2) << b.anchor_id;
    EXPECT_LE(u, b.box.x + b.box.width + 2) << b.anchor_id;
    EXPECT_GE(v, b.box.y - 2) << b.anchor_id;
    EXPECT_LE(v, b.box.y + b.box.height + 2) << b.anchor_id;
  }
  for (std::size_t i = 1; i < view->boxes.size(); ++i)
    EXPECT_LT(view->boxes[i - 1].anchor_id, view->boxes[i].anchor_id) << "one box per anchor, by id";

  // And it encodes: a JPEG (SOI ... EOI), far smaller than the raw image.
  Result<std::string> jpeg = sensor::EncodeJpeg(view->width, view->height, view->pixels, 75);
  ASSERT_TRUE(jpeg.ok()) << jpeg.status();
  ASSERT_GT(jpeg->size(), 1000u);
  EXPECT_LT(jpeg->size(), view->pixels.size() * 3 / 5);
  EXPECT_EQ(static_cast<unsigned char>((*jpeg)[0]), 0xFF);
  EXPECT_EQ(static_cast<unsigned char>((*jpeg)[1]), 0xD8);
  EXPECT_EQ(static_cast<unsigned char>(jpeg->back()), 0xD9);
}

// The boxes of one frame, from the anchorer's bindings and the feedback's
// merges (found in review: a fragment and the anchor it joined, both seen,
// gave two boxes under one id; a chain of merges lost its box).
TEST(CameraViewTest, OneBoxPerAnchorThroughMerges) {
  Frame frame = Frame::Organized(4, 3, Intrinsics{});
  PerceptSet percepts;
  percepts.stamp = TimeFromSeconds(10);
  for (int i = 0; i < 5; ++i) {
    Percept p;
    p.index = PerceptIndex(i);
    p.image_box = {10 * i, 0, 5, 5};
    percepts.percepts.push_back(p);
  }
  anchors::AnchorDelta delta;
  // bowl-1 has its own percept 0 and takes fragment bowl-2's (1) by merge;
  // spoon-3 joins spoon-2, which joins spoon-1 (percept 2 only); cup-1 is
  // bound twice (percepts 3 and 4: the first counts); knife-1 is gone.
  delta.bindings = {{AnchorId("bowl-2"), PerceptIndex(1)}, {AnchorId("bowl-1"), PerceptIndex(0)},
                    {AnchorId("spoon-3"), PerceptIndex(2)}, {AnchorId("cup-1"), PerceptIndex(3)},
                    {AnchorId("cup-1"), PerceptIndex(4)},   {AnchorId("knife-1"), PerceptIndex(4)},
                    {AnchorId("fork-1"), PerceptIndex(9)}};  // no such percept
  auto merge = [](const char* from, const char* into) {
    anchors::AnchorDelta d;
    d.events.push_back({anchors::EventKind::kMerge, AnchorId(from), TimeFromSeconds(10), {{"into", into}}});
    return d;
  };
  const std::vector<anchors::AnchorDelta> repairs = {merge("bowl-2", "bowl-1"), merge("spoon-3", "spoon-2"),
                                                     merge("spoon-2", "spoon-1")};
  anchors::AnchorSet set;
  for (const char* id : {"bowl-1", "cup-1", "fork-1", "spoon-1"}) {
    anchors::Anchor a;
    a.anchor_id = AnchorId(id);
    a.category = std::string(id).substr(0, std::string(id).find('-'));
    set.anchors.push_back(a);
  }
  const std::shared_ptr<CameraView> view = MakeCameraView(frame, percepts, delta, repairs, set);
  EXPECT_EQ(view->stamp, percepts.stamp);
  EXPECT_EQ(view->width, 4);
  EXPECT_EQ(view->pixels.size(), 12u);
  ASSERT_EQ(view->boxes.size(), 3u);
  EXPECT_EQ(view->boxes[0].anchor_id, AnchorId("bowl-1"));
  EXPECT_EQ(view->boxes[0].box.x, 0);  // its own percept, not the fragment's
  EXPECT_EQ(view->boxes[0].category, "bowl");
  EXPECT_EQ(view->boxes[1].anchor_id, AnchorId("cup-1"));
  EXPECT_EQ(view->boxes[1].box.x, 30);
  EXPECT_EQ(view->boxes[2].anchor_id, AnchorId("spoon-1"));
  EXPECT_EQ(view->boxes[2].box.x, 20);  // through the chain
}

// The stats' table plane holds still through the fit's noise (found with the
// dashboard: its map wiggled by 2 cm as each frame's plane was published).
TEST(CameraViewTest, TheTablePlaneMovesOnlyByMoreThanADegreeOrACentimetre) {
  const Eigen::Vector4f table(0, -0.8f, -0.6f, 0.9f);
  EXPECT_FALSE(TableMoved(table, table));
  EXPECT_FALSE(TableMoved(table, 2 * table));  // the same plane, scaled
  EXPECT_FALSE(TableMoved(table, Eigen::Vector4f(0, -0.8f, -0.6f, 0.905f)));
  EXPECT_TRUE(TableMoved(table, Eigen::Vector4f(0, -0.8f, -0.6f, 0.92f)));
  const float a = 0.03f;  // 1.7 degrees about x
  const Eigen::Vector4f tilted(0, -0.8f * std::cos(a) + 0.6f * std::sin(a), -0.8f * std::sin(a) - 0.6f * std::cos(a), 0.9f);
  EXPECT_TRUE(TableMoved(table, tilted));
  const float b = 0.01f;  // 0.6 degrees
  EXPECT_FALSE(TableMoved(table, Eigen::Vector4f(0, -0.8f * std::cos(b) + 0.6f * std::sin(b),
                                                 -0.8f * std::sin(b) - 0.6f * std::cos(b), 0.9f)));
}

TEST(CameraViewTest, EncodeJpegRefusesAMismatchedImage) {
  const Result<std::string> jpeg = sensor::EncodeJpeg(4, 3, std::vector<Rgb8>(11), 75);
  ASSERT_FALSE(jpeg.ok());
  EXPECT_EQ(jpeg.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(jpeg.status().message(), "an image of 4x3 needs 12 pixels, not 11");
  EXPECT_FALSE(sensor::EncodeJpeg(0, 0, {}, 75).ok());
  EXPECT_FALSE(sensor::EncodeJpeg(1, 1, std::vector<Rgb8>(1), 0).ok());
}

}  // namespace
}  // namespace anchoring::pipeline
