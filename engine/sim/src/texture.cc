#include "texture.h"

#include <cmath>
#include <cstdint>

namespace anchoring::sim {

namespace {

using Eigen::Vector3f;

inline float LatticeValue(int x, int y, int z) {
  std::uint32_t h = static_cast<std::uint32_t>(x) * 0x8da6b343u ^ static_cast<std::uint32_t>(y) * 0xd8163841u ^
                    static_cast<std::uint32_t>(z) * 0xcb1ab31fu;
  h ^= h >> 15;
  h *= 0x2c1b3c6du;
  h ^= h >> 12;
  return static_cast<float>(h & 0xffffu) * (1.0f / 65535.0f);
}

inline float Smooth(float t) { return t * t * (3.0f - 2.0f * t); }

}  // namespace

float ValueNoise(const Vector3f& p) {
  const int x0 = FloorInt(p.x()), y0 = FloorInt(p.y()), z0 = FloorInt(p.z());
  const float fx = Smooth(p.x() - x0), fy = Smooth(p.y() - y0), fz = Smooth(p.z() - z0);
  auto lerp = [](float a, float b, float t) { return a + (b - a) * t; };
  const float x00 = lerp(LatticeValue(x0, y0, z0), LatticeValue(x0 + 1, y0, z0), fx);
  const float x10 = lerp(LatticeValue(x0, y0 + 1, z0), LatticeValue(x0 + 1, y0 + 1, z0), fx);
  const float x01 = lerp(LatticeValue(x0, y0, z0 + 1), LatticeValue(x0 + 1, y0, z0 + 1), fx);
  const float x11 = lerp(LatticeValue(x0, y0 + 1, z0 + 1), LatticeValue(x0 + 1, y0 + 1, z0 + 1), fx);
  return lerp(lerp(x00, x10, fy), lerp(x01, x11, fy), fz);
}

Vector3f Albedo(const Material& material, const Vector3f& p, const Vector3f& n) {
  const Vector3f& c = material.color;
  switch (material.texture) {
    case Texture::kPlain: return c;
    case Texture::kWoodGrain: {
      // Growth rings cut lengthwise: stripes across y, warped along x.
      const float warp = 2.2f * FastSin(p.x() * 9.0f + 3.0f * FastSin(p.y() * 23.0f));
      const float rings = FastSin(p.y() * 260.0f + p.z() * 150.0f + warp);
      const float streaks = FastSin(p.y() * 1900.0f + p.x() * 35.0f);
      return c * (0.88f + 0.10f * rings + 0.03f * streaks);
    }
    case Texture::kCitrusPeel: return c * (0.88f + 0.16f * ValueNoise(p * 650.0f));
    case Texture::kGraterHoles: {
      // Holes on the four side faces, 7 mm apart, rows staggered.
      const Vector3f a = n.cwiseAbs();
      if (a.z() >= a.x() && a.z() >= a.y()) return c;
      const float s = a.y() >= a.x() ? p.x() : p.y();
      const float row = p.z() / 0.007f;
      const float col = s / 0.007f + (FloorInt(row) & 1 ? 0.5f : 0.0f);
      const float dx = Frac(col) - 0.5f, dz = Frac(row) - 0.5f;
      return dx * dx + dz * dz < 0.07f ? Vector3f(c * 0.22f) : c;
    }
    case Texture::kCheese: {
      const float v = ValueNoise(p * 160.0f);
      return c * (v > 0.8f ? 0.82f : 0.97f + 0.03f * v);
    }
    case Texture::kLabel: {
      // A red band with a row of dark "letters" above it.
      if (std::fabs(p.z() - 0.04f) < 0.008f) return Vector3f(0.70f, 0.10f, 0.09f);
      if (std::fabs(p.z() - 0.058f) < 0.004f && Frac(std::atan2(p.y(), p.x()) * 3.0f) < 0.45f)
        return Vector3f(0.15f, 0.12f, 0.10f);
      return c;
    }
    case Texture::kTiles: {
      const float gx = Frac(p.x() / 0.30f), gy = Frac(p.y() / 0.30f);
      if (gx < 0.02f || gy < 0.02f) return c * 0.6f;
      return c * (0.94f + 0.06f * LatticeValue(FloorInt(p.x() / 0.30f), FloorInt(p.y() / 0.30f), 7));
    }
    case Texture::kPlaster: return c * (0.96f + 0.04f * FastSin(p.x() * 11.0f + 2.0f * FastSin(p.z() * 7.0f)));
    case Texture::kFabric:
      return c * (0.92f + 0.08f * FastSin(900.0f * (p.x() + p.y())) * FastSin(900.0f * (p.z() - p.y())));
  }
  return c;
}

}  // namespace anchoring::sim
