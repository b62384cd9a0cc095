// Anchor: the persistent symbol for one physical object (paper §3.2), and the
// values that anchoring hands downstream (AnchorEvent, AnchorDelta, AnchorSet).
//
// An anchor alpha^x holds static attributes, which identify it (the category
// p_obj, its confidence phi_obj, and the category distribution seen so far),
// and volatile attributes, each a time-indexed series (phi_t). The position
// series is the one the paper uses for actions; further volatile attributes
// (e.g. colour) are added by name through VolatileAttributeExtractor
// (anchorer.h) and stored in the same shape.
// Value types; an AnchorSet snapshot is immutable and shared across threads.
#ifndef ANCHORING_ANCHORS_ANCHOR_H_
#define ANCHORING_ANCHORS_ANCHOR_H_

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "anchoring/core/ids.h"
#include "anchoring/core/time.h"

namespace anchoring::anchors {

/// One value of a volatile attribute at one time.
struct Sample {
  Time stamp{};
  std::vector<float> values;  // position: x, y, z in metres (camera frame)
};

/// The position attribute's name; further volatile attributes have their own.
inline constexpr const char* kPositionAttribute = "position";

/// active: seen within its lifespan. lost: a confirmed anchor not seen for its
/// lifespan; kept so that the object can be re-acquired when it comes back.
/// (Unconfirmed anchors are deleted instead; see AnchorerOptions.)
enum class AnchorState { kActive, kLost };
const char* AnchorStateName(AnchorState state);  // "active", "lost"

struct Anchor {
  AnchorId anchor_id;             // the unique symbol, e.g. "coffee-mug-1"
  std::string category;           // p_obj: the most probable category so far
  double confidence = 0.0;        // phi_obj: its probability in the distribution
  std::map<std::string, double> category_distribution;  // mean probability per category over observations
  std::uint64_t observations = 0; // percepts bound to this anchor (acquire + re-acquire + track)
  std::uint64_t category_observations = 0;  // of those, the ones that carried categories
  /// Set by Anchorer::Relabel: feedback (a recognised action with
  /// commonsense or experience, paper §4.4) decided the category, and later
  /// percepts no longer change it; their running mean still accumulates in
  /// category_distribution.
  bool category_decided = false;
  AnchorState state = AnchorState::kActive;
  bool confirmed = false;         // observed for AnchorerOptions::confirm_after
  Time created{};
  Time last_seen{};
  Duration lifespan_left{};       // counts down while neither tracked nor re-acquired
  std::optional<TrackId> track;   // the particle filter bound to this anchor, if any
  /// Volatile attributes by name; each keeps the most recent samples in memory
  /// (the full series is in the history store).
  std::map<std::string, std::deque<Sample>> volatile_attributes;

  /// The last position, or zero when there is none.
  Eigen::Vector3f last_position() const;
};

/// What happened to an anchor. Names are the glossary's and the database's.
/// kAction is recorded by online action recognition (learning/recognizer.h):
/// the anchor takes part in a recognised action.
enum class EventKind { kAcquire, kReacquire, kTrack, kLost, kDelete, kMerge, kRelabel, kAction };
/// "acquire", "reacquire", "track", "lost", "delete", "merge", "relabel", "action"
const char* EventKindName(EventKind kind);
/// The kind of that name; nullopt for any other text.
std::optional<EventKind> ParseEventKind(const std::string& name);
/// Every kind's name, comma-separated, for error messages.
std::string EventKindNames();

struct AnchorEvent {
  EventKind kind = EventKind::kAcquire;
  AnchorId anchor_id;
  Time stamp{};
  std::map<std::string, std::string> details;  // e.g. {"into": "bowl-1"} for merge, {"from": ..., "to": ...} for relabel
  /// A track or re-acquire of an anchor that was also updated in the previous
  /// frame: the steady stream of a visible object (the history keeps its
  /// samples, not these events; see StoreOptions).
  bool continuous = false;
};

/// What one Update() changed: its events, the samples it appended, and the
/// anchors it touched as they are after the update (for the store).
struct AnchorDelta {
  Time stamp{};
  std::vector<AnchorEvent> events;
  struct NewSample {
    AnchorId anchor_id;
    std::string attribute;
    Sample sample;
  };
  std::vector<NewSample> samples;
  std::vector<Anchor> changed;  // without their in-memory series, to keep the delta small
  /// Which percept each observed anchor was bound to in this update (acquire,
  /// re-acquire, track), for views that draw a percept under its anchor's
  /// symbol (the dashboard's camera boxes). Not stored.
  struct Binding {
    AnchorId anchor_id;
    PerceptIndex percept;
  };
  std::vector<Binding> bindings;
  bool empty() const { return events.empty() && samples.empty(); }
};

/// Every anchor the Anchorer knows (active and lost), by symbol.
struct AnchorSet {
  Time stamp{};
  std::vector<Anchor> anchors;  // sorted by anchor_id
  /// The anchor with that id, or null.
  const Anchor* Find(const AnchorId& id) const;
};

}  // namespace anchoring::anchors

#endif  // ANCHORING_ANCHORS_ANCHOR_H_
