#include "anchoring/affordance/conceptnet.h"

#include <atomic>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "anchoring/affordance/affordance_scoring.h"
#include "text.h"

namespace anchoring::affordance {

namespace {

using SteadyClock = std::chrono::steady_clock;

bool EdgeRequest(const ConceptNetRequest& r) { return r.path.rfind("/c/", 0) == 0 || r.path == "/query"; }

}  // namespace

const char* SourceName(Source source) {
  switch (source) {
    case Source::kUpstream: return "upstream";
    case Source::kCache: return "cache";
    case Source::kStaleCache: return "stale-cache";
    case Source::kOffline: return "offline";
  }
  return "unknown";
}

Source Weakest(Source a, Source b) { return static_cast<int>(a) > static_cast<int>(b) ? a : b; }

struct ConceptNet::Impl {
  // One upstream request, queued or in flight; callers wait on `done`.
  struct Job {
    ConceptNetRequest request;
    bool prefetch_parents = false;  // an affordance's concept: queue its IsA parents once fetched
    int waiters = 0;                // callers waiting for it now (they ask for the parents themselves)
    bool done = false;
    Status status;
    CacheEntry entry;
  };
  struct Answer {
    CacheEntry entry;
    Source source;
  };

  ConceptNetOptions options;
  const KnowledgeBase* base = nullptr;
  std::unique_ptr<ConceptNetCache> cache;
  std::unique_ptr<ConceptNetClient> client;  // null when offline

  mutable std::mutex mutex;  // guards queue, jobs, stopped
  mutable std::condition_variable work, finished;
  mutable std::deque<std::shared_ptr<Job>> queue;
  mutable std::map<std::string, std::shared_ptr<Job>> jobs;  // by key: queued or in flight
  bool stopped = false;
  std::thread worker;

  mutable std::atomic<std::uint64_t> cache_hits{0}, cache_misses{0}, stale_served{0}, offline_answers{0}, queued{0},
      dropped{0};

  // The job for `request` (an existing one with the same key, else a new
  // one), or null when the queue is full or the service stopped.
  std::shared_ptr<Job> Enqueue(const ConceptNetRequest& request, bool prefetch_parents) const {
    const std::string key = request.key();
    std::lock_guard lock(mutex);
    if (stopped) return nullptr;
    if (const auto it = jobs.find(key); it != jobs.end()) return it->second;
    if (queue.size() >= options.queue_capacity) {
      ++dropped;
      return nullptr;
    }
    auto job = std::make_shared<Job>();
    job->request = request;
    job->prefetch_parents = prefetch_parents;
    jobs[key] = job;
    queue.push_back(job);
    ++queued;
    work.notify_one();
    return job;
  }

  // A fresh cache entry; else the upstream answer if it comes before
  // `deadline`; else a stale entry; else nothing (the offline base answers).
  std::optional<Answer> Lookup(const ConceptNetRequest& request, SteadyClock::time_point deadline,
                               bool prefetch_parents = false) const {
    if (!client) return std::nullopt;
    std::optional<CacheEntry> cached;
    if (Result<std::optional<CacheEntry>> got = cache->Get(request.key()); got.ok()) cached = *got;
    if (cached && !cached->stale) {
      ++cache_hits;
      return Answer{*cached, Source::kCache};
    }
    ++cache_misses;
    if (std::shared_ptr<Job> job = Enqueue(request, prefetch_parents)) {
      std::unique_lock lock(mutex);
      ++job->waiters;
      finished.wait_until(lock, deadline, [&] { return job->done || stopped; });
      --job->waiters;
      if (job->done && job->status.ok()) return Answer{job->entry, Source::kUpstream};
    }
    if (cached) {
      ++stale_served;
      return Answer{*cached, Source::kStaleCache};
    }
    return std::nullopt;
  }

  // Edges of an edge answer; nullopt when the cached body does not parse.
  static std::optional<std::vector<Edge>> EdgesOf(const CacheEntry& entry) {
    if (entry.negative()) return std::vector<Edge>();
    Result<std::vector<Edge>> edges = ParseConceptNetEdges(entry.body);
    if (!edges.ok()) return std::nullopt;
    return std::move(*edges);
  }

