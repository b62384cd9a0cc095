// Turns a --source specification into a FrameSource.
//
//   sim[:SCENARIO,...]     the simulated kitchen (pour, stir, put, grate, slice; all by default),
//                          endlessly, seeds from `sim_seed` on
//   pcd:PATH[,PATH...]     organized .pcd files, or directories of them
//   images:DIR             TUM RGB-D or PCL TIFF image pairs
//   detections:DIR         KIT Bimanual Actions 3d_objects/frame_N.json
//   openni2[:DEVICE]       live Asus Xtion / Kinect ("" first device, "#2", or a URI)
#ifndef ANCHORING_PIPELINE_SOURCE_FACTORY_H_
#define ANCHORING_PIPELINE_SOURCE_FACTORY_H_

#include <cstdint>
#include <memory>
#include <string_view>

#include "anchoring/sensor/frame_source.h"
#include "anchoring/sensor/recorded_sources.h"

namespace anchoring::pipeline {

/// The source the spec names, not yet opened. kInvalidArgument (with detail
/// field "source") when the spec names no known kind, lacks its path, or
/// names an unknown scenario. For sim, options.fps is the frame rate and
/// options.intrinsics, when set, the camera's; sim_seed is the first round's seed.
Result<std::unique_ptr<sensor::FrameSource>> MakeFrameSource(std::string_view spec,
                                                             const sensor::RecordedSourceOptions& options,
                                                             std::uint64_t sim_seed = 1);

/// One line per kind, for --help.
const char* FrameSourceHelp();

}  // namespace anchoring::pipeline

#endif  // ANCHORING_PIPELINE_SOURCE_FACTORY_H_
