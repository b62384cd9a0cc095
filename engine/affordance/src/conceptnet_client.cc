#include "anchoring/affordance/conceptnet_client.h"

#include <curl/curl.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "text.h"

namespace anchoring::affordance {

namespace {

using Clock = std::chrono::steady_clock;

class RealEnv final : public ClientEnv {
 public:
  Clock::time_point Now() override { return Clock::now(); }
  void SleepFor(std::chrono::milliseconds d, const std::atomic<bool>& cancelled) override {
    // In slices, so that Cancel() (a daemon stopping) never waits out a backoff.
    const Clock::time_point until = Clock::now() + d;
    while (!cancelled.load() && Clock::now() < until)
      std::this_thread::sleep_for(std::min<Clock::duration>(std::chrono::milliseconds(20), until - Clock::now()));
  }
  double Uniform() override {
    std::lock_guard lock(mutex_);
    return std::uniform_real_distribution<double>(0.0, 1.0)(random_);
  }

 private:
  std::mutex mutex_;
  std::mt19937_64 random_{std::random_device{}()};
};

// Percent-encoding of a query value or a path segment; '/' and ':' are kept,
// as ConceptNet's own URIs (/c/en/spoon) appear unescaped in its API.
std::string Escape(const std::string& text) {
  static const char* kHex = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : text) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~' || c == '/' || c == ':') {
      out += static_cast<char>(c);
    } else {
      out += '%';
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  return out;
}

void GlobalInit() {
  static std::once_flag once;
  std::call_once(once, [] { curl_global_init(CURL_GLOBAL_DEFAULT); });
}

size_t OnBody(char* data, size_t size, size_t n, void* user) {
  static_cast<std::string*>(user)->append(data, size * n);
  return size * n;
}

size_t OnHeader(char* data, size_t size, size_t n, void* user) {
  // "Retry-After: 3" (seconds); the HTTP-date form is not read (the backoff applies).
  const std::string line(data, size * n);
  const std::string name = "retry-after:";
  if (line.size() > name.size()) {
    std::string head = line.substr(0, name.size());
    std::transform(head.begin(), head.end(), head.begin(), [](unsigned char c) { return std::tolower(c); });
    if (head == name) {
      char* end = nullptr;
      const long seconds = std::strtol(line.c_str() + name.size(), &end, 10);
      if (end != line.c_str() + name.size() && seconds >= 0) *static_cast<long*>(user) = seconds;
    }
  }
  return size * n;
}

int OnProgress(void* user, curl_off_t, curl_off_t, curl_off_t, curl_off_t) {
  return static_cast<const std::atomic<bool>*>(user)->load() ? 1 : 0;  // non-zero aborts the transfer
}

Edge EdgeFromJson(const nlohmann::json& j) {
  Edge e;
  auto text = [](const nlohmann::json& o, const char* key) {
    const auto it = o.find(key);
    return it != o.end() && it->is_string() ? it->get<std::string>() : std::string();
  };
  e.uri = text(j, "@id");
  if (const auto rel = j.find("rel"); rel != j.end() && rel->is_object()) e.rel = text(*rel, "@id");
  if (const auto start = j.find("start"); start != j.end() && start->is_object()) {
    e.start = text(*start, "@id");
    e.start_label = text(*start, "label");
  }
  if (const auto end = j.find("end"); end != j.end() && end->is_object()) {
    e.end = text(*end, "@id");
    e.end_label = text(*end, "label");
  }
  if (const auto w = j.find("weight"); w != j.end() && w->is_number()) e.weight = w->get<double>();
  e.surface_text = text(j, "surfaceText");  // null when the edge has none
  e.dataset = text(j, "dataset");
  e.license = text(j, "license");
  if (e.start_label.empty()) e.start_label = internal::TermLabel(e.start);
  if (e.end_label.empty()) e.end_label = internal::TermLabel(e.end);
  return e;
}

Result<nlohmann::json> ParseObject(const std::string& body) {
  nlohmann::json j = nlohmann::json::parse(body, nullptr, false);
  if (!j.is_object()) return DataLossError("conceptnet: the upstream answer is not a JSON object");
  return j;
}

}  // namespace

ClientEnv& RealClientEnv() {
  static RealEnv env;
  return env;
}

const char* BreakerStateName(BreakerState state) {
  switch (state) {
    case BreakerState::kClosed: return "closed";
    case BreakerState::kOpen: return "open";
    case BreakerState::kHalfOpen: return "half-open";
  }
  return "unknown";
}

