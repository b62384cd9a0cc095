// Real action segments for the action models: a KIT Bimanual Actions take
// (3d_objects detections plus its ground-truth segmentation, such as
// ../shared/data/trajectories/bimacs_zed), run through perception and
// anchoring as the daemon runs a detections source, cut into the ground
// truth's segments of actions the models know (stir, pour).
//
// A segment's pair: the object its hand holds (the one named by the hand's
// segment before it, e.g. "lift whisk_1") and the object the action is done
// to (named by the segment, e.g. "stir bowl_1"). Each is mapped to the anchor
// of its detection class with the most observations. Positions are about the
// daemon's fallback up axis (-y of the camera, engine.h), since detections
// carry no table plane; stamps are frame / fps.
#ifndef ANCHORING_PIPELINE_REAL_ACTIONS_H_
#define ANCHORING_PIPELINE_REAL_ACTIONS_H_

#include <filesystem>
#include <string>
#include <vector>

#include "anchoring/core/status.h"
#include "anchoring/learning/preprocess.h"

namespace anchoring::pipeline {

struct RealSegment {
  std::string action;            // one of ActionClasses(): "stir", "pour"
  std::string hand;              // "right_hand", "left_hand"
  int first_frame = 0, end_frame = 0;  // [first, end)
  std::string tool, target;      // the take's instance names: "whisk_1", "bowl_1"
  std::string anchor_a, anchor_b;  // their anchors: a = tool, b = target
  learning::Trajectory trajectory;
};

/// NotFound for a missing folder or file; DataLoss naming what is malformed.
/// fps: the take's frame rate (the KIT recordings: 30).
Result<std::vector<RealSegment>> BimacsActionSegments(const std::filesystem::path& objects_dir,
                                                     const std::filesystem::path& truth_json, double fps = 30.0);

}  // namespace anchoring::pipeline

#endif  // ANCHORING_PIPELINE_REAL_ACTIONS_H_
