#include "anchoring/pipeline/camera_view.h"

#include <map>
#include <utility>

namespace anchoring::pipeline {

std::shared_ptr<CameraView> MakeCameraView(Frame& frame, const PerceptSet& percepts, const anchors::AnchorDelta& delta,
                                           const std::vector<anchors::AnchorDelta>& repairs,
                                           const anchors::AnchorSet& anchors) {
  auto view = std::make_shared<CameraView>();
  view->stamp = percepts.stamp;
  view->width = frame.width;
  view->height = frame.height;
  view->pixels = std::move(frame.colors);  // the frame is done with: perception has run
  // A fragment the feedback merged this frame shows under the anchor it
  // joined (followed through chains: A into B, B into C).
  std::map<AnchorId, AnchorId> merged;
  for (const anchors::AnchorDelta& d : repairs)
    for (const anchors::AnchorEvent& e : d.events)
      if (e.kind == anchors::EventKind::kMerge)
        if (const auto into = e.details.find("into"); into != e.details.end()) merged[e.anchor_id] = AnchorId(into->second);
  auto survivor = [&merged](AnchorId id) {
    for (std::size_t hops = 0; hops <= merged.size(); ++hops) {
      const auto it = merged.find(id);
      if (it == merged.end()) break;
      id = it->second;
    }
    return id;
  };
  // One box per anchor: its own percept's first, else its first merged fragment's.
  std::map<AnchorId, std::pair<bool, ImageBox>> boxes;  // by survivor: (own binding, box)
  for (const anchors::AnchorDelta::Binding& b : delta.bindings) {
    if (b.percept.value() >= percepts.percepts.size()) continue;
    const AnchorId id = survivor(b.anchor_id);
    const bool own = id == b.anchor_id;
    const auto it = boxes.find(id);
    if (it == boxes.end() || (own && !it->second.first))
      boxes[id] = {own, percepts.percepts[b.percept.value()].image_box};
  }
  for (const auto& [id, box] : boxes)  // by anchor id
    if (const anchors::Anchor* a = anchors.Find(id)) view->boxes.push_back({id, a->category, box.second});
  return view;
}

}  // namespace anchoring::pipeline
