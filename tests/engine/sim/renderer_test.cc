#include "anchoring/sim/renderer.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstring>
#include <vector>

#include "anchoring/sim/scenario.h"
#include "anchoring/sim/sim_source.h"

namespace anchoring::sim {
namespace {

constexpr std::uint64_t kSeed = 7;

// Tolerances.
constexpr float kPlaneOffsetTolerance = 0.002f;      // m: the fitted table plane vs the configured height
constexpr float kPlaneNormalToleranceDeg = 0.2f;
constexpr double kNoiseStdTolerance = 0.20;          // relative: measured std vs the Nguyen model (the 20%)
constexpr double kMeanBiasTolerance = 0.1;           // of sigma
constexpr float kPixelTolerance = 1.0f;              // px: footprint edges vs the pinhole prediction
constexpr double kAreaTolerance = 0.04;              // relative: footprint area vs the pinhole prediction
constexpr float kDepthTolerance = 0.0015f;           // m: mean depth of a patch vs the geometry

Scene EmptyScene(const CameraOptions& camera, const TableOptions& table = {}) {
  Scene scene;
  scene.camera = camera;
  scene.table = table;
  return scene;
}

// A camera looking straight down from `height` at the table's origin.
CameraOptions DownwardCamera(float height) {
  CameraOptions camera;
  camera.height_above_table = height;
  camera.tilt_deg = 90.0f;
  camera.look_at = Eigen::Vector2f::Zero();
  return camera;
}

SceneObject Object(int id, const std::string& category, const Eigen::Vector3f& position, float yaw = 0.0f) {
  SceneObject object;
  object.id = id;
  object.shape = MakeShape(category).value();
  object.pose.position = position;
  object.pose.orientation = Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ());
  return object;
}

bool SameBits(const Frame& a, const Frame& b) {
  return a.points.size() == b.points.size() &&
         std::memcmp(a.points.data(), b.points.data(), a.points.size() * sizeof(Eigen::Vector3f)) == 0 &&
         a.colors == b.colors;
}

// The table as the default head camera sees it is a plane at the configured
// height: a least-squares plane through the points of the image's centre is
// `height` from the camera, with the table's normal, for 0.8, 1.0 and 1.2 m.
TEST(RendererTest, EmptyTablePlaneIsAtTheConfiguredHeight) {
  for (float height : {0.8f, 1.0f, 1.2f}) {
    SCOPED_TRACE(height);
    CameraOptions camera;
    camera.height_above_table = height;
    Renderer renderer;
    const Frame frame = renderer.Render(EmptyScene(camera), kSeed).frame;
    std::vector<Eigen::Vector3d> points;
    for (int v = 140; v < 340; ++v)
      for (int u = 170; u < 470; ++u)
        if (std::isfinite(frame.depth(u, v))) points.push_back(frame.point(u, v).cast<double>());
    ASSERT_GT(points.size(), 50000u);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : points) mean += p;
    mean /= static_cast<double>(points.size());
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
    for (const auto& p : points) covariance += (p - mean) * (p - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(covariance);
    Eigen::Vector3d normal = eigen.eigenvectors().col(0);  // smallest eigenvalue
    const Eigen::Vector3d expected = (CameraPose(camera).linear().transpose() * Eigen::Vector3f::UnitZ()).cast<double>();
    if (normal.dot(expected) < 0) normal = -normal;
    EXPECT_NEAR(std::fabs(normal.dot(mean)), height, kPlaneOffsetTolerance);
    EXPECT_LT(std::acos(std::min(1.0, normal.dot(expected))) * 180 / M_PI, kPlaneNormalToleranceDeg);
  }
}

// On a fronto-parallel plane at 1 m and at 2 m, depth errors have the
// standard deviation of Nguyen, Izadi and Lovell's axial model within 20%,
// no bias, and 1 mm steps.
TEST(RendererTest, DepthNoiseMatchesTheModelAtOneAndTwoMetres) {
  TableOptions big_table;
  big_table.x_min = big_table.y_min = -2.0f;
  big_table.x_max = big_table.y_max = 2.0f;
  for (float height : {1.0f, 2.0f}) {
    SCOPED_TRACE(height);
    Renderer renderer;
    const Frame frame = renderer.Render(EmptyScene(DownwardCamera(height), big_table), kSeed).frame;
    double sum = 0, sum_sq = 0;
    int n = 0, off_grid = 0;
    for (int v = 140; v < 340; ++v) {
      for (int u = 220; u < 420; ++u) {
        const float z = frame.depth(u, v);
        ASSERT_TRUE(std::isfinite(z));
        const double error = z - height;
        sum += error, sum_sq += error * error, ++n;
        const double steps = z * 1000.0;
        off_grid += std::fabs(steps - std::round(steps)) > 1e-3;
      }
    }
    const double mean = sum / n, std_dev = std::sqrt(sum_sq / n - mean * mean);
    const double model = AxialNoiseSigma(height);
    std::printf("depth noise at %.1f m: measured %.3f mm, model %.3f mm\n", height, std_dev * 1e3, model * 1e3);
    EXPECT_NEAR(std_dev / model, 1.0, kNoiseStdTolerance);
    EXPECT_LT(std::fabs(mean), kMeanBiasTolerance * model);
    EXPECT_EQ(off_grid, 0);
  }
}

// The model's numbers themselves (the formula).
TEST(RendererTest, AxialSigmaIsNguyensFormula) {
  EXPECT_NEAR(AxialNoiseSigma(1.0f), 0.0012 + 0.0019 * 0.36, 1e-7);
  EXPECT_NEAR(AxialNoiseSigma(2.0f), 0.0012 + 0.0019 * 2.56, 1e-7);
  EXPECT_GT(AxialNoiseSigma(1.0f, 1.0f, true), AxialNoiseSigma(1.0f));  // oblique surfaces are noisier
}

// A coffee mug (9.5 cm tall, 4.1 cm radius) straight below the camera covers
// the disc that the pinhole model predicts for its rim, its bottom and rim
// have the predicted depths, and its truth is where it stands.
TEST(RendererTest, MugCoversThePixelsAndDepthsThePinholePredicts) {
  constexpr float kHeight = 1.0f, kRadius = 0.041f, kInner = 0.037f, kTall = 0.095f, kBase = 0.008f;
  Scene scene = EmptyScene(DownwardCamera(kHeight));
  scene.objects.push_back(Object(1, "coffee_mug", Eigen::Vector3f::Zero()));  // handle towards +x (image right)
  Renderer renderer;
  const RenderedFrame rendered = renderer.Render(scene, kSeed);
  const Frame& frame = rendered.frame;
  const Intrinsics& k = frame.intrinsics;

  // The rim (nearest, so widest) projects to radius fx r / (h - 0.095).
  const double rim_px = k.fx * kRadius / (kHeight - kTall);
  int v_min = frame.height, v_max = -1, u_min = frame.width, left_half = 0;
  for (int v = 0; v < frame.height; ++v) {
    for (int u = 0; u < frame.width; ++u) {
      if (rendered.truth.labels[static_cast<std::size_t>(v) * frame.width + u] != 1) continue;
      v_min = std::min(v_min, v), v_max = std::max(v_max, v), u_min = std::min(u_min, u);
      if (u < k.cx) ++left_half;
    }
  }
  EXPECT_NEAR(v_min, k.cy - rim_px, kPixelTolerance + 0.5);
  EXPECT_NEAR(v_max, k.cy + rim_px, kPixelTolerance + 0.5);
  EXPECT_NEAR(u_min, k.cx - rim_px, kPixelTolerance + 0.5);
  EXPECT_NEAR(left_half / (0.5 * M_PI * rim_px * rim_px), 1.0, kAreaTolerance);  // the half without the handle

  // Depths: the inside bottom at h - 0.008 is seen within fx r_in / (h - 0.008)
  // of the centre; the rim at h - 0.095 between the inner and outer radii.
  const double bottom_px = k.fx * kInner / (kHeight - kBase) - 2;
  const double inner_rim_px = k.fx * kInner / (kHeight - kTall);
  double bottom_sum = 0, rim_sum = 0;
  int bottom_n = 0, rim_n = 0;
  for (int v = 0; v < frame.height; ++v) {
    for (int u = 0; u < frame.width; ++u) {
      const double r = std::hypot(u - k.cx, v - k.cy);
      const float z = frame.depth(u, v);
      if (!std::isfinite(z) || u > k.cx) continue;
      if (r < bottom_px) bottom_sum += z, ++bottom_n;
      if (r > inner_rim_px + 0.7 && r < rim_px - 0.7) rim_sum += z, ++rim_n;
    }
  }
  ASSERT_GT(bottom_n, 300);
  ASSERT_GT(rim_n, 20);
  EXPECT_NEAR(bottom_sum / bottom_n, kHeight - kBase, kDepthTolerance);
  EXPECT_NEAR(rim_sum / rim_n, kHeight - kTall, 2 * kDepthTolerance);

  // Truth: nothing hides it, and its centroid is the centre of its bounds.
  ASSERT_EQ(rendered.truth.objects.size(), 1u);
  const ObjectTruth& truth = rendered.truth.objects[0];
  EXPECT_EQ(truth.category, "coffee_mug");
  EXPECT_EQ(truth.visible_pixels, truth.projected_pixels);
  EXPECT_GT(truth.visible_pixels, 1500);
  const Eigen::Vector3f center = scene.objects[0].shape.center();
  EXPECT_NEAR(truth.position_table.z(), kTall / 2, 1e-5);
  EXPECT_NEAR(truth.position_camera.z(), kHeight - center.z(), 1e-5);
  EXPECT_NEAR(truth.position_camera.x(), center.x(), 1e-5);
  EXPECT_NEAR(truth.box.extents.z(), kTall, 1e-5);
}

// Every depth lies on its pixel's ray: the noise moves points along the ray only.
TEST(RendererTest, PointsStayOnTheirPixelRays) {
  const Scenario scenario = Scenario::Make("stir", kSeed).value();
  Renderer renderer;
  const Frame frame = RenderScenarioFrame(scenario, 150, 30.0, renderer);
  const Intrinsics& k = frame.intrinsics;
  double worst = 0;
  for (int v = 0; v < frame.height; v += 3) {
    for (int u = 0; u < frame.width; u += 3) {
      const Eigen::Vector3f& p = frame.point(u, v);
      if (!std::isfinite(p.z())) continue;
      worst = std::max({worst, std::fabs(k.fx * p.x() / p.z() + k.cx - u), std::fabs(k.fy * p.y() / p.z() + k.cy - v)});
    }
  }
  EXPECT_LT(worst, 1e-3);
}

// The same scene and seed give the same frame bit for bit; another seed gives other noise.
TEST(RendererTest, OneSeedGivesIdenticalFrames) {
  const Scenario scenario = Scenario::Make("pour", kSeed).value();
  const Scene scene = scenario.SceneAt(4.0);
  Renderer first, second;
  const RenderedFrame a = first.Render(scene, 1234), b = second.Render(scene, 1234), c = first.Render(scene, 1235);
  EXPECT_TRUE(SameBits(a.frame, b.frame));
  EXPECT_EQ(a.truth.labels, b.truth.labels);
  EXPECT_FALSE(SameBits(a.frame, c.frame));
  EXPECT_EQ(a.truth.labels, c.truth.labels);  // noise never changes what is where
}

// Culling is exact: the brute-force renderer (bench baseline) draws the same frame.
TEST(RendererTest, CullingChangesNoPixel) {
  const Scenario scenario = Scenario::Make("slice", kSeed).value();
  const Scene scene = scenario.SceneAt(scenario.action_window().start + 0.5);
  RendererOptions brute_force;
  brute_force.cull = false;
  Renderer culled, brute(brute_force);
  const RenderedFrame a = culled.Render(scene, 99), b = brute.Render(scene, 99);
  EXPECT_TRUE(SameBits(a.frame, b.frame));
  EXPECT_EQ(a.truth.labels, b.truth.labels);
  for (std::size_t i = 0; i < a.truth.objects.size(); ++i)
    EXPECT_EQ(a.truth.objects[i].projected_pixels, b.truth.objects[i].projected_pixels);
}

// Structured light fails on glass: a beer bottle loses much more depth than a
// matte mug beside it, and edges lose more than surfaces.
TEST(RendererTest, GlassAndEdgesLoseDepth) {
  Scene scene = EmptyScene(CameraOptions{});
  scene.objects.push_back(Object(1, "beer_bottle", Eigen::Vector3f(-0.08f, 0.05f, 0.0f)));
  scene.objects.push_back(Object(2, "cheese", Eigen::Vector3f(0.10f, 0.05f, 0.0f)));
  Renderer renderer;
  const RenderedFrame rendered = renderer.Render(scene, kSeed);
  const Frame& frame = rendered.frame;
  auto label = [&](int u, int v) { return rendered.truth.labels[static_cast<std::size_t>(v) * frame.width + u]; };
  int missing[3] = {0, 0, 0}, total[3] = {0, 0, 0}, edge_missing = 0, edge_total = 0;
  for (int v = 1; v + 1 < frame.height; ++v) {
    for (int u = 1; u + 1 < frame.width; ++u) {
      const int l = label(u, v);
      if (l == 0) continue;
      const bool lost = !std::isfinite(frame.depth(u, v));
      const bool edge = label(u - 1, v) != l || label(u + 1, v) != l || label(u, v - 1) != l || label(u, v + 1) != l;
      if (edge) {
        edge_missing += lost, ++edge_total;
      } else {
        missing[l] += lost, ++total[l];
      }
    }
  }
  ASSERT_GT(total[1], 300);
  ASSERT_GT(total[2], 300);
  const double bottle = static_cast<double>(missing[1]) / total[1], cheese = static_cast<double>(missing[2]) / total[2];
  EXPECT_GT(bottle, 0.25);
  EXPECT_LT(cheese, 0.02);
  EXPECT_GT(static_cast<double>(edge_missing) / edge_total, 0.2);
}

}  // namespace
}  // namespace anchoring::sim
