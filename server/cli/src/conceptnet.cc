// anchord conceptnet: the offline ConceptNet knowledge base (paper §4.4) in
// the daemon's database file (affordance/knowledge_base.h).
//
//   conceptnet import FILE|DIR [--db PATH]   load the assertions dump or the flattened CSV
//   conceptnet affords CONCEPT ACTION        does it? score, evidence edges
//   conceptnet related A B                   relatedness from the graph
//   conceptnet top ACTION [--limit N]        which concepts afford ACTION (Table 3)
//   conceptnet query [--node --other --start --end --rel --limit]
#include <cstdio>
#include <iostream>

#include "anchoring/affordance/knowledge_base.h"
#include "commands.h"
#include "config.h"

namespace anchoring::cli {

po::options_description ConceptNetFlags() {
  po::options_description d;
  d.add_options()
      ("args", po::value<std::vector<std::string>>()->multitoken(),
       "import FILE|DIR, affords CONCEPT ACTION, related A B, top ACTION or query")
      ("db", po::value<std::string>(), "the database (default DATA_DIR/anchord.db, the one serve uses)")
      ("data-dir", po::value<std::string>(), "where anchord keeps its files (default $XDG_DATA_HOME/anchord)")
      ("limit", po::value<int>()->default_value(10), "top, query: at most this many answers (1-1000)")
      ("node", po::value<std::string>(), "query: edges with this node at either end (/c/en/spoon)")
      ("other", po::value<std::string>(), "query: ... and this one at the other end")
      ("start", po::value<std::string>(), "query: edges from this node")
      ("end", po::value<std::string>(), "query: edges to this node")
      ("rel", po::value<std::string>(), "query: edges of this relation (/r/UsedFor)");
  return d;
}

namespace {

void PrintEdge(const affordance::Edge& e) {
  std::printf("  %-16s %-32s -> %-32s %6.2f  %s\n", e.rel.c_str(), e.start.c_str(), e.end.c_str(), e.weight,
              e.surface_text.c_str());
}

void PrintAffordance(const affordance::Affordance& a, const std::string& action, bool edges) {
  std::printf("%s %s %s: score %.3f%s\n", a.concept_uri.c_str(), a.affords ? "affords" : "does not afford",
              action.c_str(), a.score, a.via.empty() ? "" : (" (via " + a.via.front() + ")").c_str());
  if (edges)
    for (const affordance::Edge& e : a.edges) PrintEdge(e);
}

}  // namespace

int RunConceptNet(const po::variables_map& vm) {
  const std::vector<std::string> args =
      vm.count("args") ? vm["args"].as<std::vector<std::string>>() : std::vector<std::string>{};
  if (args.empty()) return UsageError("conceptnet", "say what to do: import FILE|DIR, affords CONCEPT ACTION, top ACTION or query");
  const std::string& what = args[0];
  const std::size_t want = what == "import"    ? 2
                           : what == "affords" ? 3
                           : what == "related" ? 3
                           : what == "top"     ? 2
                           : what == "query"   ? 1
                                               : 0;
  if (want == 0)
    return UsageError("conceptnet", "unknown action '" + what + "'; use import, affords, related, top or query");
  if (args.size() != want)
    return UsageError("conceptnet", what + " takes " + std::to_string(want - 1) + " argument(s), not " +
                                        std::to_string(args.size() - 1));
  const int limit = vm["limit"].as<int>();
  if (limit < 1 || limit > 1000) return UsageError("conceptnet", "--limit must be in [1, 1000]");
  const std::string data_dir = vm.count("data-dir") ? vm["data-dir"].as<std::string>() : DefaultDataDir();
  const std::string db = vm.count("db") ? vm["db"].as<std::string>() : data_dir + "/anchord.db";
  if (db.empty()) return UsageError("conceptnet", "--db is empty");
  if (const auto folder = std::filesystem::path(db).parent_path(); !folder.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(folder, ec);
  }
  Result<std::unique_ptr<affordance::KnowledgeBase>> kb = affordance::KnowledgeBase::Open(db);
  if (!kb.ok()) {
    std::cerr << "anchord conceptnet: " << kb.status().message() << "\n";
    return kExitFailure;
  }
  auto failed = [](const Status& s) {
    std::cerr << "anchord conceptnet: " << s.message() << "\n";
    return s.code() == StatusCode::kInvalidArgument ? kExitUsage : kExitFailure;
  };
  if (what == "import") {
    Result<affordance::ImportStats> stats = (*kb)->Import(args[1]);
    if (!stats.ok()) return failed(stats.status());
    std::printf("imported %llu edges (%s format; %llu files, %llu rows, %llu already there, %llu skipped: no "
                "English end or not a concept) into %s; %llu edges in all\n",
                static_cast<unsigned long long>(stats->imported), stats->format.c_str(),
                static_cast<unsigned long long>(stats->files), static_cast<unsigned long long>(stats->rows),
                static_cast<unsigned long long>(stats->duplicates), static_cast<unsigned long long>(stats->skipped),
                db.c_str(), static_cast<unsigned long long>((*kb)->EdgeCount().value_or(0)));
    return kExitOk;
  }
  if (what == "affords") {
    Result<affordance::Affordance> a = (*kb)->Affords(args[1], args[2]);
    if (!a.ok()) return failed(a.status());
    PrintAffordance(*a, args[2], true);
    return kExitOk;
  }
  if (what == "related") {
    Result<double> r = (*kb)->Relatedness(args[1], args[2]);
    if (!r.ok()) return failed(r.status());
    std::printf("%s ~ %s: %.3f (graph)\n", affordance::ConceptUri(args[1]).c_str(),
                affordance::ConceptUri(args[2]).c_str(), *r);
    return kExitOk;
  }
  if (what == "top") {
    Result<std::vector<affordance::Affordance>> top = (*kb)->AffordingConcepts(args[1], static_cast<std::size_t>(limit));
    if (!top.ok()) return failed(top.status());
    if (top->empty()) std::printf("no concept in %s affords %s\n", db.c_str(), args[1].c_str());
    for (const affordance::Affordance& a : *top) PrintAffordance(a, args[1], false);
    return kExitOk;
  }
  affordance::EdgeQuery q;
  q.limit = static_cast<std::size_t>(limit);
  for (const auto& [flag, field] : {std::pair{"node", &q.node}, {"other", &q.other}, {"start", &q.start},
                                    {"end", &q.end}, {"rel", &q.rel}})
    if (vm.count(flag)) *field = vm[flag].as<std::string>();
  Result<std::vector<affordance::Edge>> edges = (*kb)->Query(q);
  if (!edges.ok()) return failed(edges.status());
  for (const affordance::Edge& e : *edges) PrintEdge(e);
  std::printf("%zu edges\n", edges->size());
  return kExitOk;
}

}  // namespace anchoring::cli
