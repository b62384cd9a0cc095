#include "anchoring/perception/detections.h"

#include <algorithm>

namespace anchoring::perception {

PerceptSet PerceptsFromDetections(const Frame& frame) {
  PerceptSet set;
  set.frame_sequence = frame.sequence;
  set.stamp = frame.stamp;
  set.new_scene = frame.new_scene;
  for (const Detection& d : frame.detections) {
    Percept p;
    p.index = PerceptIndex(static_cast<std::uint32_t>(set.percepts.size()));
    p.position = d.box.center();
    p.box.center = d.box.center();
    p.box.extents = d.box.extents();
    std::string category = d.category;
    std::replace(category.begin(), category.end(), ' ', '_');
    p.categories = {{category, std::clamp(d.score, 0.0f, 1.0f)}};
    set.percepts.push_back(std::move(p));
  }
  return set;
}

}  // namespace anchoring::perception
