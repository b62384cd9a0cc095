#include "anchoring/perception/description.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

namespace anchoring::perception {

namespace {

constexpr float kPi = 3.14159265358979f;
constexpr float kFootprintBinM = 0.002f;  // see HullCandidates
constexpr float kMaxFootprintBins = 512.0f;

// HSV of an 8-bit colour: hue in [0, 360), saturation and value in [0, 1].
int HistogramBin(const Rgb8& c) {
  const int max = std::max({c.r, c.g, c.b}), min = std::min({c.r, c.g, c.b});
  const float value = max / 255.0f;
  const float saturation = max == 0 ? 0.0f : static_cast<float>(max - min) / max;
  float hue = 0.0f;
  if (max != min) {
    const float delta = static_cast<float>(max - min);
    if (max == c.r) hue = 60.0f * std::fmod((c.g - c.b) / delta + 6.0f, 6.0f);
    else if (max == c.g) hue = 60.0f * ((c.b - c.r) / delta + 2.0f);
    else hue = 60.0f * ((c.r - c.g) / delta + 4.0f);
  }
  const int h = std::min(kHueBins - 1, static_cast<int>(hue / (360.0f / kHueBins)));
  const int s = std::min(kSaturationBins - 1, static_cast<int>(saturation * kSaturationBins));
  const int v = std::min(kValueBins - 1, static_cast<int>(value * kValueBins));
  return (h * kSaturationBins + s) * kValueBins + v;
}

// The eight corners' projection, clipped to the image.
ImageBox ProjectBox(const OrientedBox3& box, const TableFrame& table, const Frame& frame) {
  const Eigen::Vector3f long_axis = std::cos(box.yaw) * table.x_axis + std::sin(box.yaw) * table.y_axis;
  const Eigen::Vector3f short_axis = table.normal.cross(long_axis);
  float u_min = std::numeric_limits<float>::max(), v_min = u_min;
  float u_max = std::numeric_limits<float>::lowest(), v_max = u_max;
  bool any = false;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3f p = box.center + ((corner & 1) ? 0.5f : -0.5f) * box.extents.x() * long_axis +
                              ((corner & 2) ? 0.5f : -0.5f) * box.extents.y() * short_axis +
                              ((corner & 4) ? 0.5f : -0.5f) * box.extents.z() * table.normal;
    if (!(p.z() > 1e-3f)) continue;  // behind (or at) the camera
    const float u = static_cast<float>(frame.intrinsics.fx * p.x() / p.z() + frame.intrinsics.cx);
    const float v = static_cast<float>(frame.intrinsics.fy * p.y() / p.z() + frame.intrinsics.cy);
    u_min = std::min(u_min, u);
    u_max = std::max(u_max, u);
    v_min = std::min(v_min, v);
    v_max = std::max(v_max, v);
    any = true;
  }
  if (!any) return ImageBox{};
  // Pixel (u, v) covers [u - 0.5, u + 0.5); keep every pixel the projection touches.
  const int x0 = std::max(0, static_cast<int>(std::floor(u_min + 0.5f)));
  const int y0 = std::max(0, static_cast<int>(std::floor(v_min + 0.5f)));
  const int x1 = std::min(frame.width - 1, static_cast<int>(std::floor(u_max + 0.5f)));
  const int y1 = std::min(frame.height - 1, static_cast<int>(std::floor(v_max + 0.5f)));
  if (x1 < x0 || y1 < y0) return ImageBox{};
  return ImageBox{x0, y0, x1 - x0 + 1, y1 - y0 + 1};
}

// The points of `footprint` that can be corners of its convex hull, up to
// kFootprintBinM: per strip of that width along each axis, the two extreme
// points across it. A hull corner is extreme in its strip, or within one
// strip's width of a point that is, so the hull of these few hundred points
// differs from the true hull by at most kFootprintBinM, and minAreaRect no
// longer sorts ten thousand points per cluster.
std::vector<cv::Point2f> HullCandidates(const std::vector<cv::Point2f>& footprint) {
  if (footprint.size() < 64) return footprint;
  cv::Point2f lo = footprint.front(), hi = footprint.front();
  for (const cv::Point2f& p : footprint) {
    lo.x = std::min(lo.x, p.x), lo.y = std::min(lo.y, p.y);
    hi.x = std::max(hi.x, p.x), hi.y = std::max(hi.y, p.y);
  }
  const float bin = std::max(kFootprintBinM, std::max(hi.x - lo.x, hi.y - lo.y) / kMaxFootprintBins);
  const int nx = static_cast<int>((hi.x - lo.x) / bin) + 1, ny = static_cast<int>((hi.y - lo.y) / bin) + 1;
  constexpr int kNone = -1;
  // Per strip: index of the point with the smallest and the largest coordinate across it.
  std::vector<int> row_min(ny, kNone), row_max(ny, kNone), col_min(nx, kNone), col_max(nx, kNone);
  for (int i = 0; i < static_cast<int>(footprint.size()); ++i) {
    const cv::Point2f& p = footprint[i];
    const int r = static_cast<int>((p.y - lo.y) / bin), c = static_cast<int>((p.x - lo.x) / bin);
    if (row_min[r] == kNone || p.x < footprint[row_min[r]].x) row_min[r] = i;
    if (row_max[r] == kNone || p.x > footprint[row_max[r]].x) row_max[r] = i;
    if (col_min[c] == kNone || p.y < footprint[col_min[c]].y) col_min[c] = i;
    if (col_max[c] == kNone || p.y > footprint[col_max[c]].y) col_max[c] = i;
  }
  std::vector<cv::Point2f> candidates;
  for (const std::vector<int>* extremes : {&row_min, &row_max, &col_min, &col_max})
    for (int i : *extremes)
      if (i != kNone) candidates.push_back(footprint[i]);
  return candidates;
}

Percept DescribeCluster(const Frame& frame, const std::vector<int>& cluster, const TableFrame& table) {
  Percept percept;
  percept.point_count = static_cast<int>(cluster.size());
  if (cluster.empty()) return percept;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::vector<cv::Point2f> footprint;
  footprint.reserve(cluster.size());
  float h_min = std::numeric_limits<float>::max(), h_max = std::numeric_limits<float>::lowest();
  for (int i : cluster) {
    const Eigen::Vector3f& p = frame.points[static_cast<std::size_t>(i)];
    sum += p.cast<double>();
    const Eigen::Vector3f r = p - table.origin;
    footprint.emplace_back(r.dot(table.x_axis), r.dot(table.y_axis));
    const float h = r.dot(table.normal);
    h_min = std::min(h_min, h);
    h_max = std::max(h_max, h);
  }
  percept.position = (sum / static_cast<double>(cluster.size())).cast<float>();

  // The smallest rectangle around the footprint (rotating calipers over its
  // convex hull, Toussaint 1983). Its long side gives the yaw.
  const cv::RotatedRect rect = cv::minAreaRect(HullCandidates(footprint));
  cv::Point2f corners[4];
  rect.points(corners);
  const cv::Point2f side_a = corners[1] - corners[0], side_b = corners[2] - corners[1];
  const float len_a = std::hypot(side_a.x, side_a.y), len_b = std::hypot(side_b.x, side_b.y);
  const cv::Point2f long_side = len_a >= len_b ? side_a : side_b;
  float yaw = std::atan2(long_side.y, long_side.x);
  if (yaw >= kPi / 2) yaw -= kPi;  // a rectangle is the same turned by pi
  if (yaw < -kPi / 2) yaw += kPi;
  const float bottom = h_min <= kRestingOnTableM ? 0.0f : h_min;
  percept.box.extents = Eigen::Vector3f(std::max(len_a, len_b), std::min(len_a, len_b), h_max - bottom);
  percept.box.yaw = yaw;
  percept.box.bottom = bottom;
  percept.box.center = table.origin + rect.center.x * table.x_axis + rect.center.y * table.y_axis +
                       0.5f * (bottom + h_max) * table.normal;
  percept.image_box = ProjectBox(percept.box, table, frame);
  return percept;
}

}  // namespace

