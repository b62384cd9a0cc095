#include "anchoring/affordance/affordance_scoring.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "text.h"

namespace anchoring::affordance {

namespace {

using internal::Concept;
using internal::English;
using internal::NamesAction;
using internal::TermLabel;
using internal::Words;

// The relations that carry affordance evidence, and their weights.
const std::map<std::string, double>& EvidenceRelations() {
  static const std::map<std::string, double> kRelations = {
      {"/r/UsedFor", 1.0}, {"/r/CapableOf", 1.0}, {"/r/ReceivesAction", 0.8}, {"/r/RelatedTo", 0.5}};
  return kRelations;
}
constexpr double kIsADiscount = 0.8;
constexpr double kAffordsAt = 0.5;
constexpr std::size_t kMaxEvidenceEdges = 20;

// The evidence that `c` affords the action of `stem`: (edge, contribution).
// Outgoing edges first, then incoming RelatedTo edges, each in the order given.
void Evidence(const ConceptEdges& c, const std::string& stem, double discount,
              std::vector<std::pair<Edge, double>>* out) {
  const auto& relations = EvidenceRelations();
  for (const Edge& e : c.edges) {
    const auto r = relations.find(e.rel);
    if (r == relations.end() || Concept(e.start) != c.concept_uri) continue;
    if (NamesAction(e.end_label, stem) || NamesAction(TermLabel(e.end), stem))
      out->emplace_back(e, r->second * e.weight * discount);
  }
  for (const Edge& e : c.edges) {
    if (e.rel != "/r/RelatedTo" || Concept(e.end) != c.concept_uri) continue;
    if (NamesAction(e.start_label, stem) || NamesAction(TermLabel(e.start), stem))
      out->emplace_back(e, relations.at(e.rel) * e.weight * discount);
  }
}

}  // namespace

std::string ConceptOf(const std::string& uri) { return Concept(uri); }

Result<std::string> ActionStem(const std::string& action) {
  const std::vector<std::string> words = Words(action.rfind("/c/", 0) == 0 ? TermLabel(action) : action);
  if (words.empty()) return InvalidArgumentError("action '" + action + "' has no word").WithDetail("field", "action");
  return Stem(words.front());
}

std::vector<std::string> IsAParents(const std::string& concept_uri, const std::vector<Edge>& edges) {
  std::vector<std::string> out;
  std::set<std::string> seen = {concept_uri};
  for (const Edge& e : edges) {
    if (e.rel != "/r/IsA" || Concept(e.start) != concept_uri || !English(e.end)) continue;
    const std::string parent = Concept(e.end);
    if (seen.insert(parent).second) out.push_back(parent);
  }
  return out;
}

Affordance ScoreAffordance(const ConceptEdges& subject, const std::string& action_stem,
                           const std::vector<ConceptEdges>& parents) {
  Affordance a;
  a.concept_uri = subject.concept_uri;
  a.action_stem = action_stem;
  std::vector<std::pair<Edge, double>> evidence;
  Evidence(subject, action_stem, 1.0, &evidence);
  for (const ConceptEdges& p : parents) {
    const std::size_t before = evidence.size();
    Evidence(p, action_stem, kIsADiscount, &evidence);
    if (evidence.size() > before) a.via.push_back(p.concept_uri);
  }
  std::stable_sort(evidence.begin(), evidence.end(), [](const auto& x, const auto& y) { return x.second > y.second; });
  double sum = 0;
  for (const auto& [e, c] : evidence) sum += c;
  a.score = 1.0 - std::exp(-sum);
  a.affords = a.score >= kAffordsAt;
  for (std::size_t i = 0; i < evidence.size() && i < kMaxEvidenceEdges; ++i) a.edges.push_back(evidence[i].first);
  return a;
}

}  // namespace anchoring::affordance
