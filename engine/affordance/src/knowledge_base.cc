#include "anchoring/affordance/knowledge_base.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>

#include "anchoring/affordance/affordance_scoring.h"
#include "anchoring/storage/sqlite.h"
#include "text.h"

namespace anchoring::affordance {

extern const char* const kConceptNetSchema;  // conceptnet_schema.cc, generated from schema/sql/conceptnet.sql

namespace {

using storage::Database;
using storage::Statement;

using internal::Concept;
using internal::English;
using internal::NamesAction;
using internal::Split;
using internal::TermLabel;
using internal::Words;

// One CSV line (RFC 4180 quoting, no line breaks inside fields).
Result<std::vector<std::string>> CsvFields(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cur += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  if (quoted) return DataLossError("unterminated quote");
  out.push_back(cur);
  return out;
}

constexpr const char* kFlattenedHeader = "subject,subject_id,relation,object,object_id,surface_text,weight";

}  // namespace

std::string ConceptUri(const std::string& text) {
  if (text.rfind("/c/", 0) == 0) return Concept(text);
  std::string term;
  for (const std::string& w : Words(text)) term += (term.empty() ? "" : "_") + w;
  return "/c/en/" + term;
}

std::string Stem(const std::string& word) {
  std::string w;
  for (char c : word)
    if (std::isalpha(static_cast<unsigned char>(c))) w += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  auto ends = [&](const char* s) {
    const std::size_t n = std::strlen(s);
    return w.size() > n && w.compare(w.size() - n, n, s) == 0;
  };
  auto undouble = [&] {
    const std::size_t n = w.size();
    if (n >= 3 && w[n - 1] == w[n - 2] && !std::strchr("aeiouls", w[n - 1])) w.pop_back();
  };
  if (ends("ing") && w.size() > 5) {
    w.resize(w.size() - 3);
    undouble();
  } else if (ends("ed") && w.size() > 4) {
    w.resize(w.size() - 2);
    undouble();
  } else if (ends("es") && w.size() > 4) {
    w.resize(w.size() - 2);
  } else if (ends("s") && !ends("ss") && w.size() > 3) {
    w.pop_back();
  }
  if (ends("e") && w.size() > 3) w.pop_back();
  return w;
}

struct KnowledgeBase::Impl {
  mutable std::mutex mutex;  // guards db (one connection)
  Database db;

  Result<std::vector<Edge>> Select(const std::string& where, const std::vector<std::string>& args,
                                   std::size_t limit) const {
    Statement s;
    ANCHORING_RETURN_IF_ERROR(s.Prepare(db,
                                        "SELECT uri, rel, start, end, start_label, end_label, weight, surface_text, "
                                        "dataset, license FROM conceptnet_edges WHERE " +
                                            where + " ORDER BY weight DESC, uri LIMIT ?"));
    int i = 1;
    for (const std::string& a : args) s.Bind(i++, a);
    s.Bind(i, static_cast<std::int64_t>(limit));
    std::vector<Edge> out;
    Status status;
    while (s.Step(&status)) {
      Edge e;
      e.uri = s.Text(0);
      e.rel = s.Text(1);
      e.start = s.Text(2);
      e.end = s.Text(3);
      e.start_label = s.Text(4);
      e.end_label = s.Text(5);
      e.weight = s.Real(6);
      e.surface_text = s.Text(7);
      e.dataset = s.Text(8);
      e.license = s.Text(9);
      out.push_back(std::move(e));
    }
    if (!status.ok()) return status;
    return out;
  }

  // The edges that can be evidence for `concept_uri`: outgoing evidence
  // relations, then incoming RelatedTo (affordance_scoring.h reads them).
  Result<ConceptEdges> EvidenceEdges(const std::string& concept_uri) const {
    ConceptEdges c;
    c.concept_uri = concept_uri;
    ANCHORING_ASSIGN_OR_RETURN(
        c.edges,
        Select("start_concept = ? AND rel IN ('/r/UsedFor', '/r/CapableOf', '/r/ReceivesAction', '/r/RelatedTo')",
               {concept_uri}, 100000));
    ANCHORING_ASSIGN_OR_RETURN(std::vector<Edge> to, Select("end_concept = ? AND rel = '/r/RelatedTo'", {concept_uri}, 100000));
    for (Edge& e : to) c.edges.push_back(std::move(e));
    return c;
  }

