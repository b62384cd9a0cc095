// The real sources on the real files in ../shared/data: frame count, size,
// a known depth value, intrinsics. Each test skips when its data is absent.
#include "anchoring/sensor/recorded_sources.h"

#include <gtest/gtest.h>

#include "anchoring/testing/data.h"

namespace anchoring::sensor {
namespace {

constexpr double kIntrinsicsTolerancePx = 2.0;
constexpr float kDepthToleranceM = 0.002f;

// Reads all frames of an opened source.
std::vector<Frame> ReadAll(FrameSource& source) {
  std::vector<Frame> frames;
  for (;;) {
    Result<Frame> f = source.Next();
    if (!f.ok()) {
      EXPECT_EQ(f.status().code(), StatusCode::kOutOfRange) << f.status();
      return frames;
    }
    frames.push_back(std::move(f).value());
  }
}

TEST(StampFromFileNameTest, ReadsGrabberAndTumNames) {
  EXPECT_EQ(*StampFromFileName("frame_20121214T142255.814212.pcd"), TimeFromSeconds(1355494975.814212));
  EXPECT_EQ(*StampFromFileName("1305031102.175304.png"), TimeFromSeconds(1305031102.175304));
  EXPECT_FALSE(StampFromFileName("1.png").has_value());
}

// PCL's grabber sequence: 3 organized 640x480 frames, times from the names
// (about 0.25 s apart), intrinsics recovered from the points (the TIFF XML of
// the same frames says fx = fy = 525, cx = 320, cy = 240).
TEST(PcdSequenceSourceTest, ReadsTheGrabberSequence) {
  ANCHORING_SHARED_DATA_OR_SKIP(dir, "pcd/grabber_sequence");
  PcdSequenceSource source({dir}, RecordedSourceOptions{});
  ASSERT_TRUE(source.Open().ok());
  EXPECT_EQ(source.frame_count(), 3u);
  const std::vector<Frame> frames = ReadAll(source);
  ASSERT_EQ(frames.size(), 3u);
  for (const Frame& f : frames) {
    EXPECT_EQ(f.width, 640);
    EXPECT_EQ(f.height, 480);
    EXPECT_GT(f.valid_point_count(), 250'000u);
    EXPECT_NEAR(f.intrinsics.fx, 525.0, kIntrinsicsTolerancePx);
    EXPECT_NEAR(f.intrinsics.fy, 525.0, kIntrinsicsTolerancePx);
    EXPECT_NEAR(f.intrinsics.cx, 320.0, kIntrinsicsTolerancePx);
    EXPECT_NEAR(f.intrinsics.cy, 240.0, kIntrinsicsTolerancePx);
  }
  EXPECT_EQ(frames[0].stamp, TimeFromSeconds(1355494975.814212));
  EXPECT_NEAR(ToSeconds(frames[1].stamp - frames[0].stamp), 0.254471, 1e-6);
  // The same pixel's depth in the TIFF of frame 0 is 854 mm.
  EXPECT_NEAR(frames[0].depth(320, 240), 0.854f, kDepthToleranceM);
  // Rewind replays from the first frame.
  ASSERT_TRUE(source.Rewind().ok());
  EXPECT_EQ(source.Next()->stamp, frames[0].stamp);
}

TEST(PcdSequenceSourceTest, MissingPathIsNotFound) {
  PcdSequenceSource source({"/nonexistent/clouds"}, RecordedSourceOptions{});
  const Status s = source.Open();
  EXPECT_EQ(s.code(), StatusCode::kNotFound);
  EXPECT_NE(s.message().find("/nonexistent/clouds"), std::string::npos);
}

// The TIFF copy of the same sequence: intrinsics and the millimetre depth
// scale come from camera_intrinsics_*.xml.
TEST(ImagePairSourceTest, ReadsThePclTiffLayout) {
  ANCHORING_SHARED_DATA_OR_SKIP(dir, "pcd/grabber_sequence/tiff");
  ImagePairSource source(dir, RecordedSourceOptions{});
  ASSERT_TRUE(source.Open().ok());
  EXPECT_EQ(source.layout(), "pcl-tiff");
  const std::vector<Frame> frames = ReadAll(source);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].width, 640);
  EXPECT_EQ(frames[0].height, 480);
  EXPECT_DOUBLE_EQ(frames[0].intrinsics.fx, 525.0);
  EXPECT_DOUBLE_EQ(frames[0].intrinsics.cx, 320.0);
  EXPECT_FLOAT_EQ(frames[0].depth(320, 240), 0.854f);
  EXPECT_FLOAT_EQ(frames[0].depth(100, 400), 0.744f);
  EXPECT_EQ(frames[0].stamp, TimeFromSeconds(1355494975.814212));
  // Colour is read too (the TIFF is not all black).
  int lit = 0;
  for (const Rgb8& c : frames[0].colors) lit += (c.r + c.g + c.b) > 0;
  EXPECT_GT(lit, 300'000);
}

// Two TUM fr2 frames as plain pairs (N.png + N_depth.png), depth = value / 5000.
TEST(ImagePairSourceTest, ReadsTumPlainPairs) {
  ANCHORING_SHARED_DATA_OR_SKIP(dir, "rgbd/tum_fr2_desk_slambook2");
  RecordedSourceOptions options;
  options.intrinsics = Intrinsics{520.9, 521.0, 325.1, 249.7};  // TUM freiburg2, from SOURCES.md
  ImagePairSource source(dir, options);
  ASSERT_TRUE(source.Open().ok());
  EXPECT_EQ(source.layout(), "tum-pairs");
  const std::vector<Frame> frames = ReadAll(source);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].width, 640);
  EXPECT_EQ(frames[0].height, 480);
  EXPECT_DOUBLE_EQ(frames[0].intrinsics.fx, 520.9);
  EXPECT_FLOAT_EQ(frames[0].depth(320, 240), 8026 / 5000.0f);
  EXPECT_FLOAT_EQ(frames[0].depth(100, 400), 5622 / 5000.0f);
  // x follows from the intrinsics: (u - cx) z / fx.
  EXPECT_NEAR(frames[0].point(100, 400).x(), (100 - 325.1) * (5622 / 5000.0) / 520.9, 1e-5);
  EXPECT_NEAR(ToSeconds(frames[1].stamp - frames[0].stamp), 1.0 / 30, 1e-6);  // no times in the names: 30 fps
}

