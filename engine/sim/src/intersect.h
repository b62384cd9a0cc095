// Ray casting against the analytic primitives of scene.h, in a shape's frame.
//
// Rays are o + t d with d not normalized: the renderer passes each pixel's ray
// with a unit z in the camera frame, so t is the depth along the optical axis
// in every frame it is rotated into. A primitive is prepared once per frame
// (PreparedPrimitive); IntersectShape() then answers one ray in a few dozen
// flops per primitive, rejecting primitives whose bounding sphere the ray
// misses when `cull` is set.
//
// Solids are intersected as spans [t0, t1] (inside the solid between entry
// and exit), so that a carving primitive can subtract its span from its
// parent's (interval CSG, Roth, "Ray casting for modeling solids", CGIP 1982).
// Free functions on value types; thread-safe.
#ifndef ANCHORING_SIM_SRC_INTERSECT_H_
#define ANCHORING_SIM_SRC_INTERSECT_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "anchoring/sim/scene.h"

namespace anchoring::sim {

/// Hits nearer than this (metres of depth) are ignored: the camera is never inside a solid.
constexpr float kNearestHit = 0.05f;

struct PreparedPrimitive {
  PrimitiveKind kind = PrimitiveKind::kBox;
  bool carve = false;         // subtracts from the previous primitive
  bool carved = false;        // the next primitive subtracts from this one
  std::uint8_t material = 0;
  Eigen::Vector3f center = Eigen::Vector3f::Zero();    // box/ellipsoid centre, frustum bottom centre, capsule end a
  Eigen::Vector3f extent = Eigen::Vector3f::Zero();    // box half extents, ellipsoid 1 / semi-axes, capsule b - a
  float r0 = 0, slope = 0, height = 0;                 // frustum: r(z) = r0 + slope z, z in [0, height]
  float radius = 0, axis_sq = 0;                       // capsule radius, |b - a|^2
  Eigen::Vector3f sphere_center = Eigen::Vector3f::Zero();
  float sphere_radius_sq = 0;
};

PreparedPrimitive Prepare(const Primitive& primitive);
std::vector<PreparedPrimitive> Prepare(const std::vector<Primitive>& primitives);

/// The nearest surface of the shape that the ray enters beyond kNearestHit.
/// On a hit: true, the depth t, the outward unit-free normal (not normalized)
/// and the index of the primitive whose material the surface has.
bool IntersectShape(const std::vector<PreparedPrimitive>& primitives, const Eigen::Vector3f& o,
                    const Eigen::Vector3f& d, bool cull, float* t, Eigen::Vector3f* normal, int* primitive);

/// The span in which the ray is inside an axis-aligned box (slab method);
/// normals at entry and exit point outward.
bool BoxSpan(const Eigen::Vector3f& center, const Eigen::Vector3f& half, const Eigen::Vector3f& o,
             const Eigen::Vector3f& d, float* t0, float* t1, Eigen::Vector3f* n0, Eigen::Vector3f* n1);

}  // namespace anchoring::sim

#endif  // ANCHORING_SIM_SRC_INTERSECT_H_
