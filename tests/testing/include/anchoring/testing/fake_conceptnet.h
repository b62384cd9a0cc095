// A fake ConceptNet 5 web API on 127.0.0.1 (an ephemeral port, its own
// threads), for the client, service and API tests: it answers /c/{lang}/{term},
// /query, /relatedness and /uri in ConceptNet's JSON-LD shape from a
// KnowledgeBase (the real edges of ../shared/data/conceptnet, or the small
// inline CSV below), and can be made slow, failing (500), rate-limiting
// (429 + Retry-After) or a black hole (accepts, reads, never answers).
// It counts the requests that reach it.
//
// Thread-safety: the setters and counters may be called from any thread
// while it serves. Stop() (or the destructor) closes every connection.
#ifndef ANCHORING_TESTING_FAKE_CONCEPTNET_H_
#define ANCHORING_TESTING_FAKE_CONCEPTNET_H_

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "anchoring/affordance/knowledge_base.h"
#include "anchoring/core/status.h"

namespace anchoring::testing {

class FakeConceptNet {
 public:
  enum class Mode { kNormal, kFailing, kRateLimiting, kBlackHole };

  /// Answers from `base` (not owned; outlives the fake).
  explicit FakeConceptNet(const affordance::KnowledgeBase& base);
  ~FakeConceptNet();
  FakeConceptNet(const FakeConceptNet&) = delete;
  FakeConceptNet& operator=(const FakeConceptNet&) = delete;

  /// Listens on 127.0.0.1:0. kUnavailable when it cannot.
  Status Start();
  void Stop();
  std::uint16_t port() const { return port_; }
  /// "http://127.0.0.1:PORT", a ConceptNetClientOptions::base_url.
  std::string url() const;

  void SetMode(Mode mode) { mode_.store(mode); }
  /// Every answer waits this long first (0: none).
  void SetDelay(std::chrono::milliseconds delay) { delay_ms_.store(delay.count()); }
  /// The next `n` requests get a 500, then the mode applies again.
  void FailNext(int n) { fail_next_.store(n); }
  /// The Retry-After (seconds) of kRateLimiting answers.
  void SetRetryAfter(int seconds) { retry_after_.store(seconds); }

  /// Requests read so far (whatever was answered).
  std::uint64_t requests() const { return requests_.load(); }
  /// Their targets ("/c/en/spoon?limit=1000"), in arrival order.
  std::vector<std::string> targets() const;

 private:
  void Accept();
  void Serve(int fd);
  std::string Answer(const std::string& target, int* status) const;

  const affordance::KnowledgeBase& base_;
  int listen_fd_ = -1;
  std::uint16_t port_ = 0;
  std::atomic<bool> stopping_{false};
  std::atomic<Mode> mode_{Mode::kNormal};
  std::atomic<std::int64_t> delay_ms_{0};
  std::atomic<int> fail_next_{0};
  std::atomic<int> retry_after_{1};
  std::atomic<std::uint64_t> requests_{0};
  mutable std::mutex mutex_;  // guards targets_, connections_, open_fds_
  std::condition_variable wake_;
  std::vector<std::string> targets_;
  std::vector<std::thread> connections_;
  std::vector<int> open_fds_;
  std::thread acceptor_;
};

/// Writes a small flattened ConceptNet CSV (the header of
/// ../shared/data/conceptnet plus a dozen real-shaped kitchen edges: spoon
/// UsedFor stir soup, wooden spoon IsA spoon, knife UsedFor slicing, ...),
/// for the tests that must not depend on shared data.
void WriteSmallConceptNetCsv(const std::filesystem::path& file);

}  // namespace anchoring::testing

#endif  // ANCHORING_TESTING_FAKE_CONCEPTNET_H_
