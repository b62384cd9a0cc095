// Feedback from recognised actions into anchoring (paper §4.4): while an
// action is being recognised, decide which anchor is really involved, and
// repair the anchoring errors that a broken track leaves: one object split
// into an old anchor and a new one (the paper's "wooden spoon" whose track
// is lost and a "nematode" acquired in its place, Figures 10B, 11).
//
// Two kinds of knowledge: commonsense (ConceptNet: does category c afford
// action k, how related are two categories) and experience (the action
// model's training episodes: the share of k's episodes done by two
// categories together, learning::Participants). affords(c, k, partner) below
// is the larger of the two.
//
// Per frame, AnchorFeedback::Update:
//  1. Fragment candidates. When a new anchor N appears, each older anchor L
//     that vanished shortly before (L last seen between min_gap_s and
//     max_gap_s before N's first sighting) near where N appears (within
//     reach_m of L's last position) may be the same object: the candidate
//     "L + N", whose trajectory is L's followed by N's, the gap between them
//     filled by linear interpolation (the object was hidden, not gone). A
//     candidate is dropped when L is seen again after N appeared (two
//     objects), or when N is older than candidate_window_s. The classifier
//     must not rule out that N is L: N has L's category, or L's category has
//     at least min_alternative of N's category distribution (the towel that
//     hides a spoon, taken for a cutting board, is no candidate for the
//     spoon). Or the action overrules the classifier (the paper's nematode):
//     N's category never did the announced action with P's, L's did act
//     with P's, N's and P's categories differ (two anchors of one category
//     are more likely one object anchored twice), and the joined reading,
//     weighed by the experience of L's and P's categories (Bayes), names an
//     action they did together with at least min_action_probability; the
//     survivor then carries L's category.
//  2. Candidates from pairs. For each live recognised pair (N, P) whose
//     action A is announced with mean probability >= min_action_probability,
//     and each fragment candidate L + N of an anchor of the pair, the pair
//     "(L + N, P)" is classified by the action model (the recogniser's own
//     online path replayed over the joined trajectory).
//  3. Scores. A reading of a candidate is, for each action k, its mean
//     probability of k plus, for the best of the categories it may carry,
//     affordance_weight x affords(c, k, P's category) + relatedness_weight x
//     related(c, category of P) (0 when unknown; relatedness counts only
//     between different categories); its score is the best reading. N alone
//     carries N's category; "L + N" carries L's or N's, whichever the
//     knowledge favours for its action (L's on a tie: it saw the object
//     before the break), and gets merge_prior on top: N appearing where L
//     vanished is itself evidence. Decision: merge when "L + N" scores at
//     least as much as N alone.
//  4. Relabel. After a merge, if the survivor's category is not the chosen
//     one, relabel it; either way the category is then decided
//     (Anchor::category_decided: later percepts do not overturn it). Without
//     a fragment, an anchor of a recognised pair whose category does not
//     afford A (score < 0.5) is relabelled to the category of its own
//     distribution (probability >= min_alternative) that affords A best,
//     when that one does (>= 0.5) and is closer kin to P's category than the
//     current one (relatedness, or experience of acting with it): the
//     classifier's second opinion, confirmed by knowledge on both counts.
// A fragment is weighed with each partner at most once a second, until it is
// merged or leaves its window; an anchor is merged or relabelled at most
// once, and the second opinion is asked once per category an anchor has (a
// bottle read as a bottle at first and as a spoon later is asked again).
//
// Inputs:  the anchor set after this frame's anchoring, the recogniser's live
//          pairs, the frame's time, and a camera-to-table transform (the
//          action model works in the table frame).
// Outputs: decisions, for the pipeline to apply with Anchorer::Merge and
//          Anchorer::Relabel (which emit the merge and relabel events).
// Not thread-safe: the pipeline thread calls Update.
#ifndef ANCHORING_AFFORDANCE_FEEDBACK_H_
#define ANCHORING_AFFORDANCE_FEEDBACK_H_

#include <Eigen/Core>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "anchoring/affordance/conceptnet.h"
#include "anchoring/affordance/knowledge_base.h"
#include "anchoring/anchors/anchor.h"
#include "anchoring/learning/model.h"
#include "anchoring/learning/recognizer.h"

