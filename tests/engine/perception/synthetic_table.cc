#include "synthetic_table.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace anchoring::perception::testing {

namespace {

constexpr float kPi = 3.14159265358979f;

// Rows: the camera's x (right), y (down) and z (forward) axes in the table frame.
Eigen::Matrix3f CameraRotation(float pitch_deg) {
  const float p = pitch_deg * kPi / 180.0f;
  Eigen::Matrix3f r;
  r.row(0) = Eigen::Vector3f(1, 0, 0);
  r.row(1) = Eigen::Vector3f(0, -std::sin(p), -std::cos(p));
  r.row(2) = Eigen::Vector3f(0, std::cos(p), -std::sin(p));
  return r;
}

// Slab test of the ray o + t d against an axis-aligned box; the entry t, or
// infinity when it misses.
float HitBox(const Eigen::Vector3f& o, const Eigen::Vector3f& d, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  float t0 = 0.0f, t1 = std::numeric_limits<float>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-9f) {
      if (o[a] < lo[a] || o[a] > hi[a]) return std::numeric_limits<float>::infinity();
      continue;
    }
    float near = (lo[a] - o[a]) / d[a], far = (hi[a] - o[a]) / d[a];
    if (near > far) std::swap(near, far);
    t0 = std::max(t0, near);
    t1 = std::min(t1, far);
    if (t0 > t1) return std::numeric_limits<float>::infinity();
  }
  return t0 > 0.0f ? t0 : std::numeric_limits<float>::infinity();
}

}  // namespace

Eigen::Vector3f SyntheticTable::ToCamera(const Eigen::Vector3f& table_point) const {
  return CameraRotation(pitch_deg) * (table_point - Eigen::Vector3f(0, 0, camera_height_m));
}

Eigen::Vector4f SyntheticTable::Plane() const {
  const Eigen::Vector3f n = CameraRotation(pitch_deg) * Eigen::Vector3f::UnitZ();
  return Eigen::Vector4f(n.x(), n.y(), n.z(), camera_height_m);
}

Frame SyntheticTable::Render(std::vector<int>* labels) const {
  Frame frame = Frame::Organized(width, height, intrinsics);
  if (labels) labels->assign(frame.pixel_count(), 0);
  const Eigen::Matrix3f r = CameraRotation(pitch_deg);
  const Eigen::Vector3f origin(0, 0, camera_height_m);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const Eigen::Vector3f ray_camera(static_cast<float>((u - intrinsics.cx) / intrinsics.fx),
                                       static_cast<float>((v - intrinsics.cy) / intrinsics.fy), 1.0f);
      const Eigen::Vector3f ray = r.transpose() * ray_camera;
      float best = std::numeric_limits<float>::infinity();
      int label = -1;
      Rgb8 colour;
      if (ray.z() < 0) {
        const float t = -origin.z() / ray.z();
        const Eigen::Vector3f hit = origin + t * ray;
        if (std::abs(hit.x() - table_center.x()) <= table_half_size.x() &&
            std::abs(hit.y() - table_center.y()) <= table_half_size.y()) {
          best = t;
          label = 0;
          colour = table_colour;
        }
      }
      for (std::size_t k = 0; k < boxes.size(); ++k) {
        const SyntheticBox& b = boxes[k];
        // Into the box's own frame: centred on its footprint, turned by -yaw.
        const Eigen::Matrix3f unturn = Eigen::AngleAxisf(-b.yaw, Eigen::Vector3f::UnitZ()).toRotationMatrix();
        const Eigen::Vector3f o = unturn * (origin - Eigen::Vector3f(b.center.x(), b.center.y(), 0));
        const Eigen::Vector3f d = unturn * ray;
        const Eigen::Vector3f half(0.5f * b.size.x(), 0.5f * b.size.y(), 0);
        const float t = HitBox(o, d, Eigen::Vector3f(-half.x(), -half.y(), b.base),
                               Eigen::Vector3f(half.x(), half.y(), b.base + b.size.z()));
        if (t < best) {
          best = t;
          label = static_cast<int>(k) + 1;
          colour = b.colour;
        }
      }
      if (label < 0) continue;
      const std::size_t i = static_cast<std::size_t>(v) * width + u;
      frame.points[i] = best * ray_camera;
      frame.colors[i] = colour;
      if (labels) (*labels)[i] = label;
    }
  }
  return frame;
}

std::vector<int> PixelsOf(const std::vector<int>& labels, int k) {
  std::vector<int> pixels;
  for (std::size_t i = 0; i < labels.size(); ++i)
    if (labels[i] == k) pixels.push_back(static_cast<int>(i));
  return pixels;
}

double Iou(const std::vector<int>& a, const std::vector<int>& b) {
  std::vector<int> common;
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(common));
  const double uni = static_cast<double>(a.size() + b.size() - common.size());
  return uni == 0 ? 0.0 : common.size() / uni;
}

}  // namespace anchoring::perception::testing
