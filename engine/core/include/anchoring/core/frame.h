// Frame: one observation from a FrameSource, the input of the whole pipeline.
//
// An organized RGB-D frame carries one 3D point and one colour per pixel,
// row-major, in the camera frame (x right, y down, z forward, metres), with
// NaN coordinates where the sensor gave no depth. A frame from an external
// detector carries 3D boxes instead of pixels (width = height = 0).
// Value type; moved, not shared, between the source and perception.
#ifndef ANCHORING_CORE_FRAME_H_
#define ANCHORING_CORE_FRAME_H_

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "anchoring/core/time.h"

namespace anchoring {

struct FrameTruth;  // ground_truth.h

/// Pinhole intrinsics in pixels. Defaults are the Asus Xtion / Kinect v1
/// factory values that OpenNI reports at 640x480.
struct Intrinsics {
  double fx = 525.0;
  double fy = 525.0;
  double cx = 319.5;
  double cy = 239.5;
};

struct Rgb8 {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb8&) const = default;
};

/// An axis-aligned 3D box, as external detectors report them (metres).
struct AlignedBox3 {
  Eigen::Vector3f min = Eigen::Vector3f::Zero();
  Eigen::Vector3f max = Eigen::Vector3f::Zero();
  Eigen::Vector3f center() const { return 0.5f * (min + max); }
  Eigen::Vector3f extents() const { return max - min; }
};

/// One object reported by an external detector.
struct Detection {
  std::string category;     // e.g. "bowl"
  float score = 1.0f;       // the detector's confidence in [0, 1]
  AlignedBox3 box;          // camera frame
  std::string source_name;  // the detector's own instance name, e.g. "bowl_1"; kept for evaluation only
};

constexpr int kDefaultFrameWidth = 640;
constexpr int kDefaultFrameHeight = 480;

struct Frame {
  std::uint64_t sequence = 0;  // 0-based position in the source's stream
  Time stamp{};                // when the frame was captured (see FrameSource for playback)
  int width = 0;
  int height = 0;
  Intrinsics intrinsics;
  std::vector<Eigen::Vector3f> points;  // width * height, row-major; NaN = no depth
  std::vector<Rgb8> colors;             // width * height, row-major
  std::vector<Detection> detections;    // from an external detector; empty for RGB-D
  std::shared_ptr<const FrameTruth> truth;  // set by the simulator only (ground_truth.h)
  /// The first frame of a scene that does not continue the one before: the
  /// simulator's next scenario, a recording played again from its start.
  /// Nothing seen before is where it was, so perception drops its tracks and
  /// action recognition its motion history (an anchor found elsewhere has not
  /// moved there). False for every frame of a live camera.
  bool new_scene = false;

  bool organized() const { return width > 0 && height > 0; }
  std::size_t pixel_count() const { return static_cast<std::size_t>(width) * height; }
  const Eigen::Vector3f& point(int u, int v) const { return points[static_cast<std::size_t>(v) * width + u]; }
  const Rgb8& color(int u, int v) const { return colors[static_cast<std::size_t>(v) * width + u]; }
  /// Depth (z) in metres at pixel (u, v), NaN when there is none.
  float depth(int u, int v) const { return point(u, v).z(); }
  /// How many pixels have a finite depth.
  std::size_t valid_point_count() const;

  /// Allocates width*height NaN points and black pixels.
  static Frame Organized(int width, int height, const Intrinsics& intrinsics);
  /// Back-projects a depth image (metres, 0 or NaN = none) through the intrinsics
  /// into points, the way OpenNI builds its organized clouds.
  static Frame FromDepth(int width, int height, const Intrinsics& intrinsics, const std::vector<float>& depth_m,
                         std::vector<Rgb8> colors);
};

}  // namespace anchoring

#endif  // ANCHORING_CORE_FRAME_H_
