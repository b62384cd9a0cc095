// Planner queries and labelled episodes (issue 8): the answers behind
// GET /api/v1/query, POST /api/v1/ask and POST /api/v1/sentences, over the
// Engine's thread-safe queries. Every function here may be called from any
// thread; none runs on, or waits for, the pipeline thread.
//
// Roles. Online recognition (paper §4.3) pairs two anchors: the mover (the
// one whose motion started the pair) and the partner. A query names them by
// what they do in the action, from ConceptNet (paper §4.4): the tool is the
// anchor whose category affords the action more (Engine::Affords' score:
// a spoon stirs, a knife slices, a cup pours), the patient the other; on a
// tie (equal scores, or no ConceptNet base) the mover is the tool, because
// the hand moves the tool. "Which anchor is being stirred?" asks for the
// patient of stir, grate and slice, and for the mover of pour and put (what
// is poured or put is what moves); "what is stirring?" for the tool (the
// mover for pour and put).
//
// Score. Each pair scores its classifier probability (the mean over the
// action's samples) times 0.5 + 0.5 max(0, relatedness of the two
// categories), so that of two pairs recognised as stirring the one whose
// objects belong together ranks first; without ConceptNet the score is the
// probability. Both anchors of a pair carry the pair's score.
#ifndef ANCHORING_PIPELINE_PLANNER_H_
#define ANCHORING_PIPELINE_PLANNER_H_

#include <optional>
#include <string>
#include <vector>

#include "anchoring/history/store.h"
#include "anchoring/language/parser.h"
#include "anchoring/learning/experiment.h"
#include "anchoring/perception/description.h"
#include "anchoring/pipeline/engine.h"

namespace anchoring::pipeline {

struct ActionQuery {
  std::string action;               // one of ActionClasses(), or a verb that maps to one
  std::optional<std::string> role;  // "mover", "partner", "tool" or "patient"; all when empty
  std::optional<Time> at;           // a past time (history); now when empty
};

/// One anchor in an answer, with the evidence for it.
struct QueryAnchor {
  AnchorId anchor_id;
  std::string category;
  std::string role;              // "tool" or "patient"
  std::string recognition_role;  // "mover" or "partner"
  AnchorId with;                 // the pair's other anchor
  std::uint64_t action_id = 0;
  std::string phase;             // "live", "finished" or "history"
  double probability = 0;        // the classifier's mean probability of the action
  double score = 0;              // see the header comment
  std::optional<affordance::Sourced<affordance::Affordance>> affordance;    // its category's, for the action
  std::optional<affordance::Sourced<affordance::RelatednessValue>> relatedness;  // between the pair's categories
};

struct QueryAnswer {
  std::string action;
  std::optional<std::string> role;
  std::optional<Time> at;
  std::vector<QueryAnchor> anchors;  // best first
  std::string reason;                // why the list is empty; "" otherwise
};

/// "Which anchor is being stirred?": the anchors of the live pairs whose
/// recognised action (arg-max of the mean) is `query.action`, or of the
/// pairs that were recognised as it at `query.at` (the history's action
/// events: from the frame a pair was announced to its end, with the action
/// of its last event by then; without a history, the engine's finished and
/// live actions, from their first sample). kInvalidArgument (details
/// field "action" and words) for an action that is no class nor a synonym
/// of one; kInvalidArgument naming "role" for another role.
Result<QueryAnswer> QueryAction(const Engine& engine, const ActionQuery& query);

/// POST /api/v1/ask: a parsed question's answer.
struct AskAnswer {
  language::Question question;
  std::optional<QueryAnswer> query;                // kWhichIsActedOn, kWhichActs
  std::vector<history::AnchorRecord> where;        // kWhere: the live anchors of the object's categories
  std::vector<RecognizedAction> doing;             // kDoing: the live actions
  std::string reason;                              // why the answer is empty; "" otherwise
};
/// Parses and answers; the parser's kInvalidArgument (field "question",
/// words) when it cannot. "What is the person/robot doing?" both answer the
/// live actions: recognition does not tell whose hands move.
Result<AskAnswer> Ask(const Engine& engine, const std::string& question);

/// An anchor seen in a time window, for binding.
struct SeenAnchor {
  AnchorId anchor_id;
  std::string category;
  std::size_t samples = 0;  // position samples in the window
  double path_m = 0;        // how far it moved in the window
};
/// Binds a sentence's objects to anchors (pure; the paper's §4.1 matching of
/// the sentence's vocabulary to the anchors' category labels, by hand there):
/// each object to an anchor
/// of its first candidate category that has one, preferring the anchor that
/// moved the most in the window (then the lowest id), never one anchor to
/// two objects. Assigns trajectory slots: the mover is the first of tool,
/// source, patient, target; the partner the next (so the knife moves in
/// "slice the lemon with the knife", the cup in "pour the cup into the
/// bowl"). kInvalidArgument (field "text", words = the phrase) when no seen
/// anchor has any of an object's categories.
Result<std::vector<history::EpisodeAnchor>> BindObjects(const language::ParsedSentence& sentence,
                                                        const std::vector<SeenAnchor>& seen);

/// An episode's trajectory pair for training (pure): the mover's (a) and
/// the partner's (b) position samples at the stamps both have, moved into
/// `table`'s frame (z up, as online recognition sees them), labelled by
/// the action's index in ActionClasses(), group "episode-<id>".
/// kFailedPrecondition when the episode has no mover and partner, or fewer
/// than two common samples.
Result<learning::LabelledTrajectory> EpisodeTrajectory(const history::EpisodeRecord& episode,
                                                       const std::vector<history::PositionRecord>& mover,
                                                       const std::vector<history::PositionRecord>& partner,
                                                       const perception::TableFrame& table);

}  // namespace anchoring::pipeline

#endif  // ANCHORING_PIPELINE_PLANNER_H_
