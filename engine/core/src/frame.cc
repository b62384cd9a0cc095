#include "anchoring/core/frame.h"

#include <limits>

#include "anchoring/core/status.h"

namespace anchoring {

std::size_t Frame::valid_point_count() const {
  std::size_t n = 0;
  for (const auto& p : points) n += std::isfinite(p.z()) ? 1 : 0;
  return n;
}

Frame Frame::Organized(int width, int height, const Intrinsics& intrinsics) {
  ANCHORING_THROW_UNLESS(width > 0 && height > 0, width, height);
  Frame frame;
  frame.width = width;
  frame.height = height;
  frame.intrinsics = intrinsics;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  frame.points.assign(frame.pixel_count(), Eigen::Vector3f(nan, nan, nan));
  frame.colors.assign(frame.pixel_count(), Rgb8{});
  return frame;
}

Frame Frame::FromDepth(int width, int height, const Intrinsics& k, const std::vector<float>& depth_m,
                       std::vector<Rgb8> colors) {
  ANCHORING_THROW_UNLESS(depth_m.size() == static_cast<std::size_t>(width) * height, depth_m.size(), width, height);
  ANCHORING_THROW_UNLESS(colors.size() == depth_m.size(), colors.size(), depth_m.size());
  Frame frame = Organized(width, height, k);
  frame.colors = std::move(colors);
  const float inv_fx = static_cast<float>(1.0 / k.fx), inv_fy = static_cast<float>(1.0 / k.fy);
  const float cx = static_cast<float>(k.cx), cy = static_cast<float>(k.cy);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * width + u;
      const float z = depth_m[i];
      if (!(z > 0.0f) || !std::isfinite(z)) continue;
      frame.points[i] = Eigen::Vector3f((u - cx) * z * inv_fx, (v - cy) * z * inv_fy, z);
    }
  }
  return frame;
}

}  // namespace anchoring
