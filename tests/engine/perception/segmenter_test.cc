// The segmentation chain on synthetic organized clouds: the table, separate
// and touching boxes, decimation, reuse of a Segmenter, errors, and the two
// PCL 1.13 defects it works around (issue 4, 2026-12-14).
#include "anchoring/perception/segmenter.h"

#include <gtest/gtest.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/euclidean_cluster_comparator.h>

#include <cmath>
#include <limits>
#include <memory>
#include <set>

#include "anchoring/perception/baseline.h"
#include "synthetic_table.h"

namespace anchoring::perception {
namespace {

using testing::Iou;
using testing::PixelsOf;
using testing::SyntheticBox;
using testing::SyntheticTable;

// The bottom centimetre of each box is "on the table" and not an object
// (min_height_above_table_m), so a cluster covers a little less than its box.
constexpr double kMinBoxIou = 0.85;
constexpr float kNormalToleranceRad = 0.01f;
constexpr float kOffsetToleranceM = 0.005f;
constexpr double kDecimationAgreementIou = 0.95;

// Two boxes 20 cm apart on the table, seen from 0.8 m up at 45 degrees.
SyntheticTable TwoSeparateBoxes() {
  SyntheticTable scene;
  scene.boxes.push_back(SyntheticBox{{-0.15f, 0.75f}, {0.12f, 0.08f, 0.12f}, 0.0f, 0.0f, {200, 40, 40}});
  scene.boxes.push_back(SyntheticBox{{0.15f, 0.80f}, {0.10f, 0.10f, 0.08f}, 0.4f, 0.0f, {40, 40, 200}});
  return scene;
}

// A tall box and a low one touching side by side, the low one set back
// 2 cm: the low box's top and front meet the tall box's side (which the
// camera, to its right, sees) in concave creases, and nowhere is there a gap
// for Euclidean clustering to see.
SyntheticTable TwoTouchingBoxes() {
  SyntheticTable scene;
  scene.boxes.push_back(SyntheticBox{{-0.10f, 0.75f}, {0.10f, 0.08f, 0.14f}, 0.0f, 0.0f, {200, 40, 40}});
  scene.boxes.push_back(SyntheticBox{{0.0f, 0.78f}, {0.10f, 0.10f, 0.06f}, 0.0f, 0.0f, {40, 160, 40}});
  return scene;
}

// The cluster (index into clusters) that overlaps `pixels` most; -1 if none.
int BestCluster(const Segmentation& s, const std::vector<int>& pixels) {
  int best = -1;
  double best_iou = 0;
  for (std::size_t k = 0; k < s.clusters.size(); ++k) {
    const double iou = Iou(s.clusters[k], pixels);
    if (iou > best_iou) {
      best_iou = iou;
      best = static_cast<int>(k);
    }
  }
  return best;
}

// Finds the table with its normal towards the camera, and one cluster per box,
// consistent with the label image.
TEST(SegmenterTest, SeparateBoxesGiveTwoClustersAndTheTable) {
  const SyntheticTable scene = TwoSeparateBoxes();
  std::vector<int> truth;
  const Frame frame = scene.Render(&truth);
  Segmenter segmenter(SegmenterOptions{});
  Result<Segmentation> s = segmenter.Segment(frame);
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_TRUE(s->table.has_value());
  const Eigen::Vector4f plane = scene.Plane();
  EXPECT_GT(s->table->coefficients.head<3>().dot(plane.head<3>()), std::cos(kNormalToleranceRad));
  EXPECT_NEAR(s->table->coefficients[3], plane[3], kOffsetToleranceM);
  EXPECT_GT(s->table->inliers, 100'000);
  ASSERT_EQ(s->clusters.size(), 2u);
  for (int k = 1; k <= 2; ++k) {
    const std::vector<int> box = PixelsOf(truth, k);
    const int c = BestCluster(*s, box);
    ASSERT_GE(c, 0) << "box " << k;
    EXPECT_GE(Iou(s->clusters[c], box), kMinBoxIou) << "box " << k;
  }
  ASSERT_EQ(s->labels.size(), frame.pixel_count());
  for (std::size_t k = 0; k < s->clusters.size(); ++k)
    for (int i : s->clusters[k]) ASSERT_EQ(s->labels[i], k + 1);
  std::size_t labelled = 0;
  for (std::uint16_t l : s->labels) labelled += l != 0;
  EXPECT_EQ(labelled, s->clusters[0].size() + s->clusters[1].size());
  EXPECT_GE(s->clusters[0].size(), s->clusters[1].size());  // largest first
}

// Touching boxes are one Euclidean cluster; refinement splits them along the
// concave creases where they meet.
TEST(SegmenterTest, TouchingBoxesAreSplitByRefinement) {
  const SyntheticTable scene = TwoTouchingBoxes();
  std::vector<int> truth;
  const Frame frame = scene.Render(&truth);
  SegmenterOptions plain;
  plain.refine = false;
  Result<Segmentation> merged = Segmenter(plain).Segment(frame);
  ASSERT_TRUE(merged.ok()) << merged.status();
  ASSERT_EQ(merged->clusters.size(), 1u);

  Result<Segmentation> refined = Segmenter(SegmenterOptions{}).Segment(frame);
  ASSERT_TRUE(refined.ok()) << refined.status();
  ASSERT_EQ(refined->clusters.size(), 2u);
  const int tall = BestCluster(*refined, PixelsOf(truth, 1)), low = BestCluster(*refined, PixelsOf(truth, 2));
  EXPECT_NE(tall, low);
  EXPECT_GE(Iou(refined->clusters[tall], PixelsOf(truth, 1)), kMinBoxIou);
  EXPECT_GE(Iou(refined->clusters[low], PixelsOf(truth, 2)), kMinBoxIou);
}

// A box alone is never split: its own edges are convex.
TEST(SegmenterTest, RefinementKeepsASingleBoxWhole) {
  SyntheticTable scene;
  scene.boxes.push_back(SyntheticBox{{0.0f, 0.8f}, {0.20f, 0.12f, 0.15f}, 0.5f, 0.0f, {200, 40, 40}});
  std::vector<int> truth;
  const Frame frame = scene.Render(&truth);
  Result<Segmentation> s = Segmenter(SegmenterOptions{}).Segment(frame);
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->clusters.size(), 1u);
  EXPECT_GE(Iou(s->clusters[0], PixelsOf(truth, 1)), kMinBoxIou);
}

// Full resolution and 2x decimation find the same objects.
TEST(SegmenterTest, FullResolutionAndDecimationAgree) {
  const Frame frame = TwoTouchingBoxes().Render();
  SegmenterOptions full;
  full.decimation = 1;
  Result<Segmentation> a = Segmenter(full).Segment(frame);
  Result<Segmentation> b = Segmenter(SegmenterOptions{}).Segment(frame);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->clusters.size(), b->clusters.size());
  for (const std::vector<int>& cluster : a->clusters)
    EXPECT_GE(Iou(cluster, b->clusters[BestCluster(*b, cluster)]), kDecimationAgreementIou);
}

// Regression, issue 4, 2026-12-14: PCL's OrganizedConnectedComponentSegmentation
// resize()s the label cloud it is given and trusts every label to start
// invalid, so a Segmenter that reused its label buffers crashed or merged
// clusters on its second frame. A reused Segmenter must give exactly what a
// fresh one gives.
TEST(SegmenterTest, ReusedSegmenterGivesWhatAFreshOneGives) {
  const Frame first = TwoSeparateBoxes().Render(), second = TwoTouchingBoxes().Render();
  Segmenter reused(SegmenterOptions{});
  ASSERT_TRUE(reused.Segment(first).ok());
  ASSERT_TRUE(reused.Segment(second).ok());
  Result<Segmentation> again = reused.Segment(first);
  Result<Segmentation> fresh = Segmenter(SegmenterOptions{}).Segment(first);
  ASSERT_TRUE(again.ok() && fresh.ok());
  EXPECT_EQ(again->clusters, fresh->clusters);
  EXPECT_EQ(again->labels, fresh->labels);
}

// Regression, issue 4, 2026-12-14: PCL's OrganizedMultiPlaneSegmentation
// returns plane normals with the sign of rounding noise (its viewpoint test
// is identically zero). Seen from below, the table's normal must still point
// to the camera, so that heights above it are positive.
TEST(SegmenterTest, TableNormalPointsToTheCamera) {
  for (float pitch : {30.0f, 45.0f, 60.0f}) {
    SyntheticTable scene = TwoSeparateBoxes();
    scene.pitch_deg = pitch;
    Result<Segmentation> s = Segmenter(SegmenterOptions{}).Segment(scene.Render());
    ASSERT_TRUE(s.ok()) << s.status();
    ASSERT_TRUE(s->table.has_value());
    EXPECT_GT(s->table->coefficients[3], 0.0f) << "pitch " << pitch;
    EXPECT_NEAR(s->table->coefficients.head<3>().norm(), 1.0f, 1e-5f);
    EXPECT_EQ(s->clusters.size(), 2u) << "pitch " << pitch;
  }
}

// Pins the PCL 1.13 defect (issue 4, 2026-12-14): EuclideanClusterComparator
// links two points only when BOTH labels are IN its "exclude" set. If PCL is
// fixed, this test fails: then the baseline's relabelling must be revisited.
TEST(EuclideanClusterComparatorTest, Pcl113LinksOnlyExcludedLabels) {
  // A 4x1 organized row: two "plane" points (label 1), two "object" points
  // (label 2), all 1 mm apart.
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>(4, 1);
  auto labels = std::make_shared<pcl::PointCloud<pcl::Label>>(4, 1);
  for (int i = 0; i < 4; ++i) {
    (*cloud)[i] = pcl::PointXYZ(0.001f * i, 0.0f, 1.0f);
    (*labels)[i].label = i < 2 ? 1 : 2;
  }
  pcl::EuclideanClusterComparator<pcl::PointXYZ, pcl::Label> comparator;
  comparator.setInputCloud(cloud);
  comparator.setLabels(labels);
  comparator.setDistanceThreshold(0.01f, false);
  // Documented meaning: exclude the plane (label 1), cluster the object.
  comparator.setExcludeLabels(std::make_shared<std::set<std::uint32_t>>(std::set<std::uint32_t>{1}));
  EXPECT_TRUE(comparator.compare(0, 1)) << "PCL fixed? plane points are no longer linked";
  EXPECT_FALSE(comparator.compare(2, 3)) << "PCL fixed? object points are now linked";
  // The baseline's workaround: pass the labels to KEEP.
  comparator.setExcludeLabels(std::make_shared<std::set<std::uint32_t>>(std::set<std::uint32_t>{2}));
  EXPECT_FALSE(comparator.compare(0, 1));
  EXPECT_TRUE(comparator.compare(2, 3));
}

// With the workaround the stock-PCL baseline finds the two boxes and not the
// table; without it, it would return the table plane and no box.
TEST(BaselineSegmenterTest, FindsTheBoxesNotTheTable) {
  const SyntheticTable scene = TwoSeparateBoxes();
  std::vector<int> truth;
  const Frame frame = scene.Render(&truth);
  for (BaselineNormals normals : {BaselineNormals::kCovarianceMatrix, BaselineNormals::kAverage3dGradient}) {
    Result<Segmentation> s = BaselineSegmenter(BaselineOptions{normals}).Segment(frame);
    ASSERT_TRUE(s.ok()) << s.status();
    ASSERT_TRUE(s->table.has_value());
    EXPECT_GT(s->table->coefficients[3], 0.0f);
    ASSERT_EQ(s->clusters.size(), 2u);
    for (int k = 1; k <= 2; ++k) {
      const std::vector<int> box = PixelsOf(truth, k);
      EXPECT_GE(Iou(s->clusters[BestCluster(*s, box)], box), kMinBoxIou) << "box " << k;
    }
  }
}

// Our chain does not use the comparator's labels at all (it hides what must
// not be clustered as NaN): no cluster contains a table pixel.
TEST(SegmenterTest, NoClusterContainsTablePixels) {
  std::vector<int> truth;
  const Frame frame = TwoSeparateBoxes().Render(&truth);
  Result<Segmentation> s = Segmenter(SegmenterOptions{}).Segment(frame);
  ASSERT_TRUE(s.ok());
  for (const std::vector<int>& cluster : s->clusters)
    for (int i : cluster) ASSERT_NE(truth[i], 0) << "pixel " << i;
}

TEST(SegmenterTest, UnorganizedFrameIsInvalidArgument) {
  Frame frame;  // width = height = 0, as an external detector's frame
  frame.detections.push_back(Detection{});
  Result<Segmentation> s = Segmenter(SegmenterOptions{}).Segment(frame);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.status().message(), "segmentation needs an organized frame (width x height pixels); this one has 0x0");

