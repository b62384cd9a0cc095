#include "anchoring/sim/truth_json.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "anchoring/core/ground_truth.h"

namespace anchoring::sim {

namespace {

using nlohmann::json;

constexpr const char* kMaskEncoding =
    "box [x, y, width, height] in pixels; counts: alternating run lengths over the box's pixels in row-major "
    "order, starting with pixels outside the mask (may be 0); counts sum to width * height; empty mask: "
    "box [0, 0, 0, 0], counts []";

// Positions to 10 µm, unit quantities to 1e-6: the JSON stays short and no
// digit printed is below the simulation's own float precision.
double Round(double value, double scale) { return std::round(value * scale) / scale; }

json Vector(const Eigen::Vector3f& v, double scale = 1e5) {
  return json::array({Round(v.x(), scale), Round(v.y(), scale), Round(v.z(), scale)});
}

json Quaternion(const Eigen::Quaternionf& q) {
  return json::array({Round(q.w(), 1e6), Round(q.x(), 1e6), Round(q.y(), 1e6), Round(q.z(), 1e6)});
}

json Window(const TimeWindow& w) { return json{{"start", Round(w.start, 1e6)}, {"end", Round(w.end, 1e6)}}; }

json MaskJson(const MaskRle& mask) {
  return json{{"box", json::array({mask.box.x, mask.box.y, mask.box.width, mask.box.height})},
              {"counts", mask.counts}};
}

}  // namespace

MaskRle EncodeMask(const std::vector<std::uint16_t>& labels, int width, int height, std::uint16_t label) {
  ANCHORING_THROW_UNLESS(labels.size() == static_cast<std::size_t>(width) * height, labels.size(), width, height);
  int u0 = width, u1 = -1, v0 = height, v1 = -1;
  for (int v = 0; v < height; ++v) {
    const std::uint16_t* row = &labels[static_cast<std::size_t>(v) * width];
    for (int u = 0; u < width; ++u) {
      if (row[u] != label) continue;
      u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
    }
  }
  MaskRle mask;
  if (u1 < 0) return mask;
  mask.box = ImageBox{u0, v0, u1 - u0 + 1, v1 - v0 + 1};
  bool inside = false;
  int run = 0;
  for (int v = v0; v <= v1; ++v) {
    const std::uint16_t* row = &labels[static_cast<std::size_t>(v) * width];
    for (int u = u0; u <= u1; ++u) {
      const bool in = row[u] == label;
      if (in != inside) {
        mask.counts.push_back(run);
        run = 0;
        inside = in;
      }
      ++run;
    }
  }
  mask.counts.push_back(run);
  return mask;
}

std::vector<std::uint8_t> DecodeMask(const MaskRle& mask, int width, int height) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(width) * height, 0);
  const ImageBox& b = mask.box;
  if (b.width == 0 && b.height == 0) {
    ANCHORING_THROW_UNLESS(mask.counts.empty(), mask.counts.size());
    return out;
  }
  ANCHORING_THROW_UNLESS(b.x >= 0 && b.y >= 0 && b.width > 0 && b.height > 0 && b.x + b.width <= width &&
                             b.y + b.height <= height,
                         b.x, b.y, b.width, b.height, width, height);
  long long total = 0;
  for (int c : mask.counts) {
    ANCHORING_THROW_UNLESS(c >= 0, c);
    total += c;
  }
  ANCHORING_THROW_UNLESS(total == static_cast<long long>(b.width) * b.height, total, b.width, b.height);
  long long index = 0;
  bool inside = false;
  for (int c : mask.counts) {
    for (int k = 0; k < c; ++k, ++index) {
      if (!inside) continue;
      const int v = b.y + static_cast<int>(index / b.width), u = b.x + static_cast<int>(index % b.width);
      out[static_cast<std::size_t>(v) * width + u] = 1;
    }
    inside = !inside;
  }
  return out;
}

struct TruthWriter::Impl {
  json document;
};