TableFrame TableFrame::FromPlane(const Eigen::Vector4f& coefficients) {
  TableFrame t;
  const float norm = coefficients.head<3>().norm();
  ANCHORING_THROW_UNLESS(norm > 0, coefficients.transpose());
  t.normal = coefficients.head<3>() / norm;
  const float d = coefficients[3] / norm;
  t.origin = -d * t.normal;
  Eigen::Vector3f x = Eigen::Vector3f::UnitX() - t.normal.x() * t.normal;
  if (x.norm() < 1e-3f) x = Eigen::Vector3f::UnitZ() - t.normal.z() * t.normal;
  t.x_axis = x.normalized();
  t.y_axis = t.normal.cross(t.x_axis);
  return t;
}

std::vector<Percept> Describe(const Frame& frame, const Segmentation& segmentation) {
  const TableFrame table =
      TableFrame::FromPlane(segmentation.table ? segmentation.table->coefficients : Eigen::Vector4f(0, -1, 0, 0));
  std::vector<Percept> percepts;
  percepts.reserve(segmentation.clusters.size());
  for (std::size_t k = 0; k < segmentation.clusters.size(); ++k) {
    percepts.push_back(DescribeCluster(frame, segmentation.clusters[k], table));
    percepts.back().index = PerceptIndex(static_cast<std::uint32_t>(k));
  }
  return percepts;
}

ClusterAppearance DescribeAppearance(const Frame& frame, const std::vector<int>& cluster, const ImageBox& box) {
  ClusterAppearance a;
  const int x0 = std::clamp(box.x, 0, frame.width), y0 = std::clamp(box.y, 0, frame.height);
  const int x1 = std::clamp(box.x + box.width, 0, frame.width), y1 = std::clamp(box.y + box.height, 0, frame.height);
  a.crop_box = ImageBox{x0, y0, x1 - x0, y1 - y0};
  a.width = a.crop_box.width;
  a.height = a.crop_box.height;
  a.crop.reserve(static_cast<std::size_t>(a.width) * a.height);
  for (int v = y0; v < y1; ++v)
    for (int u = x0; u < x1; ++u) a.crop.push_back(frame.color(u, v));
  a.mask.assign(a.crop.size(), 0);
  a.histogram.assign(kHistogramBins, 0.0f);
  for (int i : cluster) {
    const int u = i % frame.width, v = i / frame.width;
    ++a.histogram[HistogramBin(frame.colors[static_cast<std::size_t>(i)])];
    if (u >= x0 && u < x1 && v >= y0 && v < y1) a.mask[static_cast<std::size_t>(v - y0) * a.width + (u - x0)] = 1;
  }
  if (!cluster.empty())
    for (float& bin : a.histogram) bin /= static_cast<float>(cluster.size());
  return a;
}

std::vector<ClusterAppearance> DescribeAppearances(const Frame& frame, const Segmentation& segmentation,
                                                   const std::vector<Percept>& percepts) {
  ANCHORING_THROW_UNLESS(percepts.size() == segmentation.clusters.size(), percepts.size(),
                         segmentation.clusters.size());
  std::vector<ClusterAppearance> appearances;
  appearances.reserve(percepts.size());
  for (std::size_t k = 0; k < percepts.size(); ++k)
    appearances.push_back(DescribeAppearance(frame, segmentation.clusters[k], percepts[k].image_box));
  return appearances;
}

}  // namespace anchoring::perception
