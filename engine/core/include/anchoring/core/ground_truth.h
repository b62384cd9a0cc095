// Ground truth that a simulated frame carries, for tests and evaluations.
// Real sensors leave Frame::truth empty. Value types.
#ifndef ANCHORING_CORE_GROUND_TRUTH_H_
#define ANCHORING_CORE_GROUND_TRUTH_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "anchoring/core/percept.h"

namespace anchoring {

/// One object's true state in one frame.
struct ObjectTruth {
  int object_id = 0;       // stable within a scenario; also its value in FrameTruth::labels
  std::string category;    // e.g. "coffee_mug"
  Eigen::Vector3f position_camera = Eigen::Vector3f::Zero();  // centroid, camera frame, metres
  Eigen::Vector3f position_table = Eigen::Vector3f::Zero();   // centroid, table frame (z up, table top z = 0)
  Eigen::Quaternionf orientation_table = Eigen::Quaternionf::Identity();
  OrientedBox3 box;                 // camera frame
  int visible_pixels = 0;           // pixels where this object is the nearest surface
  int projected_pixels = 0;         // pixels it would cover with nothing in front of it
  bool manipulated = false;         // one of the scenario's two objects of interest
};

/// The truth of one frame.
struct FrameTruth {
  std::string scenario;             // e.g. "stir"
  std::uint64_t seed = 0;
  std::string action;               // the scenario's action label
  bool action_active = false;       // inside the scenario's action window
  std::vector<ObjectTruth> objects; // every object, visible or not
  /// Per pixel, row-major: 0 = table or background, object_id otherwise,
  /// kOccluderLabel for the hand and arm.
  std::vector<std::uint16_t> labels;
  static constexpr std::uint16_t kOccluderLabel = 1000;
};

}  // namespace anchoring

#endif  // ANCHORING_CORE_GROUND_TRUTH_H_