  void Run() {
    for (;;) {
      std::shared_ptr<Job> job;
      {
        std::unique_lock lock(mutex);
        work.wait(lock, [&] { return stopped || !queue.empty(); });
        if (stopped) return;
        job = queue.front();
        queue.pop_front();
      }
      Status status;
      CacheEntry entry;
      std::vector<std::string> parents;
      const std::string key = job->request.key();
      Result<std::string> body = client->Fetch(job->request);
      if (body.ok()) {
        // Checked before caching: a body we cannot read is not kept.
        if (EdgeRequest(job->request)) {
          Result<std::vector<Edge>> edges = ParseConceptNetEdges(*body);
          if (!edges.ok()) {
            status = edges.status();
          } else if (edges->empty()) {
            entry.kind = CacheEntryKind::kEmpty;
          } else {
            entry.body = std::move(*body);
            if (job->prefetch_parents) parents = IsAParents(job->request.path, *edges);
          }
        } else {
          Status parsed = job->request.path == "/relatedness" ? ParseConceptNetRelatedness(*body).status()
                                                              : ParseConceptNetUri(*body).status();
          if (parsed.ok()) entry.body = std::move(*body);
          else status = parsed;
        }
      } else if (body.status().code() == StatusCode::kNotFound) {
        entry.kind = CacheEntryKind::kNotFound;
      } else {
        status = body.status();
      }
      if (status.ok()) {
        const auto now = std::chrono::system_clock::now();
        entry.fetched_at = now;
        (void)(entry.negative() ? cache->PutNegative(key, entry.kind, now) : cache->PutPositive(key, entry.body, now));
      }
      {
        std::lock_guard lock(mutex);
        job->done = true;
        job->status = status;
        job->entry = std::move(entry);
        jobs.erase(key);
        // A caller still waiting gets the answer and asks for the parents
        // itself (so its answer is "upstream" throughout); with none (wait
        // 0, or the wait ran out) they are fetched for the next call.
        if (job->waiters > 0) parents.clear();
      }
      finished.notify_all();
      if (parents.size() > options.max_isa_parents) parents.resize(options.max_isa_parents);
      for (const std::string& p : parents) {
        Result<std::optional<CacheEntry>> got = cache->Get(ConceptNetRequest::Node(p, options.node_limit).key());
        if (!got.ok() || !*got || (*got)->stale) Enqueue(ConceptNetRequest::Node(p, options.node_limit), false);
      }
    }
  }

  Status OfflineReady() const {
    ANCHORING_ASSIGN_OR_RETURN(std::uint64_t edges, base->EdgeCount());
    if (edges > 0) return OkStatus();
    return UnavailableError(std::string(client ? "ConceptNet upstream has not answered yet, and " : "") +
                            "the offline ConceptNet base in " + options.db_path +
                            " is empty: import ConceptNet's assertions dump with 'anchord conceptnet import FILE --db " +
                            options.db_path + "'");
  }

