// PCD writing is the only place in sim that includes PCL.
#include "anchoring/sim/record.h"

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstdio>
#include <regex>

#include "anchoring/core/ground_truth.h"
#include "anchoring/sim/sim_source.h"
#include "anchoring/sim/truth_json.h"

namespace anchoring::sim {

namespace fs = std::filesystem;

std::string FrameFileName(int frame_index) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%06d.pcd", frame_index);
  return name;
}

Status WritePcd(const Frame& frame, const fs::path& path) {
  ANCHORING_THROW_UNLESS(frame.organized() && frame.points.size() == frame.pixel_count(), frame.width, frame.height);
  pcl::PointCloud<pcl::PointXYZRGBL> cloud;
  cloud.width = static_cast<std::uint32_t>(frame.width);
  cloud.height = static_cast<std::uint32_t>(frame.height);
  cloud.is_dense = false;
  cloud.resize(frame.pixel_count());
  const std::vector<std::uint16_t>* labels = frame.truth ? &frame.truth->labels : nullptr;
  for (std::size_t i = 0; i < frame.pixel_count(); ++i) {
    pcl::PointXYZRGBL& p = cloud[i];
    p.x = frame.points[i].x();
    p.y = frame.points[i].y();
    p.z = frame.points[i].z();
    p.r = frame.colors[i].r;
    p.g = frame.colors[i].g;
    p.b = frame.colors[i].b;
    p.a = 255;
    p.label = labels && labels->size() == frame.pixel_count() ? (*labels)[i] : 0u;
  }
  try {
    if (pcl::io::savePCDFileBinaryCompressed(path.string(), cloud) < 0)
      return FailedPreconditionError("cannot write '" + path.string() + "'").WithDetail("path", path.string());
  } catch (const pcl::PCLException&) {
    return FailedPreconditionError("cannot write '" + path.string() + "'").WithDetail("path", path.string());
  }
  return OkStatus();
}

Result<RecordSummary> WriteScenario(const RecordOptions& options) {
  if (options.max_frames && *options.max_frames < 1)
    return InvalidArgumentError("frames must be at least 1, not " + std::to_string(*options.max_frames))
        .WithDetail("field", "frames");
  if (!(options.fps > 0 && options.fps <= 1000))
    return InvalidArgumentError("fps must be in (0, 1000]").WithDetail("field", "fps");
  ANCHORING_ASSIGN_OR_RETURN(Scenario scenario, Scenario::Make(options.scenario, options.seed, options.scenario_options));
  std::error_code ec;
  fs::create_directories(options.out_dir, ec);
  if (ec || !fs::is_directory(options.out_dir))
    return FailedPreconditionError("cannot create the directory '" + options.out_dir.string() + "'" +
                                   (ec ? ": " + ec.message() : ""))
        .WithDetail("path", options.out_dir.string());

  const int total = scenario.FrameCount(options.fps);
  const int frames = options.max_frames ? std::min(*options.max_frames, total) : total;
  Renderer renderer(options.renderer);
  TruthWriter truth(scenario, options.fps, options.renderer);
  for (int k = 0; k < frames; ++k) {
    const Frame frame = RenderScenarioFrame(scenario, k, options.fps, renderer);
    const std::string file = FrameFileName(k);
    ANCHORING_RETURN_IF_ERROR(WritePcd(frame, options.out_dir / file));
    truth.Add(frame, file);
  }
  // One recording per directory: drop frames a longer earlier run left behind.
  static const std::regex kFrameName(R"(frame_(\d{6})\.pcd)");
  for (const auto& entry : fs::directory_iterator(options.out_dir, ec)) {
    std::smatch m;
    const std::string name = entry.path().filename().string();
    if (std::regex_match(name, m, kFrameName) && std::stoi(m[1]) >= frames) fs::remove(entry.path(), ec);
  }
  RecordSummary summary;
  summary.frames = frames;
  summary.duration = scenario.duration();
  summary.truth_path = options.out_dir / "truth.json";
  ANCHORING_RETURN_IF_ERROR(truth.Write(summary.truth_path));
  return summary;
}

}  // namespace anchoring::sim
