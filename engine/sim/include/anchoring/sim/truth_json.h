// Ground truth as JSON, one file per scenario (truth.json beside the frames),
// and the run-length encoding of its visible-pixel masks.
//
// Layout (all lengths metres, angles radians unless named _deg, times seconds
// of scenario time, quaternions [w, x, y, z]):
//
//   { "format": "anchord-sim-truth/1",
//     "scenario": "stir", "seed": 7, "action": "stir",
//     "objects_of_interest": [1, 2],
//     "action_window": {"start": 3.1, "end": 8.4},
//     "hold_window": {"start": 1.4, "end": 11.0},
//     "person_side": "far", "duration": 12.2, "fps": 30, "frame_count": 366,
//     "camera": {"width", "height", "fx", "fy", "cx", "cy", "height_above_table", "tilt_deg",
//                "look_at": [x, y], "pose_table": {"position": [x, y, z], "orientation": [w, x, y, z]}},
//     "noise": {...the NoiseOptions...},
//     "mask_encoding": "...the sentence below...",
//     "objects": [{"id", "category", "manipulated", "color": [r, g, b] (0-255, main material),
//                  "size": [x, y, z], "center_local": [x, y, z]}],
//     "occluder_label": 1000,
//     "frames": [{"sequence", "stamp", "file", "action_active",
//                 "objects": [{"id", "position_camera", "position_table", "orientation_table",
//                              "box": {"center", "extents", "yaw"},   (center in the camera frame)
//                              "visible_pixels", "projected_pixels", "mask"}],
//                 "occluder": {"visible_pixels", "mask"}}] }
//
// Mask encoding: {"box": [x, y, width, height], "counts": [n0, n1, n2, ...]}:
// the pixels inside the box, in row-major order, as alternating runs that
// start with pixels NOT in the mask (n0 may be 0), then pixels in the mask,
// and so on; the counts sum to width * height. An empty mask is
// {"box": [0, 0, 0, 0], "counts": []}. (COCO's uncompressed RLE, but
// row-major and cropped to the mask's bounding box.)
#ifndef ANCHORING_SIM_TRUTH_JSON_H_
#define ANCHORING_SIM_TRUTH_JSON_H_

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "anchoring/core/frame.h"
#include "anchoring/core/percept.h"
#include "anchoring/core/status.h"
#include "anchoring/sim/renderer.h"
#include "anchoring/sim/scenario.h"

namespace anchoring::sim {

/// One label's pixels, run-length encoded (see the file comment).
struct MaskRle {
  ImageBox box;             // all zero for an empty mask
  std::vector<int> counts;  // alternating outside / inside runs, row-major within box
};

/// The pixels of `labels` (row-major, width x height) equal to `label`.
MaskRle EncodeMask(const std::vector<std::uint16_t>& labels, int width, int height, std::uint16_t label);
/// Back to a width x height image of 0 and 1. Throws ProgrammerError if the
/// runs do not fill the box or the box leaves the image.
std::vector<std::uint8_t> DecodeMask(const MaskRle& mask, int width, int height);

/// Collects one scenario's frames and writes its truth.json.
/// Not thread-safe.
class TruthWriter {
 public:
  TruthWriter(const Scenario& scenario, double fps, const RendererOptions& renderer);
  ~TruthWriter();
  TruthWriter(const TruthWriter&) = delete;
  TruthWriter& operator=(const TruthWriter&) = delete;

  /// Adds a frame from RenderScenarioFrame (frame.truth must be set, else
  /// ProgrammerError). `file` is the frame's file name beside the JSON.
  void Add(const Frame& frame, const std::string& file);
  /// The document so far; indent < 0 for one line.
  std::string ToJson(int indent = -1) const;
  /// Writes the document to `path`. kFailedPrecondition when it cannot.
  Status Write(const std::filesystem::path& path) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace anchoring::sim

#endif  // ANCHORING_SIM_TRUTH_JSON_H_
