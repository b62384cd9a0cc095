#include "anchoring/anchors/anchor.h"

#include <algorithm>

namespace anchoring::anchors {

const char* AnchorStateName(AnchorState state) {
  return state == AnchorState::kActive ? "active" : "lost";
}

const char* EventKindName(EventKind kind) {
  switch (kind) {
    case EventKind::kAcquire: return "acquire";
    case EventKind::kReacquire: return "reacquire";
    case EventKind::kTrack: return "track";
    case EventKind::kLost: return "lost";
    case EventKind::kDelete: return "delete";
    case EventKind::kMerge: return "merge";
    case EventKind::kRelabel: return "relabel";
  }
  return "unknown";
}

Eigen::Vector3f Anchor::last_position() const {
  const auto it = volatile_attributes.find(kPositionAttribute);
  if (it == volatile_attributes.end() || it->second.empty() || it->second.back().values.size() != 3)
    return Eigen::Vector3f::Zero();
  const std::vector<float>& v = it->second.back().values;
  return Eigen::Vector3f(v[0], v[1], v[2]);
}

const Anchor* AnchorSet::Find(const AnchorId& id) const {
  const auto it = std::lower_bound(anchors.begin(), anchors.end(), id,
                                   [](const Anchor& a, const AnchorId& key) { return a.anchor_id < key; });
  return it != anchors.end() && it->anchor_id == id ? &*it : nullptr;
}

}  // namespace anchoring::anchors
