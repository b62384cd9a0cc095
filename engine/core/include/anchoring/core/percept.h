// Percept: what perception says about one object in one frame (paper §3.1),
// and PerceptSet, all of one frame's percepts. The input of anchoring.
// Value types.
#ifndef ANCHORING_CORE_PERCEPT_H_
#define ANCHORING_CORE_PERCEPT_H_

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "anchoring/core/frame.h"
#include "anchoring/core/ids.h"
#include "anchoring/core/time.h"

namespace anchoring {

/// One category with its probability, as a classifier gives it.
struct CategoryScore {
  std::string category;
  float probability = 0.0f;
};

/// A box in the image, in pixels (x, y of the top-left corner).
struct ImageBox {
  int x = 0, y = 0, width = 0, height = 0;
};

/// A 3D box oriented to the table: extents along the table's axes, turned by
/// yaw about the table normal.
struct OrientedBox3 {
  Eigen::Vector3f center = Eigen::Vector3f::Zero();
  Eigen::Vector3f extents = Eigen::Vector3f::Zero();
  float yaw = 0.0f;  // radians about the table normal
  float bottom = 0.0f;  // height of its lowest point above the table, metres; 0 when it rests on it
};

struct Percept {
  PerceptIndex index;               // position in its PerceptSet
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  // centroid, camera frame, metres: the position attribute
  OrientedBox3 box;
  ImageBox image_box;
  int point_count = 0;
  std::vector<CategoryScore> categories;  // most probable first; may be empty
  std::optional<TrackId> track;           // set when a tracker, not segmentation, measured the position

  /// The most probable category, or "unknown" when there is none.
  const std::string& top_category() const;
  float top_probability() const { return categories.empty() ? 0.0f : categories.front().probability; }
};

struct PerceptSet {
  std::uint64_t frame_sequence = 0;
  Time stamp{};
  std::vector<Percept> percepts;
  /// The trackers still following an object after this frame, whether or
  /// not they gave a percept in it (occluded, or in contact with another
  /// object). Anchoring does not re-acquire an anchor whose tracker is here
  /// for another percept: that tracker still holds the anchor's object.
  std::vector<TrackId> live_tracks;
  /// The table the percepts stand on, n . p + d = 0 in the camera frame with
  /// n pointing up (away from the table, towards the camera); empty when
  /// none was found or the source gives no points (external detections).
  std::optional<Eigen::Vector4f> table_plane;
  /// The frame was a new scene (Frame::new_scene): the trackers started
  /// again, and no percept continues a track of an earlier frame.
  bool new_scene = false;
};

}  // namespace anchoring

#endif  // ANCHORING_CORE_PERCEPT_H_
