// Procedural surface colour: cheap periodic and lattice-noise patterns,
// evaluated in the object's own frame so that a texture moves with its object.
// Accuracy does not matter here, speed does: FastSin is a parabola fit and
// ValueNoise a hashed lattice (Perlin, "An image synthesizer", SIGGRAPH 1985,
// in its value-noise form). Pure functions; thread-safe.
#ifndef ANCHORING_SIM_SRC_TEXTURE_H_
#define ANCHORING_SIM_SRC_TEXTURE_H_

#include <Eigen/Core>

#include "anchoring/sim/scene.h"

namespace anchoring::sim {

/// x - floor(x), without a libm call.
inline float Frac(float x) {
  const float f = x - static_cast<float>(static_cast<int>(x));
  return f < 0 ? f + 1.0f : f;
}

/// floor(x) as an int, without a libm call.
inline int FloorInt(float x) {
  const int i = static_cast<int>(x);
  return x < static_cast<float>(i) ? i - 1 : i;
}

/// sin(x) within about 0.001, for textures only: reduce to t in [-0.5, 0.5)
/// turns, then a parabola and one refinement (the classic "low-precision
/// sine" with Q = 0.225).
inline float FastSin(float x) {
  float t = x * 0.15915494f;
  t -= static_cast<float>(FloorInt(t + 0.5f));
  const float y = 8.0f * t - 16.0f * t * (t < 0 ? -t : t);
  return 0.225f * (y * (y < 0 ? -y : y) - y) + y;
}

/// Smooth noise in [0, 1] with features one unit apart.
float ValueNoise(const Eigen::Vector3f& p);

/// The albedo (sRGB in [0, 1]) of `material` at point p with normal n, both
/// in the object's frame.
Eigen::Vector3f Albedo(const Material& material, const Eigen::Vector3f& p, const Eigen::Vector3f& n);

}  // namespace anchoring::sim

#endif  // ANCHORING_SIM_SRC_TEXTURE_H_
