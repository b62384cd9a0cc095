#include "anchoring/pipeline/real_actions.h"

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "anchoring/anchors/anchorer.h"
#include "anchoring/perception/description.h"
#include "anchoring/perception/perceiver.h"
#include "anchoring/pipeline/source_factory.h"

namespace anchoring::pipeline {

namespace {

// KIT bimacs action ids of the actions the models know.
const std::map<int, std::string>& KnownActions() {
  static const std::map<int, std::string> kActions = {{6, "pour"}, {10, "stir"}};
  return kActions;
}

Result<nlohmann::json> ReadJson(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return NotFoundError("no file " + path.string());
  std::stringstream text;
  text << in.rdbuf();
  nlohmann::json j = nlohmann::json::parse(text.str(), nullptr, false);
  if (j.is_discarded()) return DataLossError(path.string() + ": not JSON");
  return j;
}

}  // namespace

Result<std::vector<RealSegment>> BimacsActionSegments(const std::filesystem::path& objects_dir,
                                                     const std::filesystem::path& truth_json, double fps) {
  ANCHORING_ASSIGN_OR_RETURN(nlohmann::json truth, ReadJson(truth_json));
  if (!truth.is_object()) return DataLossError(truth_json.string() + ": not an object of hands");
  // The detector's class names by index, from the take's first frame.
  ANCHORING_ASSIGN_OR_RETURN(nlohmann::json first, ReadJson(objects_dir / "frame_0.json"));
  std::map<int, std::string> class_names;
  if (first.is_array())
    for (const nlohmann::json& o : first)
      if (o.is_object() && o.contains("class_index") && o["class_index"].is_number_integer() &&
          o.contains("class_name") && o["class_name"].is_string())
        class_names[o["class_index"].get<int>()] = o["class_name"].get<std::string>();

  // The segments: per hand, [frame, [action, class, instance], frame, ...].
  struct Cut {
    RealSegment segment;
    std::string tool_category, target_category;
  };
  std::vector<Cut> cuts;
  for (const auto& [hand, list] : truth.items()) {
    if (!list.is_array() || list.size() < 3 || list.size() % 2 == 0)
      return DataLossError(truth_json.string() + ": " + hand + " is not [frame, label, frame, ...]");
    for (std::size_t k = 1; k + 1 < list.size(); k += 2) {
      const nlohmann::json& label = list[k];
      if (!label.is_array() || label.size() != 3 || !label[0].is_number_integer() || !list[k - 1].is_number_integer() ||
          !list[k + 1].is_number_integer())
        return DataLossError(truth_json.string() + ": " + hand + " entry " + std::to_string(k) +
                             " is not [action, class, instance] between frames");
      const auto known = KnownActions().find(label[0].get<int>());
      if (known == KnownActions().end() || k < 3 || !label[1].is_number_integer()) continue;
      const nlohmann::json& held = list[k - 2];  // the segment before: what the hand holds
      if (!held.is_array() || held.size() != 3 || !held[1].is_number_integer() || !held[2].is_string()) continue;
      Cut cut;
      cut.segment.action = known->second;
      cut.segment.hand = hand;
      cut.segment.first_frame = list[k - 1].get<int>();
      cut.segment.end_frame = list[k + 1].get<int>();
      cut.segment.tool = held[2].get<std::string>();
      cut.segment.target = label[2].is_string() ? label[2].get<std::string>() : "";
      cut.tool_category = class_names[held[1].get<int>()];
      cut.target_category = class_names[label[1].get<int>()];
      if (cut.tool_category.empty() || cut.target_category.empty())
        return DataLossError(truth_json.string() + ": a class index of " + hand + " entry " + std::to_string(k) +
                             " is not in " + (objects_dir / "frame_0.json").string());
      cuts.push_back(std::move(cut));
    }
  }

  // The take through perception and anchoring, as the daemon runs it.
  sensor::RecordedSourceOptions recorded;
  recorded.fps = fps;
  ANCHORING_ASSIGN_OR_RETURN(std::unique_ptr<sensor::FrameSource> source,
                             MakeFrameSource("detections:" + objects_dir.string(), recorded));
  ANCHORING_RETURN_IF_ERROR(source->Open());
  perception::Perceiver perceiver({}, nullptr);
  anchors::Anchorer anchorer({});
  const perception::TableFrame up = perception::TableFrame::FromPlane(Eigen::Vector4f(0, -1, 0, 0));
  std::vector<std::map<std::string, Eigen::Vector3f>> positions;  // per frame: anchor -> position
  std::map<std::string, std::map<std::string, std::uint64_t>> by_category;  // category -> anchor -> observations
  while (true) {
    Result<Frame> frame = source->Next();
    if (!frame.ok()) {
      if (frame.status().code() == StatusCode::kOutOfRange) break;
      return frame.status();
    }
    ANCHORING_ASSIGN_OR_RETURN(PerceptSet percepts, perceiver.Perceive(*frame));
    anchorer.Update(percepts);
    std::map<std::string, Eigen::Vector3f> now;
    for (const anchors::Anchor& a : anchorer.snapshot()->anchors) {
      by_category[a.category][a.anchor_id.value()] = a.observations;
      if (a.last_seen != percepts.stamp) continue;
      const Eigen::Vector3f d = a.last_position() - up.origin;
      now[a.anchor_id.value()] = Eigen::Vector3f(d.dot(up.x_axis), d.dot(up.y_axis), d.dot(up.normal));
    }
    positions.push_back(std::move(now));
  }

  auto anchor_of = [&](const std::string& category) {
    std::string best;
    std::uint64_t most = 0;
    for (const auto& [id, n] : by_category[category])
      if (n > most) most = n, best = id;
    return best;
  };
  std::vector<RealSegment> out;
  for (Cut& cut : cuts) {
    RealSegment& s = cut.segment;
    s.anchor_a = anchor_of(cut.tool_category);
    s.anchor_b = anchor_of(cut.target_category);
    if (s.anchor_a.empty() || s.anchor_b.empty()) continue;
    std::optional<Eigen::Vector3f> a, b;
    for (int f = std::max(0, s.first_frame); f < s.end_frame && f < static_cast<int>(positions.size()); ++f) {
      if (positions[f].count(s.anchor_a)) a = positions[f].at(s.anchor_a);
      if (positions[f].count(s.anchor_b)) b = positions[f].at(s.anchor_b);
      if (!a || !b) continue;  // until both have been seen
      s.trajectory.t.push_back(f / fps);
      s.trajectory.a.push_back(*a);
      s.trajectory.b.push_back(*b);
    }
    if (s.trajectory.t.size() >= 2) out.push_back(std::move(s));
  }
  return out;
}

}  // namespace anchoring::pipeline