  Result<Affordance> Affords(const std::string& concept_text, const std::string& action) const {
    ANCHORING_ASSIGN_OR_RETURN(const std::string stem, ActionStem(action));
    const std::string concept_uri = ConceptUri(concept_text);
    if (concept_uri == "/c/en/") return InvalidArgumentError("concept '" + concept_text + "' has no word").WithDetail("field", "concept");
    ANCHORING_ASSIGN_OR_RETURN(ConceptEdges concept_edges, EvidenceEdges(concept_uri));
    ANCHORING_ASSIGN_OR_RETURN(std::vector<Edge> isa,
                               Select("start_concept = ? AND rel = '/r/IsA' AND end_concept LIKE '/c/en/%'",
                                      {concept_uri}, 100000));
    std::vector<ConceptEdges> parents;
    for (const std::string& parent : IsAParents(concept_uri, isa)) {
      ANCHORING_ASSIGN_OR_RETURN(ConceptEdges p, EvidenceEdges(parent));
      parents.push_back(std::move(p));
    }
    return ScoreAffordance(concept_edges, stem, parents);
  }
};

KnowledgeBase::KnowledgeBase(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
KnowledgeBase::~KnowledgeBase() = default;

Result<std::unique_ptr<KnowledgeBase>> KnowledgeBase::Open(const std::string& path) {
  auto impl = std::make_unique<Impl>();
  ANCHORING_RETURN_IF_ERROR(impl->db.Open(path, false));
  ANCHORING_RETURN_IF_ERROR(impl->db.Exec(kConceptNetSchema, "cannot create the ConceptNet tables in '" + path + "'"));
  return std::unique_ptr<KnowledgeBase>(new KnowledgeBase(std::move(impl)));
}

Result<ImportStats> KnowledgeBase::Import(const std::filesystem::path& source) {
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  if (std::filesystem::is_directory(source, ec)) {
    for (const auto& entry : std::filesystem::directory_iterator(source, ec))
      if (entry.is_regular_file() && (entry.path().extension() == ".csv" || entry.path().extension() == ".tsv"))
        files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    if (files.empty()) return NotFoundError("conceptnet: no .csv or .tsv file in " + source.string());
  } else if (std::filesystem::is_regular_file(source, ec)) {
    files.push_back(source);
  } else {
    return NotFoundError("conceptnet: no file or folder " + source.string());
  }
  std::lock_guard lock(impl_->mutex);
  ImportStats stats;
  Statement insert;
  ANCHORING_RETURN_IF_ERROR(insert.Prepare(
      impl_->db,
      "INSERT OR IGNORE INTO conceptnet_edges (uri, rel, start, end, start_concept, end_concept, start_label, "
      "end_label, weight, surface_text, dataset, license) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)"));
  for (const std::filesystem::path& file : files) {
    std::ifstream in(file);
    if (!in) return UnavailableError("conceptnet: cannot read " + file.string());
    std::string line;
    if (!std::getline(in, line)) continue;  // empty file
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const bool flattened = line == kFlattenedHeader;
    const std::string format = flattened ? "flattened" : "assertions";
    if (!stats.format.empty() && stats.format != format) stats.format = "mixed";
    else stats.format = format;
    ANCHORING_RETURN_IF_ERROR(impl_->db.Exec("BEGIN IMMEDIATE", "cannot begin an import"));
    auto fail = [&](std::uint64_t n, const std::string& what) {
      (void)impl_->db.Exec("ROLLBACK", "cannot roll back an import");
      return DataLossError("conceptnet: " + file.string() + " line " + std::to_string(n) + ": " + what);
    };
    std::uint64_t n = flattened ? 1 : 0;
    bool first = !flattened;  // the assertions dump has no header: the first line is data
    while (first || std::getline(in, line)) {
      first = false;
      ++n;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.empty()) continue;
      ++stats.rows;
      Edge e;
      if (flattened) {
        Result<std::vector<std::string>> f = CsvFields(line);
        if (!f.ok()) return fail(n, f.status().message());
        if (f->size() != 7) return fail(n, std::to_string(f->size()) + " fields, expected 7 (" + kFlattenedHeader + ")");
        e.start_label = (*f)[0];
        e.start = (*f)[1];
        e.rel = "/r/" + (*f)[2];
        e.end_label = (*f)[3];
        e.end = (*f)[4];
        e.surface_text = (*f)[5];
        try {
          e.weight = std::stod((*f)[6]);
        } catch (const std::exception&) {
          return fail(n, "weight '" + (*f)[6] + "' is not a number");
        }
        e.uri = "/a/[" + e.rel + "/," + e.start + "/," + e.end + "/]";
      } else {
        const std::vector<std::string> f = Split(line, '\t');
        if (f.size() != 5)
          return fail(n, std::to_string(f.size()) + " tab-separated fields, expected 5 (uri, rel, start, end, info) "
                         "or the header " + kFlattenedHeader);
        e.uri = f[0];
        e.rel = f[1];
        e.start = f[2];
        e.end = f[3];
        const nlohmann::json info = nlohmann::json::parse(f[4], nullptr, false);
        if (!info.is_object()) return fail(n, "the info column is not a JSON object");
        e.weight = info.value("weight", 1.0);
        e.surface_text = info.value("surfaceText", "");
        e.dataset = info.value("dataset", "");
        e.license = info.value("license", "");
        e.start_label = info.value("surfaceStart", TermLabel(e.start));
        e.end_label = info.value("surfaceEnd", TermLabel(e.end));
      }
      if (e.rel.rfind("/r/", 0) != 0 || e.start.rfind("/c/", 0) != 0)
        return fail(n, "not an edge from a /c/ node with a /r/ relation");
      if (e.end.rfind("/c/", 0) != 0 || (!English(e.start) && !English(e.end))) {  // ExternalURL links, other languages
        ++stats.skipped;
        continue;
      }
      insert.Bind(1, e.uri);
      insert.Bind(2, e.rel);
      insert.Bind(3, e.start);
      insert.Bind(4, e.end);
      insert.Bind(5, Concept(e.start));
      insert.Bind(6, Concept(e.end));
      insert.Bind(7, e.start_label);
      insert.Bind(8, e.end_label);
      insert.Bind(9, e.weight);
      insert.Bind(10, e.surface_text);
      insert.Bind(11, e.dataset);
      insert.Bind(12, e.license);
      if (Status s = insert.Run(); !s.ok()) return fail(n, s.message());
      if (sqlite3_changes(impl_->db.get()) > 0) ++stats.imported;
      else ++stats.duplicates;
    }
    ANCHORING_RETURN_IF_ERROR(impl_->db.Exec("COMMIT", "cannot commit an import"));
    ++stats.files;
  }
  return stats;
}

Result<std::vector<Edge>> KnowledgeBase::Query(const EdgeQuery& q) const {
  // A node condition: a three-segment concept URI matches its senses too.
  std::string where = "1";
  std::vector<std::string> args;
  auto node = [&](const std::string& column, const std::string& uri) {
    if (Concept(uri) == uri) {
      args.push_back(uri);
      return column + "_concept = ?";
    }
    // Below it: a LIKE prefix, with the URI's own % and _ taken literally.
    std::string prefix;
    for (char c : uri) {
      if (c == '%' || c == '_' || c == '\\') prefix += '\\';
      prefix += c;
    }
    args.push_back(uri);
    args.push_back(prefix + "/%");
    return "(" + column + " = ? OR " + column + " LIKE ? ESCAPE '\\')";
  };
  if (q.start) where += " AND " + node("start", *q.start);
  if (q.end) where += " AND " + node("end", *q.end);
  if (q.rel) {
    where += " AND rel = ?";
    args.push_back(*q.rel);
  }
  if (q.node && q.other) {
    const std::string a1 = node("start", *q.node), b1 = node("end", *q.other);
    const std::string a2 = node("end", *q.node), b2 = node("start", *q.other);
    where += " AND ((" + a1 + " AND " + b1 + ") OR (" + a2 + " AND " + b2 + "))";
  } else if (q.node) {
    const std::string a = node("start", *q.node), b = node("end", *q.node);
    where += " AND (" + a + " OR " + b + ")";
  } else if (q.other) {
    return InvalidArgumentError("conceptnet: 'other' needs 'node'").WithDetail("field", "other");
  }
  std::lock_guard lock(impl_->mutex);
  return impl_->Select(where, args, q.limit);
}

Result<Affordance> KnowledgeBase::Affords(const std::string& term, const std::string& action) const {
  std::lock_guard lock(impl_->mutex);
  return impl_->Affords(term, action);
}

Result<std::vector<Affordance>> KnowledgeBase::AffordingConcepts(const std::string& action, std::size_t limit) const {
  const std::vector<std::string> words = Words(action);
  if (words.empty()) return InvalidArgumentError("action '" + action + "' has no word").WithDetail("field", "action");
  const std::string stem = Stem(words.front());
  std::lock_guard lock(impl_->mutex);
  // Candidates: the English concepts at the near end of an evidence edge whose
  // far end's label contains the stem; then each is scored as Affords does.
  ANCHORING_ASSIGN_OR_RETURN(
      std::vector<Edge> edges,
      impl_->Select("rel IN ('/r/UsedFor', '/r/CapableOf', '/r/ReceivesAction', '/r/RelatedTo') AND "
                    "(end_label LIKE ? OR start_label LIKE ?)",
                    {"%" + stem + "%", "%" + stem + "%"}, 100000));
  std::set<std::string> candidates;
  for (const Edge& e : edges) {
    if (English(e.start) && NamesAction(e.end_label, stem)) candidates.insert(Concept(e.start));
    if (e.rel == "/r/RelatedTo" && English(e.end) && NamesAction(e.start_label, stem)) candidates.insert(Concept(e.end));
  }
  std::vector<Affordance> out;
  for (const std::string& c : candidates) {
    ANCHORING_ASSIGN_OR_RETURN(Affordance a, impl_->Affords(c, action));
    if (a.score > 0) out.push_back(std::move(a));
  }
  std::stable_sort(out.begin(), out.end(), [](const Affordance& x, const Affordance& y) { return x.score > y.score; });
  if (out.size() > limit) out.resize(limit);
  return out;
}

Result<double> KnowledgeBase::Relatedness(const std::string& a_text, const std::string& b_text) const {
  const std::string a = ConceptUri(a_text), b = ConceptUri(b_text);
  for (const auto& [name, uri] : {std::pair{"node1", a}, {"node2", b}})
    if (uri == "/c/en/") return InvalidArgumentError(std::string("'") + name + "' has no word").WithDetail("field", name);
  if (a == b) return 1.0;
  std::lock_guard lock(impl_->mutex);
  auto neighbours = [&](const std::string& c) -> Result<std::set<std::string>> {
    ANCHORING_ASSIGN_OR_RETURN(std::vector<Edge> edges,
                               impl_->Select("start_concept = ? OR end_concept = ?", {c, c}, 100000));
    std::set<std::string> out;
    for (const Edge& e : edges) {
      const std::string other = Concept(e.start) == c ? Concept(e.end) : Concept(e.start);
      if (English(other) && other != c) out.insert(other);
    }
    return out;
  };
  ANCHORING_ASSIGN_OR_RETURN(std::set<std::string> na, neighbours(a));
  ANCHORING_ASSIGN_OR_RETURN(std::set<std::string> nb, neighbours(b));
  std::size_t common = 0;
  for (const std::string& x : na) common += nb.count(x);
  const std::size_t all = na.size() + nb.size() - common;
  const double shared = all > 0 ? static_cast<double>(common) / static_cast<double>(all) : 0.0;
  ANCHORING_ASSIGN_OR_RETURN(std::vector<Edge> between,
                             impl_->Select("(start_concept = ? AND end_concept = ?) OR (start_concept = ? AND end_concept = ?)",
                                           {a, b, b, a}, 100000));
  double weight = 0;
  for (const Edge& e : between) weight += e.weight;
  const double direct = 1.0 - std::exp(-weight);
  return 1.0 - (1.0 - direct) * (1.0 - shared);
}

Result<std::uint64_t> KnowledgeBase::EdgeCount() const {
  std::lock_guard lock(impl_->mutex);
  Statement s;
  ANCHORING_RETURN_IF_ERROR(s.Prepare(impl_->db, "SELECT COUNT(*) FROM conceptnet_edges"));
  Status status;
  if (!s.Step(&status)) return status.ok() ? InternalError("conceptnet: COUNT gave no row") : status;
  return static_cast<std::uint64_t>(s.Int(0));
}

}  // namespace anchoring::affordance
