// Percepts from an external detector's 3D boxes (frames with detections and
// no pixels, e.g. the KIT Bimanual Actions 3d_objects source): the centre of
// each box is the position attribute, the detector's class and score are the
// category and its confidence. No segmentation, classification or tracking.
#ifndef ANCHORING_PERCEPTION_DETECTIONS_H_
#define ANCHORING_PERCEPTION_DETECTIONS_H_

#include "anchoring/core/frame.h"
#include "anchoring/core/percept.h"

namespace anchoring::perception {

/// One percept per detection, in the frame's order; box extents are the
/// detection's (axis-aligned, yaw 0). Categories are spelled as the
/// detector's class names with spaces turned into '_'.
PerceptSet PerceptsFromDetections(const Frame& frame);

}  // namespace anchoring::perception

#endif  // ANCHORING_PERCEPTION_DETECTIONS_H_