// The real bimacs_zed take: 588 frames of 5 detected objects each.
TEST(DetectionsSourceTest, ReadsTheBimacsTake) {
  ANCHORING_SHARED_DATA_OR_SKIP(dir, "trajectories/bimacs_zed/zed_derived_data/subject_2/task_1_k_cooking/take_0");
  DetectionsSource source(dir, RecordedSourceOptions{});
  ASSERT_TRUE(source.Open().ok());
  EXPECT_EQ(source.frame_count(), 588u);
  Result<Frame> first = source.Next();
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_FALSE(first->organized());
  ASSERT_EQ(first->detections.size(), 5u);
  const Detection* whisk = nullptr;
  for (const Detection& d : first->detections)
    if (d.source_name == "whisk_1") whisk = &d;
  ASSERT_NE(whisk, nullptr);
  EXPECT_EQ(whisk->category, "whisk");
  EXPECT_FLOAT_EQ(whisk->score, 1.0f);
  EXPECT_FLOAT_EQ(whisk->box.min.x(), -0.25608376694146323f);
  EXPECT_FLOAT_EQ(whisk->box.max.z(), 1.077487182413411f);
  // Frames are numbered by N in frame_N.json, not by name order (frame_10 after frame_9).
  for (int i = 1; i < 10; ++i) ASSERT_TRUE(source.Next().ok());
  Result<Frame> tenth = source.Next();
  EXPECT_NEAR(ToSeconds(tenth->stamp - first->stamp), 10 / 30.0, 1e-6);
}

// With no camera attached Open() fails at once with kNotFound and says so.
TEST(OpenNi2SourceTest, NoDeviceIsNotFoundQuickly) {
  OpenNi2Source source("");
  const auto begin = std::chrono::steady_clock::now();
  const Status s = source.Open();
  if (s.ok()) {
    Result<Frame> f = source.Next();
    ASSERT_TRUE(f.ok()) << f.status();
    EXPECT_EQ(f->width, 640);
    GTEST_SKIP() << "an OpenNI2 device is attached; it streamed a frame";
  }
  EXPECT_EQ(s.code(), StatusCode::kNotFound) << s;
  EXPECT_NE(s.message().find("no OpenNI2 device found"), std::string::npos);
  EXPECT_LT(std::chrono::steady_clock::now() - begin, std::chrono::seconds(5));
}

}  // namespace
}  // namespace anchoring::sensor
