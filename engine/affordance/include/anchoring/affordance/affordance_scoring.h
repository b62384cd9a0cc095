// Affordance scoring over the edges of a concept (paper §4.4): the one rule
// that KnowledgeBase (offline edges) and ConceptNet (upstream or cached
// edges) both apply, so that an answer means the same whatever its source.
//
// Evidence is an edge from the concept whose other end names the action,
// matched by stem, in UsedFor, CapableOf, ReceivesAction (weight 1, 1, 0.8)
// or RelatedTo (0.5, either direction); and the same evidence of the
// concepts it IsA, one hop, discounted by 0.8. score = 1 - exp(-sum(relation
// weight x edge weight x discount)); affords when score >= 0.5.
//
// Pure functions of values; thread-safe.
#ifndef ANCHORING_AFFORDANCE_AFFORDANCE_SCORING_H_
#define ANCHORING_AFFORDANCE_AFFORDANCE_SCORING_H_

#include <string>
#include <vector>

#include "anchoring/affordance/knowledge_base.h"
#include "anchoring/core/status.h"

namespace anchoring::affordance {

/// The edges of one concept (any order of relations; only the evidence
/// relations and, for the concept asked about, IsA are read).
struct ConceptEdges {
  std::string concept_uri;  // /c/en/spoon
  std::vector<Edge> edges;
};

/// The stem of an action ("stirring" -> "stir"); an action given as a URI
/// (/c/en/stir) is read by its term. kInvalidArgument (field "action") when
/// it has no word.
Result<std::string> ActionStem(const std::string& action);

/// "/c/en/spoon/n/wn" -> "/c/en/spoon"; anything else unchanged.
std::string ConceptOf(const std::string& uri);

/// The English concepts that `concept_uri` IsA among `edges`, distinct, in
/// edge order, without the concept itself.
std::vector<std::string> IsAParents(const std::string& concept_uri, const std::vector<Edge>& edges);

/// Scores `subject` (the concept asked about) for the action of `action_stem`, with the evidence of
/// the given IsA parents (one hop, x 0.8). Edges are taken in the order
/// given; ties keep it. At most 20 evidence edges are kept, strongest first.
Affordance ScoreAffordance(const ConceptEdges& subject, const std::string& action_stem,
                           const std::vector<ConceptEdges>& parents);

}  // namespace anchoring::affordance

#endif  // ANCHORING_AFFORDANCE_AFFORDANCE_SCORING_H_
