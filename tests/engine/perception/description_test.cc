// Description of a synthetic box of known size, yaw and place on the table:
// centroid, oriented box (extents, yaw, centre), its image box, and the
// appearance (crop, mask, colour histogram).
#include "anchoring/perception/description.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "synthetic_table.h"

namespace anchoring::perception {
namespace {

using testing::PixelsOf;
using testing::SyntheticBox;
using testing::SyntheticTable;

constexpr float kPi = 3.14159265358979f;
constexpr float kExtentToleranceM = 0.005f;  // a pixel at 1 m is ~2 mm; the footprint is seen from above
constexpr float kCenterToleranceM = 0.005f;
constexpr float kYawToleranceRad = 0.02f;
constexpr int kImageBoxTolerancePx = 2;
constexpr float kCentroidToleranceM = 1e-5f;

// `yaw` folded into [-pi/2, pi/2), the range Describe() reports.
float FoldYaw(float yaw) {
  while (yaw >= kPi / 2) yaw -= kPi;
  while (yaw < -kPi / 2) yaw += kPi;
  return yaw;
}

// One box (20 x 10 x 12 cm) on the table, and a Segmentation whose only
// cluster is exactly its pixels, so that Describe() is tested alone.
struct BoxScene {
  SyntheticTable table;
  Frame frame;
  Segmentation segmentation;
};

BoxScene MakeBoxScene(float yaw) {
  BoxScene s;
  s.table.boxes.push_back(SyntheticBox{{0.05f, 0.8f}, {0.20f, 0.10f, 0.12f}, yaw, 0.0f, {40, 60, 200}});
  std::vector<int> labels;
  s.frame = s.table.Render(&labels);
  s.segmentation.width = s.frame.width;
  s.segmentation.height = s.frame.height;
  s.segmentation.table = Plane{s.table.Plane(), 0};
  s.segmentation.clusters.push_back(PixelsOf(labels, 1));
  s.segmentation.labels.assign(labels.begin(), labels.end());
  return s;
}

// The true box's eight corners projected, as an image box clipped to the frame.
ImageBox TrueImageBox(const BoxScene& s) {
  const SyntheticBox& b = s.table.boxes[0];
  float u0 = 1e9f, u1 = -1e9f, v0 = 1e9f, v1 = -1e9f;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3f local(((corner & 1) ? 0.5f : -0.5f) * b.size.x(), ((corner & 2) ? 0.5f : -0.5f) * b.size.y(),
                                (corner & 4) ? b.size.z() : 0.0f);
    const Eigen::Vector3f table_point =
        Eigen::Vector3f(b.center.x(), b.center.y(), 0) + Eigen::AngleAxisf(b.yaw, Eigen::Vector3f::UnitZ()) * local;
    const Eigen::Vector3f p = s.table.ToCamera(table_point);
    const float u = static_cast<float>(s.frame.intrinsics.fx * p.x() / p.z() + s.frame.intrinsics.cx);
    const float v = static_cast<float>(s.frame.intrinsics.fy * p.y() / p.z() + s.frame.intrinsics.cy);
    u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
  }
  const int x0 = std::max(0, static_cast<int>(std::floor(u0 + 0.5f))), y0 = std::max(0, static_cast<int>(std::floor(v0 + 0.5f)));
  const int x1 = std::min(s.frame.width - 1, static_cast<int>(std::floor(u1 + 0.5f)));
  const int y1 = std::min(s.frame.height - 1, static_cast<int>(std::floor(v1 + 0.5f)));
  return ImageBox{x0, y0, x1 - x0 + 1, y1 - y0 + 1};
}

// Point count and centroid are those of the cluster's pixels.
TEST(DescribeTest, CentroidIsTheMeanOfTheClusterPoints) {
  const BoxScene s = MakeBoxScene(0.3f);
  const std::vector<Percept> percepts = Describe(s.frame, s.segmentation);
  ASSERT_EQ(percepts.size(), 1u);
  const std::vector<int>& cluster = s.segmentation.clusters[0];
  EXPECT_EQ(percepts[0].point_count, static_cast<int>(cluster.size()));
  EXPECT_EQ(percepts[0].index, PerceptIndex(0));
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int i : cluster) sum += s.frame.points[i].cast<double>();
  const Eigen::Vector3f mean = (sum / static_cast<double>(cluster.size())).cast<float>();
  EXPECT_LT((percepts[0].position - mean).norm(), kCentroidToleranceM);
  EXPECT_TRUE(percepts[0].categories.empty());
}

