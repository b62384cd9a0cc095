#include "intersect.h"

#include <cmath>
#include <limits>

namespace anchoring::sim {

namespace {

using Eigen::Vector3f;
constexpr float kInf = std::numeric_limits<float>::infinity();

struct Span {
  float t0, t1;
  Vector3f n0, n1;
};

bool FrustumSpan(const PreparedPrimitive& p, const Vector3f& o, const Vector3f& d, Span* s) {
  const Vector3f q = o - p.center;
  // The slab 0 <= z <= height.
  float s0, s1;
  Vector3f ns0, ns1;
  if (std::fabs(d.z()) < 1e-12f) {
    if (q.z() < 0 || q.z() > p.height) return false;
    s0 = -kInf, s1 = kInf;
  } else {
    const float ta = -q.z() / d.z(), tb = (p.height - q.z()) / d.z();
    if (d.z() > 0) {
      s0 = ta, s1 = tb, ns0 = Vector3f(0, 0, -1), ns1 = Vector3f(0, 0, 1);
    } else {
      s0 = tb, s1 = ta, ns0 = Vector3f(0, 0, 1), ns1 = Vector3f(0, 0, -1);
    }
  }
  // The cone x^2 + y^2 <= r(z)^2, r(z) = r0 + slope z: f(t) = A t^2 + 2 B t + C <= 0.
  // Within the slab r(z) >= 0, so the cone's other nappe (beyond its apex) is
  // outside the slab and the inside is one interval.
  const float k = p.slope;
  const float rq = p.r0 + k * q.z();
  const float a = d.x() * d.x() + d.y() * d.y() - k * k * d.z() * d.z();
  const float b = q.x() * d.x() + q.y() * d.y() - k * d.z() * rq;
  const float c = q.x() * q.x() + q.y() * q.y() - rq * rq;
  float c0, c1;
  if (std::fabs(a) < 1e-9f * d.squaredNorm()) {
    if (std::fabs(b) < 1e-20f) {
      if (c > 0) return false;
      c0 = -kInf, c1 = kInf;
    } else if (b > 0) {
      c0 = -kInf, c1 = -c / (2 * b);
    } else {
      c0 = -c / (2 * b), c1 = kInf;
    }
  } else {
    const float disc = b * b - a * c;
    if (disc < 0) {
      if (a > 0) return false;
      c0 = -kInf, c1 = kInf;
    } else {
      const float sq = std::sqrt(disc);
      float lo = (-b - sq) / a, hi = (-b + sq) / a;
      if (lo > hi) std::swap(lo, hi);
      if (a > 0) {
        c0 = lo, c1 = hi;
      } else if (s0 <= lo) {  // inside outside [lo, hi]: take the piece that meets the slab first
        c0 = -kInf, c1 = lo;
      } else {
        c0 = hi, c1 = kInf;
      }
    }
  }
  s->t0 = std::max(s0, c0);
  s->t1 = std::min(s1, c1);
  if (!(s->t0 <= s->t1)) return false;
  auto side_normal = [&](float t) {
    const Vector3f x = q + t * d;
    return Vector3f(x.x(), x.y(), -k * (p.r0 + k * x.z()));
  };
  s->n0 = s0 >= c0 ? ns0 : side_normal(s->t0);
  s->n1 = s1 <= c1 ? ns1 : side_normal(s->t1);
  return true;
}

bool EllipsoidSpan(const PreparedPrimitive& p, const Vector3f& o, const Vector3f& d, Span* s) {
  const Vector3f q = (o - p.center).cwiseProduct(p.extent);
  const Vector3f e = d.cwiseProduct(p.extent);
  const float a = e.squaredNorm(), b = q.dot(e), c = q.squaredNorm() - 1.0f;
  const float disc = b * b - a * c;
  if (disc < 0) return false;
  const float sq = std::sqrt(disc);
  s->t0 = (-b - sq) / a;
  s->t1 = (-b + sq) / a;
  // The gradient of |(x - c) / semi|^2: (x - c) / semi^2.
  s->n0 = (q + s->t0 * e).cwiseProduct(p.extent);
  s->n1 = (q + s->t1 * e).cwiseProduct(p.extent);
  return true;
}

bool PrimitiveSpan(const PreparedPrimitive& p, const Vector3f& o, const Vector3f& d, Span* s) {
  switch (p.kind) {
    case PrimitiveKind::kBox: return BoxSpan(p.center, p.extent, o, d, &s->t0, &s->t1, &s->n0, &s->n1);
    case PrimitiveKind::kFrustum: return FrustumSpan(p, o, d, s);
    case PrimitiveKind::kEllipsoid: return EllipsoidSpan(p, o, d, s);
    case PrimitiveKind::kCapsule: break;
  }
  return false;
}

// Capsule entry after Quilez's capsule intersector (iquilezles.org, "ray-
// capsule intersection"), generalized to a ray direction that is not unit.
bool CapsuleEntry(const PreparedPrimitive& p, const Vector3f& o, const Vector3f& d, float* t, Vector3f* n) {
  const Vector3f& ba = p.extent;
  const Vector3f oa = o - p.center;
  const float baba = p.axis_sq, bard = ba.dot(d), baoa = ba.dot(oa), rdoa = d.dot(oa), oaoa = oa.squaredNorm(),
              dd = d.squaredNorm(), rr = p.radius * p.radius;
  const float a = baba * dd - bard * bard;
  const float b = baba * rdoa - baoa * bard;
  const float c = baba * oaoa - baoa * baoa - rr * baba;
  float y = 0;
  if (a > 1e-12f * baba * dd) {
    const float h = b * b - a * c;
    if (h < 0) return false;  // misses the infinite cylinder, hence the capsule
    const float tb = (-b - std::sqrt(h)) / a;
    y = baoa + tb * bard;
    if (y > 0 && y < baba) {
      *t = tb;
      *n = oa + tb * d - ba * (y / baba);
      return true;
    }
  } else {
    y = baoa;  // parallel to the axis: the nearer cap
    if (bard < 0) y = baba;
  }
  // One of the end spheres.
  const Vector3f oc = y <= 0 ? oa : Vector3f(oa - ba);
  const float b2 = d.dot(oc), c2 = oc.squaredNorm() - rr;
  const float h2 = b2 * b2 - dd * c2;
  if (h2 <= 0) return false;
  *t = (-b2 - std::sqrt(h2)) / dd;
  *n = oc + *t * d;
  return true;
}

bool SphereMissed(const PreparedPrimitive& p, const Vector3f& o, const Vector3f& d, float dd) {
  const Vector3f v = p.sphere_center - o;
  const float tca = v.dot(d);
  return v.squaredNorm() * dd - tca * tca > p.sphere_radius_sq * dd;
}

}  // namespace

bool BoxSpan(const Vector3f& center, const Vector3f& half, const Vector3f& o, const Vector3f& d, float* t0,
             float* t1, Vector3f* n0, Vector3f* n1) {
  float lo = -kInf, hi = kInf;
  int lo_axis = -1, hi_axis = -1;
  for (int i = 0; i < 3; ++i) {
    const float rel = o[i] - center[i];
    if (std::fabs(d[i]) < 1e-12f) {
      if (std::fabs(rel) > half[i]) return false;
      continue;
    }
    const float inv = 1.0f / d[i];
    float ta = (-half[i] - rel) * inv, tb = (half[i] - rel) * inv;
    if (ta > tb) std::swap(ta, tb);
    if (ta > lo) lo = ta, lo_axis = i;
    if (tb < hi) hi = tb, hi_axis = i;
    if (lo > hi) return false;
  }
  *t0 = lo;
  *t1 = hi;
  *n0 = Vector3f::Zero();
  *n1 = Vector3f::Zero();
  if (lo_axis >= 0) (*n0)[lo_axis] = d[lo_axis] > 0 ? -1.0f : 1.0f;
  if (hi_axis >= 0) (*n1)[hi_axis] = d[hi_axis] > 0 ? 1.0f : -1.0f;
  return true;
}

PreparedPrimitive Prepare(const Primitive& primitive) {
  PreparedPrimitive p;
  p.kind = primitive.kind;
  p.carve = primitive.carve;
  p.material = primitive.material;
  p.center = primitive.center;
  switch (primitive.kind) {
    case PrimitiveKind::kBox: p.extent = primitive.half_extents; break;
    case PrimitiveKind::kEllipsoid: p.extent = primitive.half_extents.cwiseInverse(); break;
    case PrimitiveKind::kFrustum:
      p.r0 = primitive.radius_bottom;
      p.slope = (primitive.radius_top - primitive.radius_bottom) / primitive.height;
      p.height = primitive.height;
      break;
    case PrimitiveKind::kCapsule:
      p.extent = primitive.end - primitive.center;
      p.radius = primitive.radius;
      p.axis_sq = std::max(p.extent.squaredNorm(), 1e-12f);
      break;
  }
  p.sphere_center = primitive.bound_center();
  const float r = primitive.bound_radius() * 1.001f + 1e-5f;  // a hair larger: culling must never cut a surface
  p.sphere_radius_sq = r * r;
  return p;
}

std::vector<PreparedPrimitive> Prepare(const std::vector<Primitive>& primitives) {
  std::vector<PreparedPrimitive> out;
  out.reserve(primitives.size());
  for (const Primitive& primitive : primitives) out.push_back(Prepare(primitive));
  for (std::size_t i = 0; i + 1 < out.size(); ++i) out[i].carved = out[i + 1].carve;
  return out;
}

bool IntersectShape(const std::vector<PreparedPrimitive>& primitives, const Vector3f& o, const Vector3f& d,
                    bool cull, float* t_out, Vector3f* n_out, int* primitive_out) {
  const float dd = d.squaredNorm();
  float best = kInf;
  const int count = static_cast<int>(primitives.size());
  for (int i = 0; i < count; ++i) {
    const PreparedPrimitive& p = primitives[i];
    if (p.carve) continue;  // handled with its parent below
    if (cull && SphereMissed(p, o, d, dd)) continue;
    float t;
    Vector3f n;
    if (p.kind == PrimitiveKind::kCapsule) {
      if (!CapsuleEntry(p, o, d, &t, &n)) continue;
    } else {
      Span solid;
      if (!PrimitiveSpan(p, o, d, &solid)) continue;
      t = solid.t0;
      n = solid.n0;
      Span hole;
      if (p.carved && PrimitiveSpan(primitives[i + 1], o, d, &hole) && hole.t0 < solid.t1 && hole.t1 > solid.t0 &&
          solid.t0 >= hole.t0) {
        // The ray enters the solid's span inside the hole: the first solid
        // point is where it leaves the hole, facing back into the hole.
        if (hole.t1 >= solid.t1) continue;
        t = hole.t1;
        n = -hole.n1;
      }
    }
    if (t > kNearestHit && t < best) {
      best = t;
      *n_out = n;
      *primitive_out = i;
    }
  }
  if (best == kInf) return false;
  *t_out = best;
  return true;
}

}  // namespace anchoring::sim
