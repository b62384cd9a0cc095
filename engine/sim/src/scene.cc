#include <cmath>

#include "anchoring/sim/scene.h"

namespace anchoring::sim {

Eigen::Isometry3f Pose::ToIsometry() const {
  Eigen::Isometry3f t = Eigen::Isometry3f::Identity();
  t.linear() = orientation.toRotationMatrix();
  t.translation() = position;
  return t;
}

Primitive Primitive::Box(const Eigen::Vector3f& center, const Eigen::Vector3f& half_extents, int material) {
  ANCHORING_THROW_UNLESS((half_extents.array() > 0).all(), half_extents.transpose());
  Primitive p;
  p.kind = PrimitiveKind::kBox;
  p.center = center;
  p.half_extents = half_extents;
  p.material = static_cast<std::uint8_t>(material);
  return p;
}

Primitive Primitive::Frustum(const Eigen::Vector3f& bottom_center, float radius_bottom, float radius_top, float height,
                             int material) {
  ANCHORING_THROW_UNLESS(radius_bottom >= 0 && radius_top >= 0 && radius_bottom + radius_top > 0 && height > 0,
                         radius_bottom, radius_top, height);
  Primitive p;
  p.kind = PrimitiveKind::kFrustum;
  p.center = bottom_center;
  p.radius_bottom = radius_bottom;
  p.radius_top = radius_top;
  p.height = height;
  p.material = static_cast<std::uint8_t>(material);
  return p;
}

Primitive Primitive::Ellipsoid(const Eigen::Vector3f& center, const Eigen::Vector3f& semi_axes, int material) {
  ANCHORING_THROW_UNLESS((semi_axes.array() > 0).all(), semi_axes.transpose());
  Primitive p;
  p.kind = PrimitiveKind::kEllipsoid;
  p.center = center;
  p.half_extents = semi_axes;
  p.material = static_cast<std::uint8_t>(material);
  return p;
}

Primitive Primitive::Capsule(const Eigen::Vector3f& end0, const Eigen::Vector3f& end1, float radius, int material) {
  ANCHORING_THROW_UNLESS(radius > 0, radius);
  Primitive p;
  p.kind = PrimitiveKind::kCapsule;
  p.center = end0;
  p.end = end1;
  p.radius = radius;
  p.material = static_cast<std::uint8_t>(material);
  return p;
}

Primitive Primitive::Carving() const {
  ANCHORING_THROW_UNLESS(kind != PrimitiveKind::kCapsule, "a capsule cannot carve");
  Primitive p = *this;
  p.carve = true;
  return p;
}

Eigen::AlignedBox3f Primitive::Bounds() const {
  switch (kind) {
    case PrimitiveKind::kBox:
    case PrimitiveKind::kEllipsoid:
      return Eigen::AlignedBox3f(center - half_extents, center + half_extents);
    case PrimitiveKind::kFrustum: {
      const float r = std::max(radius_bottom, radius_top);
      return Eigen::AlignedBox3f(center - Eigen::Vector3f(r, r, 0), center + Eigen::Vector3f(r, r, height));
    }
    case PrimitiveKind::kCapsule: {
      const Eigen::Vector3f r = Eigen::Vector3f::Constant(radius);
      return Eigen::AlignedBox3f(center.cwiseMin(end) - r, center.cwiseMax(end) + r);
    }
  }
  return {};
}

void Shape::UpdateBounds() {
  bounds.setEmpty();
  for (const Primitive& p : primitives)
    if (!p.carve) bounds.extend(p.Bounds());
}

void CameraOptions::Validate() const {
  ANCHORING_THROW_UNLESS(width > 0 && height > 0 && width <= 8192 && height <= 8192, width, height);
  ANCHORING_THROW_UNLESS(intrinsics.fx > 0 && intrinsics.fy > 0, intrinsics.fx, intrinsics.fy);
  ANCHORING_THROW_UNLESS(height_above_table > 0.1f && height_above_table < 10.0f, height_above_table);
  ANCHORING_THROW_UNLESS(tilt_deg > 0.0f && tilt_deg <= 90.0f, tilt_deg);
}

Eigen::Isometry3f CameraPose(const CameraOptions& camera) {
  camera.Validate();
  const float tilt = camera.tilt_deg * static_cast<float>(M_PI) / 180.0f;
  const float c = std::cos(tilt), s = std::sin(tilt);
  // Columns: the camera's x (right), y (down) and z (forward) axes in the table
  // frame. z = (0, cos, -sin) looks along +y and down; x = table x; y = z × x.
  Eigen::Matrix3f r;
  r.col(0) = Eigen::Vector3f(1, 0, 0);
  r.col(1) = Eigen::Vector3f(0, -s, -c);
  r.col(2) = Eigen::Vector3f(0, c, -s);
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
  pose.linear() = r;
  // The optical axis meets the table top at look_at: the camera stands back by
  // height / tan(tilt) along -y (written with cos / sin so that 90° is exact).
  pose.translation() = Eigen::Vector3f(camera.look_at.x(), camera.look_at.y() - camera.height_above_table * c / s,
                                       camera.height_above_table);
  return pose;
}

}  // namespace anchoring::sim
