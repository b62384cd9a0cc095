#include "anchoring/pipeline/source_factory.h"

#include <algorithm>
#include <filesystem>
#include <vector>

#include "anchoring/sim/sim_source.h"

namespace anchoring::pipeline {

namespace fs = std::filesystem;

namespace {

Status BadSpec(std::string_view spec, const std::string& why) {
  return InvalidArgumentError("--source '" + std::string(spec) + "': " + why).WithDetail("field", "source");
}

std::vector<fs::path> SplitPaths(std::string_view list) {
  std::vector<fs::path> paths;
  std::size_t begin = 0;
  while (begin <= list.size()) {
    const std::size_t comma = list.find(',', begin);
    const std::string_view part = list.substr(begin, comma == std::string_view::npos ? list.npos : comma - begin);
    if (!part.empty()) paths.emplace_back(std::string(part));
    if (comma == std::string_view::npos) break;
    begin = comma + 1;
  }
  return paths;
}

}  // namespace

const char* FrameSourceHelp() {
  return "  sim[:SCENARIO,...]   the simulated kitchen: pour, stir, put, grate, slice (all, in this order, by\n"
         "                       default), played endlessly with seeds --seed, --seed + 1, ...\n"
         "  pcd:PATH[,PATH...]   organized .pcd files (x y z rgb/rgba), or directories of them\n"
         "  images:DIR           RGB-D image pairs: TUM layout (depth PNG / 5000) or PCL TIFF + intrinsics XML\n"
         "  detections:DIR       external 3D detections, KIT Bimanual Actions 3d_objects/frame_N.json\n"
         "  openni2[:DEVICE]     live Asus Xtion / Kinect through OpenNI2 (first device, '#2', or a URI)\n";
}

Result<std::unique_ptr<sensor::FrameSource>> MakeFrameSource(std::string_view spec,
                                                             const sensor::RecordedSourceOptions& options,
                                                             std::uint64_t sim_seed) {
  const std::size_t colon = spec.find(':');
  const std::string_view kind = spec.substr(0, colon);
  const std::string_view rest = colon == std::string_view::npos ? std::string_view() : spec.substr(colon + 1);
  if (kind == "sim") {
    sim::SimSourceOptions sim_options;
    sim_options.seed = sim_seed;
    sim_options.fps = options.fps;
    if (options.intrinsics) sim_options.scenario.camera.intrinsics = *options.intrinsics;
    if (colon != std::string_view::npos) {
      sim_options.scenarios.clear();
      for (const fs::path& name : SplitPaths(rest)) sim_options.scenarios.push_back(name.string());
      if (sim_options.scenarios.empty()) return BadSpec(spec, "give scenario names after 'sim:', or just 'sim'");
    }
    const std::vector<std::string>& known = sim::ScenarioNames();
    for (const std::string& name : sim_options.scenarios)
      if (std::find(known.begin(), known.end(), name) == known.end())
        return BadSpec(spec, "unknown scenario '" + name + "'; use pour, stir, put, grate or slice");
    return std::unique_ptr<sensor::FrameSource>(new sim::SimSource(std::move(sim_options)));
  }
  if (kind == "openni2") return std::unique_ptr<sensor::FrameSource>(new sensor::OpenNi2Source(std::string(rest)));
  if (kind == "pcd" || kind == "images" || kind == "detections") {
    if (rest.empty()) return BadSpec(spec, "give a path after '" + std::string(kind) + ":'");
    if (kind == "pcd") return std::unique_ptr<sensor::FrameSource>(new sensor::PcdSequenceSource(SplitPaths(rest), options));
    if (kind == "images") return std::unique_ptr<sensor::FrameSource>(new sensor::ImagePairSource(fs::path(rest), options));
    return std::unique_ptr<sensor::FrameSource>(new sensor::DetectionsSource(fs::path(rest), options));
  }
  return BadSpec(spec, "unknown kind '" + std::string(kind) + "'; use sim, pcd:, images:, detections: or openni2");
}

}  // namespace anchoring::pipeline