// The box is oriented to the table: long side first, its yaw about the table
// normal, height from the table; its centre is the true box's centre.
TEST(DescribeTest, BoxHasTheExtentsYawAndCentreOfTheTrueBox) {
  for (float yaw : {0.3f, -0.6f, 1.2f}) {
    const BoxScene s = MakeBoxScene(yaw);
    const Percept p = Describe(s.frame, s.segmentation).at(0);
    EXPECT_NEAR(p.box.extents.x(), 0.20f, kExtentToleranceM) << "yaw " << yaw;
    EXPECT_NEAR(p.box.extents.y(), 0.10f, kExtentToleranceM) << "yaw " << yaw;
    EXPECT_NEAR(p.box.extents.z(), 0.12f, kExtentToleranceM) << "yaw " << yaw;
    EXPECT_NEAR(p.box.yaw, FoldYaw(yaw), kYawToleranceRad) << "yaw " << yaw;
    const Eigen::Vector3f center = s.table.ToCamera(Eigen::Vector3f(0.05f, 0.8f, 0.06f));
    EXPECT_LT((p.box.center - center).norm(), kCenterToleranceM) << "yaw " << yaw;
  }
}

// A box whose long side is along the table's y axis (yaw pi/2 and 3pi/2
// alike) reports yaw -pi/2: the range is [-pi/2, pi/2).
TEST(DescribeTest, YawIsFoldedIntoHalfOpenRange) {
  const Percept p = Describe(MakeBoxScene(kPi / 2 - 0.05f).frame, MakeBoxScene(kPi / 2 - 0.05f).segmentation).at(0);
  EXPECT_GE(p.box.yaw, -kPi / 2);
  EXPECT_LT(p.box.yaw, kPi / 2);
  EXPECT_NEAR(p.box.yaw, kPi / 2 - 0.05f, kYawToleranceRad);
}

// The image box is the 3D box's projection, within a couple of pixels.
TEST(DescribeTest, ImageBoxIsTheProjectedBox) {
  const BoxScene s = MakeBoxScene(0.3f);
  const Percept p = Describe(s.frame, s.segmentation).at(0);
  const ImageBox truth = TrueImageBox(s);
  EXPECT_NEAR(p.image_box.x, truth.x, kImageBoxTolerancePx);
  EXPECT_NEAR(p.image_box.y, truth.y, kImageBoxTolerancePx);
  EXPECT_NEAR(p.image_box.width, truth.width, kImageBoxTolerancePx);
  EXPECT_NEAR(p.image_box.height, truth.height, kImageBoxTolerancePx);
  // Every pixel of the cluster lies inside it.
  for (int i : s.segmentation.clusters[0]) {
    const int u = i % s.frame.width, v = i / s.frame.width;
    ASSERT_TRUE(u >= p.image_box.x && u < p.image_box.x + p.image_box.width && v >= p.image_box.y &&
                v < p.image_box.y + p.image_box.height)
        << u << "," << v;
  }
}

// The crop is the image box's pixels, the mask marks the cluster, and a blue
// box's histogram is all in one blue bin.
TEST(DescribeAppearanceTest, CropMaskAndHistogram) {
  const BoxScene s = MakeBoxScene(0.3f);
  const std::vector<Percept> percepts = Describe(s.frame, s.segmentation);
  const std::vector<ClusterAppearance> looks = DescribeAppearances(s.frame, s.segmentation, percepts);
  ASSERT_EQ(looks.size(), 1u);
  const ClusterAppearance& a = looks[0];
  EXPECT_EQ(a.width, percepts[0].image_box.width);
  EXPECT_EQ(a.height, percepts[0].image_box.height);
  ASSERT_EQ(a.crop.size(), static_cast<std::size_t>(a.width) * a.height);
  EXPECT_EQ(a.crop[0], s.frame.color(a.crop_box.x, a.crop_box.y));
  EXPECT_EQ(std::accumulate(a.mask.begin(), a.mask.end(), 0), static_cast<int>(s.segmentation.clusters[0].size()));
  ASSERT_EQ(a.histogram.size(), static_cast<std::size_t>(kHistogramBins));
  EXPECT_NEAR(std::accumulate(a.histogram.begin(), a.histogram.end(), 0.0f), 1.0f, 1e-5f);
  // (40, 60, 200): hue 232.5 deg -> bin 5; saturation 0.8 -> 3; value 0.78 -> 3.
  EXPECT_FLOAT_EQ(a.histogram[(5 * kSaturationBins + 3) * kValueBins + 3], 1.0f);
}

// The table frame's axes are orthonormal, its normal the plane's, its x axis
// the camera's x axis projected on the plane.
TEST(TableFrameTest, FromPlane) {
  const Eigen::Vector4f plane = SyntheticTable{}.Plane();
  const TableFrame t = TableFrame::FromPlane(2.0f * plane);  // scale does not matter
  EXPECT_NEAR(t.normal.dot(plane.head<3>()), 1.0f, 1e-6f);
  EXPECT_NEAR(t.x_axis.dot(t.y_axis), 0.0f, 1e-6f);
  EXPECT_NEAR(t.x_axis.dot(t.normal), 0.0f, 1e-6f);
  EXPECT_NEAR(t.x_axis.x(), 1.0f, 1e-6f);
  EXPECT_NEAR(t.normal.dot(t.origin) + plane[3], 0.0f, 1e-6f);  // the origin is on the plane
  EXPECT_NEAR(t.x_axis.cross(t.y_axis).dot(t.normal), 1.0f, 1e-6f);  // right-handed
}

}  // namespace
}  // namespace anchoring::perception