TruthWriter::TruthWriter(const Scenario& scenario, double fps, const RendererOptions& renderer)
    : impl_(std::make_unique<Impl>()) {
  const CameraOptions& camera = scenario.options().camera;
  const Eigen::Isometry3f pose = CameraPose(camera);
  const NoiseOptions& n = renderer.noise;
  json objects = json::array();
  for (const SceneObject& o : scenario.objects()) {
    const Eigen::Vector3f color = o.shape.materials.front().color * 255.0f;  // the main material's
    objects.push_back(json{{"id", o.id},
                           {"category", o.shape.category},
                           {"manipulated", o.manipulated},
                           {"color", json::array({std::lround(color.x()), std::lround(color.y()), std::lround(color.z())})},
                           {"size", Vector(o.shape.size())},
                           {"center_local", Vector(o.shape.center())}});
  }
  impl_->document = json{
      {"format", "anchord-sim-truth/1"},
      {"scenario", scenario.name()},
      {"seed", scenario.seed()},
      {"action", scenario.action()},
      {"objects_of_interest", scenario.objects_of_interest()},
      {"action_window", Window(scenario.action_window())},
      {"hold_window", Window(scenario.hold_window())},
      {"person_side", scenario.person_side()},
      {"duration", Round(scenario.duration(), 1e6)},
      {"fps", fps},
      {"frame_count", 0},
      {"camera",
       {{"width", camera.width},
        {"height", camera.height},
        {"fx", camera.intrinsics.fx},
        {"fy", camera.intrinsics.fy},
        {"cx", camera.intrinsics.cx},
        {"cy", camera.intrinsics.cy},
        {"height_above_table", camera.height_above_table},
        {"tilt_deg", camera.tilt_deg},
        {"look_at", json::array({camera.look_at.x(), camera.look_at.y()})},
        {"pose_table",
         {{"position", Vector(pose.translation())},
          {"orientation", Quaternion(Eigen::Quaternionf(pose.linear()))}}}}},
      {"noise",
       {{"axial_sigma", "0.0012 + 0.0019 (z - 0.4)^2 m (Nguyen, Izadi and Lovell 2012)"},
        {"depth_noise", n.depth_noise},
        {"incidence_term", n.incidence_term},
        {"quantization", n.quantization},
        {"min_range", n.min_range},
        {"max_range", n.max_range},
        {"grazing_limit_deg", n.grazing_limit_deg},
        {"projector_baseline", n.projector_baseline},
        {"edge_dropout_far", n.edge_dropout_far},
        {"edge_dropout_near", n.edge_dropout_near},
        {"glass_dropout", n.glass_dropout},
        {"metal_dropout", n.metal_dropout},
        {"color_sigma", n.color_sigma}}},
      {"mask_encoding", kMaskEncoding},
      {"objects", objects},
      {"occluder_label", FrameTruth::kOccluderLabel},
      {"frames", json::array()},
  };
}

TruthWriter::~TruthWriter() = default;

void TruthWriter::Add(const Frame& frame, const std::string& file) {
  ANCHORING_THROW_UNLESS(frame.truth != nullptr, "frame without truth", frame.sequence);
  const FrameTruth& truth = *frame.truth;
  json objects = json::array();
  for (const ObjectTruth& o : truth.objects) {
    objects.push_back(json{
        {"id", o.object_id},
        {"position_camera", Vector(o.position_camera)},
        {"position_table", Vector(o.position_table)},
        {"orientation_table", Quaternion(o.orientation_table)},
        {"box", {{"center", Vector(o.box.center)}, {"extents", Vector(o.box.extents)}, {"yaw", Round(o.box.yaw, 1e6)}}},
        {"visible_pixels", o.visible_pixels},
        {"projected_pixels", o.projected_pixels},
        {"mask", MaskJson(EncodeMask(truth.labels, frame.width, frame.height, static_cast<std::uint16_t>(o.object_id)))},
    });
  }
  const MaskRle occluder = EncodeMask(truth.labels, frame.width, frame.height, FrameTruth::kOccluderLabel);
  int occluder_pixels = 0;
  for (std::size_t i = 1; i < occluder.counts.size(); i += 2) occluder_pixels += occluder.counts[i];
  json& frames = impl_->document["frames"];
  frames.push_back(json{{"sequence", frame.sequence},
                        {"stamp", Round(ToSeconds(frame.stamp), 1e6)},
                        {"file", file},
                        {"action_active", truth.action_active},
                        {"objects", objects},
                        {"occluder", {{"visible_pixels", occluder_pixels}, {"mask", MaskJson(occluder)}}}});
  impl_->document["frame_count"] = frames.size();
}

std::string TruthWriter::ToJson(int indent) const { return impl_->document.dump(indent); }

Status TruthWriter::Write(const std::filesystem::path& path) const {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return FailedPreconditionError("cannot write '" + path.string() + "'").WithDetail("path", path.string());
  out << ToJson() << '\n';
  out.close();
  if (!out) return FailedPreconditionError("cannot write '" + path.string() + "'").WithDetail("path", path.string());
  return OkStatus();
}

}  // namespace anchoring::sim
