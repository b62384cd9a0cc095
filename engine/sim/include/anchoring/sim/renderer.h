// Renderer: draws a Scene as an organized RGB-D Frame with the faults of a
// structured-light sensor (Asus Xtion / Kinect v1), plus its ground truth.
//
// Inputs:  a Scene (camera, table, objects, hand and arm) and a noise seed.
// Outputs: a Frame (points on each pixel's ray, colours) and a FrameTruth
//          (per-pixel labels; each object's pose, box and pixel counts).
//
// Geometry is analytic ray casting (one ray per pixel through the pinhole
// centre) against the primitives and the table slab, floor and wall, with a
// z-buffer. Each object is only ray-tested inside the screen rectangle that
// its bounding sphere projects to, and each primitive only where the ray
// passes its bounding sphere; RendererOptions::cull turns both off (the brute
// force baseline of `anchord bench sim`). Culling never changes a pixel.
//
// Depth faults, in this order (see renderer.cc for each choice):
//  - no return beyond [min_range, max_range] or at grazing incidence;
//  - the projector's shadow: a band of missing depth beside each foreground
//    edge, as wide as the IR projector-camera baseline makes it;
//  - edge dropout: pixels on a depth discontinuity lose depth at random;
//  - glass loses depth where it faces the camera (the middle of a bottle),
//    metal where it mirrors the projector back;
//  - axial noise along the ray, Nguyen, Izadi and Lovell, "Modeling Kinect
//    sensor noise for improved 3D reconstruction and tracking" (3DIMPVT 2012),
//    eq. for sigma_z: 0.0012 + 0.0019 (z - 0.4)^2 m (+ their incidence term);
//  - quantisation of z to 1 mm, the unit of OpenNI's uint16 depth. A real
//    Kinect's steps are coarser (1/8-pixel disparity steps, about 3 mm at 1 m and
//    1 cm at 2 m), but they are already part of the noise Nguyen et al.
//    measured, so the steps are kept fine: the total noise then matches the
//    model (1 mm steps add under 2% at 1 m). Lateral noise is not modelled.
// Colour is Lambertian shading (one directional light plus ambient), a
// procedural texture per material, a highlight on glossy surfaces, and
// per-pixel Gaussian noise.
//
// Deterministic: Render(scene, seed) is a pure function of its arguments (all
// noise from a seeded xoshiro256**; one thread), bit for bit.
// Not thread-safe: a Renderer keeps scratch buffers; use one per thread.
#ifndef ANCHORING_SIM_RENDERER_H_
#define ANCHORING_SIM_RENDERER_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "anchoring/core/frame.h"
#include "anchoring/core/ground_truth.h"
#include "anchoring/sim/scene.h"

namespace anchoring::sim {

/// The sensor's faults. Every probability is per pixel, in [0, 1].
struct NoiseOptions {
  bool depth_noise = true;               // axial Gaussian noise
  bool incidence_term = true;            // Nguyen et al.'s extra noise at oblique incidence
  float quantization = 0.001f;           // metres per depth step; 0 = none
  float min_range = 0.5f;                // metres: no depth nearer than this
  float max_range = 4.0f;                // ... or farther than this
  float grazing_limit_deg = 80.0f;       // no depth beyond this angle of incidence
  float projector_baseline = 0.075f;     // metres, IR projector to IR camera (+x); 0 = no shadows
  float edge_threshold = 0.02f;          // a neighbour this much nearer or farther (times z) makes an edge
  float edge_dropout_far = 0.6f;         // loss on the far side of an edge
  float edge_dropout_near = 0.25f;       // loss on the near side (the object's rim)
  float glass_dropout = 0.9f;            // loss on glass facing the camera
  float glass_facing_cos = 0.55f;        // "facing": |cos(incidence)| above this
  float metal_dropout = 0.7f;            // loss on metal mirroring the projector
  float metal_mirror_cos = 0.93f;
  float color_sigma = 3.0f;              // 8-bit levels, per channel
};

/// The axial depth noise (metres, one standard deviation) at depth z and angle
/// of incidence theta (radians): Nguyen, Izadi and Lovell (2012),
/// sigma_z = 0.0012 + 0.0019 (z - 0.4)^2 [+ 0.0001 / sqrt(z) * theta^2 / (pi/2 - theta)^2],
/// the incidence term only when `incidence_term`; theta is clamped to 70°,
/// where the model's fit ends.
float AxialNoiseSigma(float z, float theta = 0.0f, bool incidence_term = false);

struct RendererOptions {
  NoiseOptions noise;
  bool cull = true;  // screen-rectangle and bounding-sphere culling; off = brute force
  Eigen::Vector3f light_direction = Eigen::Vector3f(-0.3f, -0.5f, 1.0f);  // table frame, towards the light
  float ambient = 0.38f;
};

/// A rendered frame and its truth. frame.truth is left empty: the caller
/// adds the scenario fields and shares the truth (SimSource does).
struct RenderedFrame {
  Frame frame;
  FrameTruth truth;
};

/// Each object's pose, centroid (the centre of its shape's bounds), and 3D
/// box, without rendering: visible_pixels and projected_pixels stay 0.
/// The box is table-aligned and turned by the object's yaw (the heading of
/// whichever of its axes lies flattest), in the camera frame.
std::vector<ObjectTruth> ObjectTruths(const Scene& scene);

class Renderer {
 public:
  explicit Renderer(RendererOptions options = {});
  ~Renderer();
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;

  /// Renders `scene`; every random draw comes from noise_seed. Throws
  /// ProgrammerError for an invalid camera or more than 250 things to draw.
  RenderedFrame Render(const Scene& scene, std::uint64_t noise_seed);

  const RendererOptions& options() const { return options_; }

 private:
  struct Background;  // renderer.cc
  // The table, floor and wall seen from one camera: their depth, noiseless
  // colour and noise level per pixel, recomputed only when the camera or the
  // table change (the camera of a scenario never moves).
  void UpdateBackground(const Scene& scene);

  RendererOptions options_;
  std::unique_ptr<Background> background_;
  // Scratch buffers, one entry per pixel, reused between frames.
  std::vector<float> depth_;             // clean z-buffer (depth along the optical axis)
  std::vector<std::uint8_t> item_;       // what the pixel shows: 0 nothing, 1 table, 2 floor, 3 wall, 4+ objects
  std::vector<std::uint8_t> primitive_;  // which primitive of the item (material lookup)
  std::vector<Eigen::Vector3f> normal_;  // surface normal in the item's frame
  std::vector<std::uint8_t> shadow_;     // 1 where the projector's shadow falls
};

}  // namespace anchoring::sim

#endif  // ANCHORING_SIM_RENDERER_H_
