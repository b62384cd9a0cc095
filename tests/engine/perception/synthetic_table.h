// A synthetic organized RGB-D frame of boxes on a table, ray-cast exactly
// (no noise), for the perception tests. The table frame has x to the right,
// y away from the camera, z up, its origin under the camera; the camera sits
// camera_height_m above the origin and looks along +y, pitched down.
#ifndef ANCHORING_TESTS_ENGINE_PERCEPTION_SYNTHETIC_TABLE_H_
#define ANCHORING_TESTS_ENGINE_PERCEPTION_SYNTHETIC_TABLE_H_

#include <Eigen/Core>
#include <vector>

#include "anchoring/core/frame.h"

namespace anchoring::perception::testing {

/// A box standing on the table: its footprint centre, size and yaw (radians
/// about z, counter-clockwise seen from above), in the table frame.
struct SyntheticBox {
  Eigen::Vector2f center = Eigen::Vector2f::Zero();
  Eigen::Vector3f size = Eigen::Vector3f(0.1f, 0.1f, 0.1f);  // x, y, height
  float yaw = 0.0f;
  float base = 0.0f;  // height of its bottom face (0 = on the table)
  Rgb8 colour{200, 40, 40};
};

struct SyntheticTable {
  int width = 640, height = 480;
  Intrinsics intrinsics;
  float camera_height_m = 0.8f;
  float pitch_deg = 45.0f;  // below the horizon
  Eigen::Vector2f table_center = Eigen::Vector2f(0.0f, 0.8f);
  Eigen::Vector2f table_half_size = Eigen::Vector2f(0.6f, 0.5f);
  Rgb8 table_colour{180, 160, 120};
  std::vector<SyntheticBox> boxes;

  /// The frame; `labels` (if given) gets, per pixel, 0 for the table or
  /// nothing and k for boxes[k - 1].
  Frame Render(std::vector<int>* labels = nullptr) const;
  /// The table plane in the camera frame, n·p + d = 0, n pointing to the camera.
  Eigen::Vector4f Plane() const;
  /// A table-frame point in the camera frame.
  Eigen::Vector3f ToCamera(const Eigen::Vector3f& table_point) const;
};

/// Pixels (v * width + u) whose label is k.
std::vector<int> PixelsOf(const std::vector<int>& labels, int k);
/// |a ∩ b| / |a ∪ b| of two ascending pixel lists.
double Iou(const std::vector<int>& a, const std::vector<int>& b);

}  // namespace anchoring::perception::testing

#endif  // ANCHORING_TESTS_ENGINE_PERCEPTION_SYNTHETIC_TABLE_H_
