// The offline ConceptNet knowledge base (paper §4.4): ConceptNet 5 edges in
// SQLite, in the same database file as the history (its own tables, created
// on open), loaded from ConceptNet's official assertions dump or from the
// flattened CSV of ../shared/data/conceptnet, and queried as ConceptNet's API
// is: edges by start, end, rel, node and other.
//
// Affordance: does a concept afford an action ("wooden spoon" / "stir")?
// Evidence is an edge from the concept whose other end names the action,
// matched by stem ("stir", "stirring", "stir soup", "cooling liquid by
// stirring"), in UsedFor, CapableOf, ReceivesAction (weight 1, 1, 0.8) or
// RelatedTo (0.5, either direction); and the same evidence of the concepts
// it IsA, one hop, discounted by 0.8 ("wooden spoon" IsA "spoon"). The score
// is 1 - exp(-sum(relation weight x edge weight x discount)), in [0, 1); it
// affords when the score is at least 0.5 (one UsedFor edge of weight 1 gives
// 0.63). A concept with no evidence scores 0: "nematode" does not afford
// "stir".
//
// Thread-safety: const methods may run on several threads (one connection
// per call); Import is not concurrent with itself.
#ifndef ANCHORING_AFFORDANCE_KNOWLEDGE_BASE_H_
#define ANCHORING_AFFORDANCE_KNOWLEDGE_BASE_H_

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "anchoring/core/status.h"

namespace anchoring::affordance {

/// ConceptNet's JSON-LD edge, flattened.
struct Edge {
  std::string uri;           // "/a/[/r/UsedFor/,/c/en/spoon/,/c/en/stir_soup/]"
  std::string rel;           // "/r/UsedFor"
  std::string start, end;    // node URIs as given ("/c/en/spoon/n/wn/artifact")
  std::string start_label, end_label;
  double weight = 1.0;
  std::string surface_text;  // "[[a spoon]] is for [[stirring coffee]]", may be empty
  std::string dataset, license;
};

/// ConceptNet's /query parameters; each optional; node matches start or end,
/// other the opposite end of node. A node URI of three segments (/c/en/spoon)
/// matches every sense under it (/c/en/spoon/n/...), as the API does.
struct EdgeQuery {
  std::optional<std::string> start, end, rel, node, other;
  std::size_t limit = 50;
};

struct ImportStats {
  std::string format;            // "assertions" or "flattened"
  std::uint64_t files = 0, rows = 0, imported = 0, duplicates = 0;
  std::uint64_t skipped = 0;  // no English end, or not to a /c/ node (ExternalURL)
};

struct Affordance {
  std::string concept_uri;  // /c/en/wooden_spoon
  std::string action_stem;  // "stir"
  bool affords = false;
  double score = 0;
  std::vector<Edge> edges;      // the evidence, strongest first
  std::vector<std::string> via; // the IsA parents whose evidence counted
};

/// "/c/en/wooden_spoon" from "wooden spoon", "Wooden_Spoon", "/c/en/wooden_spoon/n".
std::string ConceptUri(const std::string& text);
/// A crude English stem for matching actions: "stirring" -> "stir", "slice" and
/// "slicing" -> "slic", "cuts" -> "cut".
std::string Stem(const std::string& word);

class KnowledgeBase {
 public:
  /// Opens (creating its tables if needed) the database at `path`.
  /// kUnavailable when it cannot be opened, kDataLoss when it is not SQLite.
  static Result<std::unique_ptr<KnowledgeBase>> Open(const std::string& path);
  ~KnowledgeBase();

  /// Loads one file, or every .csv / .tsv file of a folder: the assertions
  /// dump (tab-separated uri, rel, start, end, JSON info) or the flattened CSV
  /// (header subject,subject_id,relation,object,object_id,surface_text,weight),
  /// told apart by the first line. Edges with no English end, or whose end
  /// is not a /c/ node (ExternalURL), are skipped; an edge already there (same URI) is counted as a duplicate. One
  /// transaction per file: a malformed file (DataLoss naming its line) adds
  /// nothing.
  Result<ImportStats> Import(const std::filesystem::path& file_or_folder);

  Result<std::vector<Edge>> Query(const EdgeQuery& query) const;
  Result<Affordance> Affords(const std::string& term, const std::string& action) const;
  /// The paper's Table 3 question: the concepts that afford an action, best first.
  Result<std::vector<Affordance>> AffordingConcepts(const std::string& action, std::size_t limit) const;
  Result<std::uint64_t> EdgeCount() const;
  /// Relatedness of two concepts from the graph alone (no embedding at hand):
  /// 1 - (1 - direct)(1 - shared), where direct = 1 - exp(-sum of the weights
  /// of the edges between them) and shared = the Jaccard index of their
  /// English neighbour sets; 1 for a concept with itself, 0 for strangers.
  /// In [0, 1] (ConceptNet's own, from embeddings, is in [-1, 1]).
  Result<double> Relatedness(const std::string& a, const std::string& b) const;

  struct Impl;

 private:
  explicit KnowledgeBase(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace anchoring::affordance

#endif  // ANCHORING_AFFORDANCE_KNOWLEDGE_BASE_H_
