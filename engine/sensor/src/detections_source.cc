#include <nlohmann/json.hpp>

#include <algorithm>
#include <fstream>
#include <regex>

#include "anchoring/sensor/recorded_sources.h"
#include "file_names.h"

namespace anchoring::sensor {

namespace fs = std::filesystem;
using nlohmann::json;

DetectionsSource::DetectionsSource(fs::path directory, RecordedSourceOptions options)
    : directory_(std::move(directory)), options_(options) {}

Status DetectionsSource::Open() {
  files_.clear();
  next_ = 0;
  fs::path dir = directory_;
  if (fs::is_directory(dir / "3d_objects")) dir /= "3d_objects";
  ANCHORING_ASSIGN_OR_RETURN(std::vector<fs::path> jsons, FilesEndingWith(dir, ".json"));
  static const std::regex kFrame(R"(^frame_(\d+)\.json$)");
  for (const fs::path& file : jsons) {
    std::smatch m;
    const std::string name = file.filename().string();
    if (std::regex_match(name, m, kFrame)) files_.emplace_back(std::stol(m[1]), file);
  }
  if (files_.empty()) return NotFoundError("no frame_N.json files in '" + dir.string() + "'");
  std::sort(files_.begin(), files_.end());
  return OkStatus();
}

Result<Frame> DetectionsSource::Next() {
  if (next_ >= files_.size()) return OutOfRangeError("end of the detections");
  const auto& [number, file] = files_[next_];
  std::ifstream in(file);
  json doc = json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded() || !doc.is_array()) return DataLossError("'" + file.string() + "' is not a JSON list");
  Frame frame;
  frame.sequence = next_;
  frame.stamp = TimeFromSeconds(number / options_.fps);
  if (options_.intrinsics) frame.intrinsics = *options_.intrinsics;
  for (std::size_t i = 0; i < doc.size(); ++i) {
    const json& object = doc[i];
    const json* box = object.is_object() && object.contains("bounding_box") ? &object["bounding_box"] : nullptr;
    auto number_at = [&](const char* key) -> std::optional<float> {
      if (box == nullptr || !box->is_object() || !box->contains(key) || !(*box)[key].is_number()) return std::nullopt;
      return (*box)[key].get<float>();
    };
    const auto x0 = number_at("x0"), x1 = number_at("x1"), y0 = number_at("y0"), y1 = number_at("y1"),
               z0 = number_at("z0"), z1 = number_at("z1");
    if (!x0 || !x1 || !y0 || !y1 || !z0 || !z1 || !object.contains("class_name") || !object["class_name"].is_string())
      return DataLossError("'" + file.string() + "' object " + std::to_string(i) +
                           " lacks class_name or bounding_box {x0,x1,y0,y1,z0,z1}");
    Detection d;
    d.category = object["class_name"].get<std::string>();
    d.score = object.contains("certainty") && object["certainty"].is_number() ? object["certainty"].get<float>() : 1.0f;
    d.box.min = Eigen::Vector3f(std::min(*x0, *x1), std::min(*y0, *y1), std::min(*z0, *z1));
    d.box.max = Eigen::Vector3f(std::max(*x0, *x1), std::max(*y0, *y1), std::max(*z0, *z1));
    if (object.contains("instance_name") && object["instance_name"].is_string())
      d.source_name = object["instance_name"].get<std::string>();
    frame.detections.push_back(std::move(d));
  }
  ++next_;
  return frame;
}

Status DetectionsSource::Rewind() {
  next_ = 0;
  return OkStatus();
}

std::string DetectionsSource::description() const {
  return "detections:" + directory_.string() + " (" + std::to_string(files_.size()) + " frames)";
}

}  // namespace anchoring::sensor
