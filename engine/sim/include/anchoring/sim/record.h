// Recording a scenario to disk: what `anchord simulate` does.
//
// DIR/frame_000000.pcd, frame_000001.pcd, ...: organized binary_compressed
// PCD files with fields x y z rgb label (pcl::PointXYZRGBL; label is the
// FrameTruth label of the pixel), NaN where there is no depth, readable by
// sensor::PcdSequenceSource; DIR/truth.json: the scenario's ground truth
// (truth_json.h). Stale frame_NNNNNN.pcd files beyond the frames written are
// removed so that DIR holds exactly one recording.
#ifndef ANCHORING_SIM_RECORD_H_
#define ANCHORING_SIM_RECORD_H_

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "anchoring/core/frame.h"
#include "anchoring/core/status.h"
#include "anchoring/sim/renderer.h"
#include "anchoring/sim/scenario.h"

namespace anchoring::sim {

struct RecordOptions {
  std::string scenario;              // pour, stir, put, grate or slice
  std::uint64_t seed = 1;
  std::filesystem::path out_dir;
  std::optional<int> max_frames;     // record only the first N frames
  double fps = 30.0;
  ScenarioOptions scenario_options;
  RendererOptions renderer;
};

struct RecordSummary {
  int frames = 0;
  double duration = 0;               // of the whole scenario, seconds
  std::filesystem::path truth_path;
};

/// Renders the scenario and writes it. kInvalidArgument (detail "field") for
/// an unknown scenario, max_frames < 1 or fps outside (0, 1000];
/// kFailedPrecondition when DIR cannot be created or a file cannot be written.
Result<RecordSummary> WriteScenario(const RecordOptions& options);

/// Writes one organized frame as binary_compressed PCD (x y z rgb label;
/// label from frame.truth, 0 without truth). kFailedPrecondition on failure.
Status WritePcd(const Frame& frame, const std::filesystem::path& path);

/// "frame_000042.pcd".
std::string FrameFileName(int frame_index);

}  // namespace anchoring::sim

#endif  // ANCHORING_SIM_RECORD_H_
