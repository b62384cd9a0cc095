// Anchorer: the anchoring management of paper §3.2 and the deletion rule of
// §4.4. It matches each frame's percepts to the known anchors and keeps them.
//
// Inputs:  a PerceptSet for one frame (its stamp is the frame time).
// Outputs: AnchorDelta: acquire, re-acquire, track, lost and delete events and
//          the samples appended, for the history store and the event stream.
// State:   the anchors (active and lost), the per-category symbol counters and
//          which tracker is bound to which anchor; snapshot() returns an
//          immutable copy.
// Not thread-safe: the pipeline calls Update() from its thread only;
// snapshot() returns a shared_ptr that any thread may read.
//
// Per frame, in this order:
//  1. track: a percept measured by a tracker that is bound to an anchor
//     appends its position to that anchor (the paper's track functionality).
//  2. match: every other percept is matched against the anchors not yet
//     updated this frame, by Eq. 1 (category) and Eq. 2 (position). A pair is
//     a candidate when d_obj > th_obj or d_pos > th_pos (the paper's rule).
//     Decision (README.md, Anchoring): among candidates, pairs are taken best
//     score (d_obj + d_pos) first, each anchor and percept at most once
//     (kOneToOne); the paper's literal rule, every percept re-acquiring its
//     own best candidate even if another percept took it, is kPaper.
//     Decision: an anchor whose tracker is still live (PerceptSet::
//     live_tracks; its object is occluded or in contact) is held by it, and
//     is no candidate for another tracker's percept.
//  3. re-acquire a candidate's anchor, binding the percept's tracker to it;
//     acquire a new anchor for each percept left over.
//  4. lifespan: an anchor neither tracked nor re-acquired loses the frame's
//     time from its lifespan (2.5 s when new, reset on every update). At zero
//     an unconfirmed anchor is deleted; a confirmed one (observed for
//     confirm_after) becomes lost, keeping its symbol for a later re-acquire.
//     Decision: the paper deletes every anchor at zero (delete_confirmed).
#ifndef ANCHORING_ANCHORS_ANCHORER_H_
#define ANCHORING_ANCHORS_ANCHORER_H_

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "anchoring/anchors/anchor.h"
#include "anchoring/core/percept.h"

namespace anchoring::anchors {

struct AnchorerOptions {
  double th_obj = 0.3;  // §3.2
  double th_pos = 0.9;  // §3.2
  Duration lifespan = std::chrono::milliseconds(2500);  // §4.4
  enum class Assignment { kOneToOne, kPaper };
  Assignment assignment = Assignment::kOneToOne;
  /// The paper deletes every anchor whose lifespan runs out; by default a
  /// confirmed anchor becomes lost instead, and can be re-acquired later.
  bool delete_confirmed = false;
  /// An anchor observed over this span (first to last sighting) is confirmed.
  Duration confirm_after = std::chrono::seconds(1);
  /// Samples of each volatile attribute kept in memory per anchor (the store keeps all).
  std::size_t samples_in_memory = 300;
};

/// Adds a volatile attribute to every anchor: its name and how to measure it
/// from a percept (nullopt when the percept does not tell).
class VolatileAttributeExtractor {
 public:
  virtual ~VolatileAttributeExtractor() = default;
  virtual std::string name() const = 0;
  virtual std::optional<std::vector<float>> Extract(const Percept& percept) const = 0;
};

/// "coffee_mug" -> "coffee-mug-3": the paper's symbol style ("coffee-mug-1").
std::string MakeSymbol(const std::string& category, std::uint64_t number);
/// "coffee-mug-3" -> "coffee_mug": the category an anchor had when it was
/// acquired (hyphens read as underscores). "" for a symbol without a number.
std::string CategoryOfSymbol(const std::string& symbol);

class Anchorer {
 public:
  /// Throws ProgrammerError when a threshold is outside (0, 1) or the lifespan is not positive.
  explicit Anchorer(AnchorerOptions options,
                    std::vector<std::unique_ptr<VolatileAttributeExtractor>> extra_attributes = {});

  AnchorDelta Update(const PerceptSet& percepts);

  std::shared_ptr<const AnchorSet> snapshot() const { return snapshot_; }

  /// Feedback from action recognition (paper §4.4, affordance/feedback.h):
  /// `fragment` and `into` were one object, whose track broke. `into` takes
  /// the fragment's observations: its position samples (appended, and in the
  /// delta as samples of `into`, so the history holds the whole trajectory),
  /// its category evidence (distributions averaged, weighted by their
  /// observations), its tracker binding and its lifespan; the fragment is
  /// removed. The delta has one merge event, on the fragment, with details
  /// {"into": into} plus `details`. kNotFound naming the missing anchor;
  /// kInvalidArgument when they are the same anchor or `into`'s last sample
  /// is not older than the fragment's first (two anchors seen at once are
  /// two objects).
  /// `category`, when given, is the survivor's category as feedback chose
  /// it: if the merged distribution's top is that category, the category is
  /// decided (as Relabel decides it); otherwise the caller relabels.
  Result<AnchorDelta> Merge(const AnchorId& fragment, const AnchorId& into, Time stamp,
                            std::map<std::string, std::string> details = {}, const std::string& category = "");
  /// Feedback: the anchor's category is `category` (e.g. the one that affords
  /// the recognised action). Its distribution gives `category` the highest
  /// mean by kRelabelMargin, and the category is decided
  /// (Anchor::category_decided): later percepts, which the classifier reads
  /// as it read the ones the feedback overruled, no longer change it; only
  /// another relabel does. One relabel event {"from", "to"} plus
  /// `details`. kNotFound; kInvalidArgument for an empty category or the
  /// category it already has.
  Result<AnchorDelta> Relabel(const AnchorId& id, const std::string& category, Time stamp,
                              std::map<std::string, std::string> details = {});
  static constexpr double kRelabelMargin = 0.1;

  /// Continues from a previous run (the history store's last state): anchors
  /// come back as lost, without tracker bindings; counters keep symbols unique.
  void Restore(std::vector<Anchor> anchors, std::map<std::string, std::uint64_t> symbol_counters);
  const std::map<std::string, std::uint64_t>& symbol_counters() const { return counters_; }
  const AnchorerOptions& options() const { return options_; }

 private:
  void Observe(Anchor& anchor, const Percept& percept, Time stamp, AnchorDelta& delta);
  void Publish(Time stamp);

  AnchorerOptions options_;
  std::vector<std::unique_ptr<VolatileAttributeExtractor>> extra_attributes_;
  std::vector<Anchor> anchors_;
  std::map<std::string, std::uint64_t> counters_;
  std::unordered_map<TrackId, AnchorId> track_to_anchor_;
  std::optional<Time> last_stamp_;
  std::shared_ptr<const AnchorSet> snapshot_;
};

}  // namespace anchoring::anchors

#endif  // ANCHORING_ANCHORS_ANCHORER_H_