  Frame short_frame = Frame::Organized(64, 48, Intrinsics{});
  short_frame.points.pop_back();
  s = Segmenter(SegmenterOptions{}).Segment(short_frame);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.status().message(), "the frame is 64x48 but has 3071 points and 3072 colours");
}

// No plane (nothing but NaN) is not an error: no table, no clusters.
TEST(SegmenterTest, NoPlaneIsOkWithNothingFound) {
  const Frame empty = Frame::Organized(640, 480, Intrinsics{});
  Result<Segmentation> s = Segmenter(SegmenterOptions{}).Segment(empty);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_FALSE(s->table.has_value());
  EXPECT_TRUE(s->clusters.empty());
  EXPECT_EQ(s->labels, std::vector<std::uint16_t>(empty.pixel_count(), 0));
}

TEST(SegmenterTest, BadOptionsThrowWithTheValue) {
  SegmenterOptions o;
  o.decimation = 0;
  try {
    Segmenter segmenter(o);
    FAIL() << "no throw";
  } catch (const ProgrammerError& e) {
    EXPECT_NE(std::string(e.what()).find("o.decimation >= 1"), std::string::npos) << e.what();
  }
  o = SegmenterOptions{};
  o.min_height_above_table_m = 0.5f;
  o.max_height_above_table_m = 0.1f;
  EXPECT_THROW(Segmenter{o}, ProgrammerError);
}

}  // namespace
}  // namespace anchoring::perception