namespace anchoring::affordance {

struct FeedbackOptions {
  double min_gap_s = 0.1;
  double max_gap_s = 5.0;
  double reach_m = 0.35;
  double candidate_window_s = 15.0;
  double min_action_probability = 0.5;
  int min_samples = 5;  // of the live pair, before it is acted on
  double affordance_weight = 1.0;
  double relatedness_weight = 0.5;
  double min_alternative = 0.15;
  /// The merge's prior: N appearing where L vanished is itself evidence.
  double merge_prior = 0.3;
  std::vector<std::string> ignored_categories = {"hand"};
  learning::RecognizerOptions recognizer;  // for classifying merged candidates
};

struct FeedbackDecision {
  enum class Kind { kMerge, kRelabel };
  Kind kind = Kind::kMerge;
  AnchorId anchor;        // merge: the fragment that goes (N); relabel: the anchor
  AnchorId into;          // merge: the anchor it joins (L)
  std::string category;   // relabel: the new category
  std::string action;     // the recognised action that decided it
  std::string partner;    // the pair's other anchor
  double score = 0;       // the winning candidate's score
  double alternative = 0; // the losing one's
};
const char* FeedbackDecisionName(FeedbackDecision::Kind kind);  // "merge", "relabel"

/// Commonsense knowledge, asked by category name ("wooden_spoon"): does it
/// afford the action (score in [0, 1]), how related are two concepts (in
/// [0, 1]). Either may be empty: the term is then 0.
struct CommonSense {
  std::function<double(const std::string& category, const std::string& action)> affords;
  std::function<double(const std::string& a, const std::string& b)> related;
};

/// Commonsense from the offline base (KnowledgeBase::Affords score and the
/// graph relatedness); an error counts as 0. `base` must outlive the result.
CommonSense CommonSenseOf(const KnowledgeBase& base);
/// From the daemon's service, never waiting for upstream (the cache or the
/// offline base answers); upstream's relatedness, in [-1, 1], is floored at
/// 0. `service` must outlive the result.
CommonSense CommonSenseOf(const ConceptNet& service);

class AnchorFeedback {
 public:
  /// `model` must be fitted (the recogniser's model). Throws ProgrammerError for a null model.
  AnchorFeedback(std::shared_ptr<const learning::LoadedModel> model, CommonSense knowledge,
                 FeedbackOptions options = {});

  std::vector<FeedbackDecision> Update(const anchors::AnchorSet& anchors,
                                       const std::vector<learning::PairRecognition>& live, Time stamp,
                                       const std::function<Eigen::Vector3f(const Eigen::Vector3f&)>& to_table);

  /// The action model's reading of one pair of trajectories (table frame,
  /// seconds), replayed through the recogniser: the pair that `a`'s motion
  /// starts with `b`, at its end; nullopt when none starts.
  std::optional<learning::PairRecognition> ClassifyPair(
      const std::vector<std::pair<double, Eigen::Vector3f>>& a, const std::string& a_category,
      const std::vector<std::pair<double, Eigen::Vector3f>>& b, const std::string& b_category) const;

 private:
  struct Fragment {
    AnchorId newer;
    std::vector<AnchorId> older;  // nearest first
    Time appeared{};
  };
  /// Whether the category affords the action with the partner's, in [0, 1]:
  /// the larger of commonsense's answer (for the category and action) and
  /// the action model's experience (the share of the action's training
  /// episodes done by the two categories).
  double Affords(const std::string& category, const std::string& action, const std::string& partner);
  /// The most the action model's experience has of the two categories doing an action together.
  double Experience(const std::string& category, const std::string& partner) const;
  double Knowledge(const std::string& category, const std::string& action, const std::string& partner_category);
  /// max over actions k of probabilities[k] + the best Knowledge of `categories` for k; and that k.
  std::pair<double, int> BestReading(const Eigen::VectorXf& probabilities, const std::vector<std::string>& categories,
                                     const std::string& partner_category);

  std::shared_ptr<const learning::LoadedModel> model_;
  CommonSense knowledge_;
  FeedbackOptions options_;
  std::set<AnchorId> known_;    // anchors seen by Update
  std::set<AnchorId> decided_;  // anchors already merged or relabelled (or judged)
  std::map<AnchorId, Fragment> fragments_;
  // seconds: when a fragment's merge was last weighed, per (fragment, partner)
  std::map<std::pair<AnchorId, AnchorId>, double> last_tried_;
  std::map<AnchorId, std::string> asked_;  // the category each anchor's second opinion was last asked for
  std::map<std::pair<std::string, std::string>, double> affords_cache_, related_cache_;
};

}  // namespace anchoring::affordance

#endif  // ANCHORING_AFFORDANCE_FEEDBACK_H_