std::string ConceptNetRequest::key() const {
  std::string out = Escape(path);
  char sep = '?';
  for (const auto& [k, v] : query) {  // std::map: sorted by name
    out += sep + Escape(k) + "=" + Escape(v);
    sep = '&';
  }
  return out;
}

ConceptNetRequest ConceptNetRequest::Node(const std::string& concept_uri, std::size_t limit) {
  return {concept_uri, {{"limit", std::to_string(limit)}}, 1};
}

ConceptNetRequest ConceptNetRequest::Query(const EdgeQuery& q) {
  ConceptNetRequest r{"/query", {{"limit", std::to_string(q.limit)}}, 1};
  if (q.start) r.query["start"] = *q.start;
  if (q.end) r.query["end"] = *q.end;
  if (q.rel) r.query["rel"] = *q.rel;
  if (q.node) r.query["node"] = *q.node;
  if (q.other) r.query["other"] = *q.other;
  return r;
}

ConceptNetRequest ConceptNetRequest::Relatedness(const std::string& node1_uri, const std::string& node2_uri) {
  return {"/relatedness", {{"node1", node1_uri}, {"node2", node2_uri}}, 2};  // counts as two (API docs)
}

ConceptNetRequest ConceptNetRequest::Uri(const std::string& language, const std::string& text) {
  return {"/uri", {{"language", language}, {"text", text}}, 1};
}

Result<std::vector<Edge>> ParseConceptNetEdges(const std::string& body) {
  ANCHORING_ASSIGN_OR_RETURN(nlohmann::json j, ParseObject(body));
  const auto edges = j.find("edges");
  if (edges == j.end() || !edges->is_array()) return DataLossError("conceptnet: the upstream answer has no 'edges' array");
  std::vector<Edge> out;
  out.reserve(edges->size());
  for (const nlohmann::json& e : *edges)
    if (e.is_object()) out.push_back(EdgeFromJson(e));
  return out;
}

Result<double> ParseConceptNetRelatedness(const std::string& body) {
  ANCHORING_ASSIGN_OR_RETURN(nlohmann::json j, ParseObject(body));
  const auto value = j.find("value");
  if (value == j.end() || !value->is_number()) return DataLossError("conceptnet: the relatedness answer has no 'value'");
  return value->get<double>();
}

Result<std::string> ParseConceptNetUri(const std::string& body) {
  ANCHORING_ASSIGN_OR_RETURN(nlohmann::json j, ParseObject(body));
  const auto id = j.find("@id");
  if (id == j.end() || !id->is_string()) return DataLossError("conceptnet: the uri answer has no '@id'");
  return id->get<std::string>();
}

struct ConceptNetClient::Attempt {
  CURLcode curl = CURLE_OK;
  long http = 0;
  long retry_after = -1;  // seconds, when the server said
  std::string body;
  std::string error;
};

ConceptNetClient::ConceptNetClient(ConceptNetClientOptions options)
    : options_(std::move(options)), env_(options_.env ? *options_.env : RealClientEnv()) {
  ANCHORING_THROW_UNLESS(options_.max_attempts >= 1, options_.max_attempts);
  ANCHORING_THROW_UNLESS(options_.breaker_failures >= 1, options_.breaker_failures);
  ANCHORING_THROW_UNLESS(options_.rate_per_hour > 0 && options_.burst >= 2, options_.rate_per_hour, options_.burst);
  while (!options_.base_url.empty() && options_.base_url.back() == '/') options_.base_url.pop_back();
  GlobalInit();
  tokens_ = options_.burst;
  refilled_ = env_.Now();
}

ConceptNetClient::~ConceptNetClient() = default;

void ConceptNetClient::Cancel() { cancelled_.store(true); }

ConceptNetClientCounters ConceptNetClient::counters() const {
  std::lock_guard lock(mutex_);
  ConceptNetClientCounters c = counters_;
  c.breaker = breaker_;
  return c;
}

