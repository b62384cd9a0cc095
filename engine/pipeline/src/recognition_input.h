// What online action recognition sees of the anchor space: the active anchors
// updated by this frame, in the table frame (z up), as the action data set
// records them (action_dataset.h). Shared by the Engine and the evaluation.
#ifndef ANCHORING_PIPELINE_SRC_RECOGNITION_INPUT_H_
#define ANCHORING_PIPELINE_SRC_RECOGNITION_INPUT_H_

#include <vector>

#include "anchoring/anchors/anchor.h"
#include "anchoring/learning/recognizer.h"
#include "anchoring/perception/description.h"

namespace anchoring::pipeline {

/// A camera-frame point in the table frame (z up).
inline Eigen::Vector3f InTableFrame(const perception::TableFrame& table, const Eigen::Vector3f& p) {
  const Eigen::Vector3f d = p - table.origin;
  return Eigen::Vector3f(d.dot(table.x_axis), d.dot(table.y_axis), d.dot(table.normal));
}

inline std::vector<learning::ObjectPosition> RecognitionInput(const anchors::AnchorSet& set, Time stamp,
                                                              const perception::TableFrame& table) {
  std::vector<learning::ObjectPosition> objects;
  for (const anchors::Anchor& a : set.anchors) {
    if (a.state != anchors::AnchorState::kActive || a.last_seen != stamp) continue;
    objects.push_back({a.anchor_id.value(), a.category, InTableFrame(table, a.last_position())});
  }
  return objects;
}

}  // namespace anchoring::pipeline

#endif  // ANCHORING_PIPELINE_SRC_RECOGNITION_INPUT_H_