  void Stop() {
    {
      std::lock_guard lock(mutex);
      if (stopped) return;
      stopped = true;
    }
    if (client) client->Cancel();
    work.notify_all();
    finished.notify_all();
    if (worker.joinable()) worker.join();
  }
};

ConceptNet::ConceptNet(std::unique_ptr<Impl> impl, std::unique_ptr<KnowledgeBase> base)
    : impl_(std::move(impl)), base_(std::move(base)) {}

ConceptNet::~ConceptNet() { Stop(); }

void ConceptNet::Stop() { impl_->Stop(); }

Result<std::unique_ptr<ConceptNet>> ConceptNet::Open(ConceptNetOptions options) {
  ANCHORING_THROW_UNLESS(options.queue_capacity > 0 && options.node_limit > 0, options.queue_capacity, options.node_limit);
  ANCHORING_ASSIGN_OR_RETURN(std::unique_ptr<KnowledgeBase> base, KnowledgeBase::Open(options.db_path));
  auto impl = std::make_unique<Impl>();
  ANCHORING_ASSIGN_OR_RETURN(impl->cache, ConceptNetCache::Open(options.db_path, options.cache));
  impl->options = options;
  impl->base = base.get();
  if (!options.offline) impl->client = std::make_unique<ConceptNetClient>(options.client);
  Impl* raw = impl.get();
  if (impl->client) impl->worker = std::thread([raw] { raw->Run(); });
  return std::unique_ptr<ConceptNet>(new ConceptNet(std::move(impl), std::move(base)));
}

Result<Sourced<Affordance>> ConceptNet::Affords(const std::string& concept_term, const std::string& action,
                                                std::chrono::milliseconds wait) const {
  ANCHORING_ASSIGN_OR_RETURN(const std::string stem, ActionStem(action));
  const std::string uri = ConceptUri(concept_term);
  if (uri == "/c/en/")
    return InvalidArgumentError("concept '" + concept_term + "' has no word").WithDetail("field", "concept");
  const auto deadline = SteadyClock::now() + wait;
  const std::size_t limit = impl_->options.node_limit;
  if (auto node = impl_->Lookup(ConceptNetRequest::Node(uri, limit), deadline, /*prefetch_parents=*/true)) {
    if (std::optional<std::vector<Edge>> edges = Impl::EdgesOf(node->entry)) {
      Source source = node->source;
      std::vector<std::string> parents = IsAParents(uri, *edges);
      if (parents.size() > impl_->options.max_isa_parents) parents.resize(impl_->options.max_isa_parents);
      std::vector<ConceptEdges> parent_edges;
      bool complete = true;
      for (const std::string& p : parents) {
        // Every parent is asked (queued) even after one is missing, so that
        // the next call finds them all.
        std::optional<Impl::Answer> a = impl_->Lookup(ConceptNetRequest::Node(p, limit), deadline);
        std::optional<std::vector<Edge>> pe = a ? Impl::EdgesOf(a->entry) : std::nullopt;
        if (!pe) {
          complete = false;
          continue;
        }
        source = Weakest(source, a->source);
        parent_edges.push_back({p, std::move(*pe)});
      }
      if (complete) return Sourced<Affordance>{ScoreAffordance({uri, std::move(*edges)}, stem, parent_edges), source};
    }
  }
  ANCHORING_RETURN_IF_ERROR(impl_->OfflineReady());
  ++impl_->offline_answers;
  ANCHORING_ASSIGN_OR_RETURN(Affordance a, base_->Affords(concept_term, action));
  return Sourced<Affordance>{std::move(a), Source::kOffline};
}

Result<Sourced<std::vector<Edge>>> ConceptNet::Query(const EdgeQuery& query, std::chrono::milliseconds wait) const {
  if (query.other && !query.node)
    return InvalidArgumentError("conceptnet: 'other' needs 'node'").WithDetail("field", "other");
  if (auto a = impl_->Lookup(ConceptNetRequest::Query(query), SteadyClock::now() + wait)) {
    if (std::optional<std::vector<Edge>> edges = Impl::EdgesOf(a->entry)) {
      if (edges->size() > query.limit) edges->resize(query.limit);
      return Sourced<std::vector<Edge>>{std::move(*edges), a->source};
    }
  }
  ANCHORING_RETURN_IF_ERROR(impl_->OfflineReady());
  ++impl_->offline_answers;
  ANCHORING_ASSIGN_OR_RETURN(std::vector<Edge> edges, base_->Query(query));
  return Sourced<std::vector<Edge>>{std::move(edges), Source::kOffline};
}

Result<Sourced<RelatednessValue>> ConceptNet::Relatedness(const std::string& a_text, const std::string& b_text,
                                                          std::chrono::milliseconds wait) const {
  const std::string a = ConceptUri(a_text), b = ConceptUri(b_text);
  for (const auto& [name, uri] : {std::pair{"node1", a}, {"node2", b}})
    if (uri == "/c/en/") return InvalidArgumentError(std::string("'") + name + "' has no word").WithDetail("field", name);
  if (auto got = impl_->Lookup(ConceptNetRequest::Relatedness(a, b), SteadyClock::now() + wait)) {
    if (!got->entry.negative())
      if (Result<double> v = ParseConceptNetRelatedness(got->entry.body); v.ok())
        return Sourced<RelatednessValue>{{*v, "conceptnet"}, got->source};
  }
  ANCHORING_RETURN_IF_ERROR(impl_->OfflineReady());
  ++impl_->offline_answers;
  ANCHORING_ASSIGN_OR_RETURN(double value, base_->Relatedness(a_text, b_text));
  return Sourced<RelatednessValue>{{value, "graph"}, Source::kOffline};
}

Result<Sourced<std::string>> ConceptNet::Uri(const std::string& language, const std::string& text,
                                             std::chrono::milliseconds wait) const {
  if (language.empty() || language.size() > 8 ||
      !std::all_of(language.begin(), language.end(), [](unsigned char c) { return std::islower(c); }))
    return InvalidArgumentError("'language' must be a language code such as en, not '" + language + "'")
        .WithDetail("field", "language");
  const std::vector<std::string> words = internal::Words(text);
  if (words.empty()) return InvalidArgumentError("'text' has no word").WithDetail("field", "text");
  if (auto got = impl_->Lookup(ConceptNetRequest::Uri(language, text), SteadyClock::now() + wait)) {
    if (!got->entry.negative())
      if (Result<std::string> uri = ParseConceptNetUri(got->entry.body); uri.ok())
        return Sourced<std::string>{*uri, got->source};
  }
  // Ours: lower-case letter words joined by '_' (ConceptNet's own also
  // handles accents, apostrophes and other scripts).
  std::string term;
  for (const std::string& w : words) term += (term.empty() ? "" : "_") + w;
  ++impl_->offline_answers;
  return Sourced<std::string>{"/c/" + language + "/" + term, Source::kOffline};
}

ConceptNetHealth ConceptNet::health() const {
  ConceptNetHealth h;
  h.offline = !impl_->client;
  h.upstream = impl_->client ? impl_->client->options().base_url : "";
  h.cache_hits = impl_->cache_hits;
  h.cache_misses = impl_->cache_misses;
  h.stale_served = impl_->stale_served;
  h.offline_answers = impl_->offline_answers;
  h.queued = impl_->queued;
  h.dropped = impl_->dropped;
  if (impl_->client) h.client = impl_->client->counters();
  return h;
}

}  // namespace anchoring::affordance