Status ConceptNetClient::Admit(int cost) {
  std::lock_guard lock(mutex_);
  const Clock::time_point now = env_.Now();
  if (breaker_ == BreakerState::kOpen) {
    if (now - opened_at_ < options_.breaker_cooldown) {
      ++counters_.fast_failures;
      return UnavailableError("conceptnet: upstream " + options_.base_url + " is failing; not asked again for " +
                              std::to_string(std::chrono::duration_cast<std::chrono::seconds>(
                                                 options_.breaker_cooldown - (now - opened_at_)).count() + 1) +
                              " s (circuit breaker open)");
    }
    breaker_ = BreakerState::kHalfOpen;
    trial_in_flight_ = false;
  }
  if (breaker_ == BreakerState::kHalfOpen && trial_in_flight_) {
    ++counters_.fast_failures;
    return UnavailableError("conceptnet: upstream " + options_.base_url + " is being tried again (circuit breaker half-open)");
  }
  // Token bucket: `burst` tokens, refilled at rate_per_hour / 3600 a second.
  const double elapsed = std::chrono::duration<double>(now - refilled_).count();
  tokens_ = std::min(options_.burst, tokens_ + elapsed * options_.rate_per_hour / 3600.0);
  refilled_ = now;
  if (tokens_ < cost) {
    ++counters_.fast_failures;
    return ResourceExhaustedError("conceptnet: the client-side rate limit (" +
                                  std::to_string(static_cast<long>(options_.rate_per_hour)) + " requests an hour, bursts of " +
                                  std::to_string(static_cast<long>(options_.burst)) + ") is reached");
  }
  tokens_ -= cost;
  if (breaker_ == BreakerState::kHalfOpen) trial_in_flight_ = true;
  ++counters_.requests;
  return OkStatus();
}

void ConceptNetClient::Record(bool failed) {
  std::lock_guard lock(mutex_);
  trial_in_flight_ = false;
  if (!failed) {
    consecutive_failures_ = 0;
    breaker_ = BreakerState::kClosed;
    return;
  }
  ++counters_.failures;
  ++consecutive_failures_;
  if (breaker_ == BreakerState::kHalfOpen || consecutive_failures_ >= options_.breaker_failures) {
    breaker_ = BreakerState::kOpen;
    opened_at_ = env_.Now();
  }
}

ConceptNetClient::Attempt ConceptNetClient::Perform(const std::string& url) {
  Attempt a;
  CURL* curl = curl_easy_init();
  if (!curl) {
    a.curl = CURLE_FAILED_INIT;
    a.error = "cannot make a curl handle";
    return a;
  }
  char error[CURL_ERROR_SIZE] = {0};
  curl_slist* headers = curl_slist_append(nullptr, "Accept: application/json");
  curl_easy_setopt(curl, CURLOPT_URL, url.c_str());
  curl_easy_setopt(curl, CURLOPT_HTTPHEADER, headers);
  curl_easy_setopt(curl, CURLOPT_USERAGENT, "anchord (ConceptNet client; libcurl)");
  curl_easy_setopt(curl, CURLOPT_NOSIGNAL, 1L);  // threads: no SIGALRM for DNS timeouts
  curl_easy_setopt(curl, CURLOPT_CONNECTTIMEOUT_MS, static_cast<long>(options_.connect_timeout.count()));
  curl_easy_setopt(curl, CURLOPT_TIMEOUT_MS, static_cast<long>(options_.request_timeout.count()));
  curl_easy_setopt(curl, CURLOPT_FOLLOWLOCATION, 1L);
  curl_easy_setopt(curl, CURLOPT_MAXREDIRS, 3L);
  curl_easy_setopt(curl, CURLOPT_ACCEPT_ENCODING, "");  // whatever curl decodes (gzip)
  curl_easy_setopt(curl, CURLOPT_WRITEFUNCTION, &OnBody);
  curl_easy_setopt(curl, CURLOPT_WRITEDATA, &a.body);
  curl_easy_setopt(curl, CURLOPT_HEADERFUNCTION, &OnHeader);
  curl_easy_setopt(curl, CURLOPT_HEADERDATA, &a.retry_after);
  curl_easy_setopt(curl, CURLOPT_NOPROGRESS, 0L);
  curl_easy_setopt(curl, CURLOPT_XFERINFOFUNCTION, &OnProgress);
  curl_easy_setopt(curl, CURLOPT_XFERINFODATA, &cancelled_);
  curl_easy_setopt(curl, CURLOPT_ERRORBUFFER, error);
  // A multi handle polled in 20 ms slices rather than curl_easy_perform:
  // Cancel() is then seen within 20 ms even while the server sends nothing
  // (the progress callback alone runs only about once a second when idle).
  CURLM* multi = curl_multi_init();
  curl_multi_add_handle(multi, curl);
  int running = 1;
  a.curl = CURLE_OK;
  bool finished = false;
  while (!finished) {
    if (curl_multi_perform(multi, &running) != CURLM_OK) {
      a.curl = CURLE_FAILED_INIT;
      break;
    }
    if (running == 0) {
      int left = 0;
      while (CURLMsg* m = curl_multi_info_read(multi, &left))
        if (m->msg == CURLMSG_DONE) a.curl = m->data.result;
      finished = true;
      break;
    }
    if (cancelled_.load()) {
      a.curl = CURLE_ABORTED_BY_CALLBACK;
      break;
    }
    curl_multi_poll(multi, nullptr, 0, 20, nullptr);
  }
  curl_multi_remove_handle(multi, curl);
  curl_multi_cleanup(multi);
  curl_easy_getinfo(curl, CURLINFO_RESPONSE_CODE, &a.http);
  if (a.curl != CURLE_OK) a.error = error[0] ? error : curl_easy_strerror(a.curl);
  curl_slist_free_all(headers);
  curl_easy_cleanup(curl);
  return a;
}

