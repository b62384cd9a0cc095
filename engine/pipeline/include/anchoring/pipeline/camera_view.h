// CameraView: the last frame's colour image with each anchor's 2D box, the
// dashboard's camera view (issue 9). The Engine makes one after each frame's
// anchoring and repairs and publishes it (Engine::camera()).
#ifndef ANCHORING_PIPELINE_CAMERA_VIEW_H_
#define ANCHORING_PIPELINE_CAMERA_VIEW_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "anchoring/anchors/anchor.h"
#include "anchoring/core/frame.h"
#include "anchoring/core/percept.h"

namespace anchoring::pipeline {

/// The last frame's colour image, with each anchor's 2D box in it: the
/// dashboard's camera view. Immutable once published, shared across threads.
struct CameraView {
  std::uint64_t frame = 0;  // frames_received after this frame
  Time stamp{};
  int width = 0;
  int height = 0;
  std::vector<Rgb8> pixels;  // row-major; empty when the source gives none (external detections)
  struct Box {
    AnchorId anchor_id;
    std::string category;  // the anchor's, after this frame
    ImageBox box;          // the bound percept's (Percept::image_box)
  };
  std::vector<Box> boxes;  // one per anchor observed in this frame, by anchor id
};

/// The view of one frame, after anchoring (`delta`, whose bindings say
/// which percept each observed anchor took) and the feedback's repairs
/// (their merges: a fragment's box shows under the anchor it joined,
/// through chains). One box per anchor of `anchors`, by id: its own
/// percept's, else its first merged fragment's. The pixels are moved out of
/// `frame`, which perception is done with. `frame` (the number) is left 0
/// for the caller.
std::shared_ptr<CameraView> MakeCameraView(Frame& frame, const PerceptSet& percepts, const anchors::AnchorDelta& delta,
                                           const std::vector<anchors::AnchorDelta>& repairs,
                                           const anchors::AnchorSet& anchors);

}  // namespace anchoring::pipeline

#endif  // ANCHORING_PIPELINE_CAMERA_VIEW_H_
