// Turns a --source specification into a FrameSource.
//
//   pcd:PATH[,PATH...]     organized .pcd files, or directories of them
//   images:DIR             TUM RGB-D or PCL TIFF image pairs
//   detections:DIR         KIT Bimanual Actions 3d_objects/frame_N.json
//   openni2[:DEVICE]       live Asus Xtion / Kinect ("" first device, "#2", or a URI)
#ifndef ANCHORING_PIPELINE_SOURCE_FACTORY_H_
#define ANCHORING_PIPELINE_SOURCE_FACTORY_H_

#include <memory>
#include <string_view>

#include "anchoring/sensor/frame_source.h"
#include "anchoring/sensor/recorded_sources.h"

namespace anchoring::pipeline {

/// The source the spec names, not yet opened. kInvalidArgument (with detail
/// field "source") when the spec names no known kind or lacks its path.
Result<std::unique_ptr<sensor::FrameSource>> MakeFrameSource(std::string_view spec,
                                                             const sensor::RecordedSourceOptions& options);

/// One line per kind, for --help.
const char* FrameSourceHelp();

}  // namespace anchoring::pipeline

#endif  // ANCHORING_PIPELINE_SOURCE_FACTORY_H_
