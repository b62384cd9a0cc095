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
    case EventKind::kAction: return "action";
  }
  return "unknown";
}

namespace {
constexpr EventKind kEventKinds[] = {EventKind::kAcquire, EventKind::kReacquire, EventKind::kTrack,
                                     EventKind::kLost,    EventKind::kDelete,    EventKind::kMerge,
                                     EventKind::kRelabel, EventKind::kAction};
}  // namespace

std::optional<EventKind> ParseEventKind(const std::string& name) {
  for (EventKind kind : kEventKinds)
    if (name == EventKindName(kind)) return kind;
  return std::nullopt;
}

std::string EventKindNames() {
  std::string out;
  for (EventKind kind : kEventKinds) out += (out.empty() ? "" : ", ") + std::string(EventKindName(kind));
  return out;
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