Result<std::string> ConceptNetClient::Fetch(const ConceptNetRequest& request) {
  const std::string url = options_.base_url + request.key();
  Status last;
  for (int attempt = 1; attempt <= options_.max_attempts; ++attempt) {
    if (cancelled_.load()) return CancelledError("conceptnet: the client is stopping");
    ANCHORING_RETURN_IF_ERROR(Admit(request.cost));
    Attempt a = Perform(url);
    if (a.curl == CURLE_ABORTED_BY_CALLBACK || cancelled_.load()) {
      Record(false);  // not the server's fault
      return CancelledError("conceptnet: the client is stopping");
    }
    if (a.curl == CURLE_OK && a.http == 200) {
      Record(false);
      return std::move(a.body);
    }
    if (a.curl == CURLE_OK && a.http == 404) {
      Record(false);  // a healthy server that has no such thing
      return NotFoundError("conceptnet: upstream has no " + request.key());
    }
    if (a.curl == CURLE_OK && a.http >= 400 && a.http < 500 && a.http != 429) {
      Record(false);
      return InvalidArgumentError("conceptnet: upstream refused " + request.key() + " (HTTP " + std::to_string(a.http) + ")");
    }
    // Retryable: transport error, timeout, 5xx, 429 (or an odd 1xx/3xx).
    Record(true);
    if (a.curl == CURLE_OPERATION_TIMEDOUT)
      last = UnavailableError("conceptnet: upstream " + options_.base_url + " timed out (" + a.error + ")");
    else if (a.curl != CURLE_OK)
      last = UnavailableError("conceptnet: upstream " + options_.base_url + " is unreachable (" + a.error + ")");
    else if (a.http == 429)
      last = ResourceExhaustedError("conceptnet: upstream " + options_.base_url + " limits our rate (HTTP 429)");
    else
      last = UnavailableError("conceptnet: upstream " + options_.base_url + " failed (HTTP " + std::to_string(a.http) + ")");
    if (attempt == options_.max_attempts) break;
    // Exponential backoff with "equal jitter": base x 2^(attempt-1), capped,
    // times a uniform factor in [0.5, 1]; at least the server's Retry-After.
    const double base = std::min<double>(static_cast<double>(options_.max_backoff.count()),
                                         static_cast<double>(options_.initial_backoff.count()) * std::pow(2.0, attempt - 1));
    auto delay = std::chrono::milliseconds(static_cast<std::int64_t>(base * (0.5 + 0.5 * env_.Uniform())));
    if (a.retry_after >= 0) {
      const std::chrono::milliseconds asked(a.retry_after * 1000);
      if (asked > options_.max_retry_after) break;  // longer than we are willing to wait
      delay = std::max(delay, asked);
    }
    env_.SleepFor(delay, cancelled_);
  }
  return last;
}

Result<std::vector<Edge>> ConceptNetClient::Node(const std::string& concept_uri, std::size_t limit) {
  ANCHORING_ASSIGN_OR_RETURN(std::string body, Fetch(ConceptNetRequest::Node(concept_uri, limit)));
  return ParseConceptNetEdges(body);
}

Result<std::vector<Edge>> ConceptNetClient::Query(const EdgeQuery& query) {
  ANCHORING_ASSIGN_OR_RETURN(std::string body, Fetch(ConceptNetRequest::Query(query)));
  return ParseConceptNetEdges(body);
}

Result<double> ConceptNetClient::Relatedness(const std::string& node1_uri, const std::string& node2_uri) {
  ANCHORING_ASSIGN_OR_RETURN(std::string body, Fetch(ConceptNetRequest::Relatedness(node1_uri, node2_uri)));
  return ParseConceptNetRelatedness(body);
}

Result<std::string> ConceptNetClient::Uri(const std::string& language, const std::string& text) {
  ANCHORING_ASSIGN_OR_RETURN(std::string body, Fetch(ConceptNetRequest::Uri(language, text)));
  return ParseConceptNetUri(body);
}

}  // namespace anchoring::affordance
