// Strongly typed identifiers, so that a track id can never be passed where an
// anchor id is expected. Value types.
#ifndef ANCHORING_CORE_IDS_H_
#define ANCHORING_CORE_IDS_H_

#include <compare>
#include <cstdint>
#include <functional>
#include <ostream>
#include <string>
#include <utility>

namespace anchoring {

/// An id of kind Tag holding a Value; compares and hashes like the Value.
template <typename Tag, typename Value>
class Id {
 public:
  Id() = default;
  explicit Id(Value value) : value_(std::move(value)) {}
  const Value& value() const { return value_; }
  auto operator<=>(const Id&) const = default;
  bool operator==(const Id&) const = default;

 private:
  Value value_{};
};

template <typename Tag, typename Value>
std::ostream& operator<<(std::ostream& os, const Id<Tag, Value>& id) {
  return os << id.value();
}

/// The anchor's unique symbol, such as "coffee-mug-1" (paper §3.2).
using AnchorId = Id<struct AnchorIdTag, std::string>;
/// A percept's index within its PerceptSet (one frame).
using PerceptIndex = Id<struct PerceptIndexTag, std::uint32_t>;
/// One particle-filter track, alive from its seeding to its loss.
using TrackId = Id<struct TrackIdTag, std::uint32_t>;

}  // namespace anchoring

template <typename Tag, typename Value>
struct std::hash<anchoring::Id<Tag, Value>> {
  size_t operator()(const anchoring::Id<Tag, Value>& id) const { return std::hash<Value>()(id.value()); }
};

#endif  // ANCHORING_CORE_IDS_H_
