// ConceptNetClient against the fake ConceptNet on loopback (real sockets,
// real libcurl): parsing, retries and backoff, the circuit breaker, the rate
// limiter and timeouts. Time runs on a fake ClientEnv, so the 30 s cooldown
// and the backoffs pass at once; only the timeouts are real (short).
#include "anchoring/affordance/conceptnet_client.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <thread>

#include "anchoring/testing/fake_conceptnet.h"

namespace anchoring::affordance {
namespace {

using std::chrono::milliseconds;
using testing::FakeConceptNet;

// LevelDB-style fake environment: Now() moves only when told or slept.
class FakeEnv final : public ClientEnv {
 public:
  std::chrono::steady_clock::time_point Now() override {
    std::lock_guard lock(mutex_);
    return now_;
  }
  void SleepFor(milliseconds d, const std::atomic<bool>&) override {
    std::lock_guard lock(mutex_);
    sleeps_.push_back(d);
    now_ += d;
  }
  double Uniform() override { return 1.0; }  // no jitter: the backoff is exactly base x 2^k
  void Advance(std::chrono::steady_clock::duration d) {
    std::lock_guard lock(mutex_);
    now_ += d;
  }
  std::vector<milliseconds> sleeps() {
    std::lock_guard lock(mutex_);
    return sleeps_;
  }

 private:
  std::mutex mutex_;
  std::chrono::steady_clock::time_point now_{std::chrono::hours(1)};
  std::vector<milliseconds> sleeps_;
};

class ConceptNetClientTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("anchord_cn_client_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    testing::WriteSmallConceptNetCsv(dir_ / "kitchen.csv");
    auto kb = KnowledgeBase::Open((dir_ / "upstream.db").string());
    ASSERT_TRUE(kb.ok()) << kb.status();
    base_ = std::move(*kb);
    ASSERT_TRUE(base_->Import(dir_ / "kitchen.csv").ok());
    fake_ = std::make_unique<FakeConceptNet>(*base_);
    ASSERT_TRUE(fake_->Start().ok());
  }
  void TearDown() override {
    fake_.reset();
    base_.reset();
    std::filesystem::remove_all(dir_);
  }
  ConceptNetClientOptions Options() {
    ConceptNetClientOptions o;
    o.base_url = fake_->url();
    o.connect_timeout = milliseconds(500);
    o.request_timeout = milliseconds(1000);
    o.env = &env_;
    return o;
  }

  std::filesystem::path dir_;
  std::unique_ptr<KnowledgeBase> base_;
  std::unique_ptr<FakeConceptNet> fake_;
  FakeEnv env_;
};

// Reads ConceptNet's JSON-LD edges into Edge, and the other three endpoints.
TEST_F(ConceptNetClientTest, ParsesEdgesRelatednessAndUri) {
  ConceptNetClient client(Options());
  Result<std::vector<Edge>> edges = client.Node("/c/en/knife", 100);
  ASSERT_TRUE(edges.ok()) << edges.status();
  ASSERT_EQ(edges->size(), 3u);
  const Edge& top = edges->front();  // strongest first
  EXPECT_EQ(top.rel, "/r/UsedFor");
  EXPECT_EQ(top.start, "/c/en/knife");
  EXPECT_EQ(top.start_label, "a knife");
  EXPECT_EQ(top.end, "/c/en/slicing");
  EXPECT_EQ(top.end_label, "slicing");
  EXPECT_EQ(top.weight, 3.0);
  EXPECT_EQ(top.surface_text, "[[a knife]] is for [[slicing]]");
  EXPECT_EQ(top.uri, "/a/[/r/UsedFor/,/c/en/knife/,/c/en/slicing/]");
  EXPECT_EQ(top.license, "cc:by/4.0");

  EdgeQuery q;
  q.node = "/c/en/spoon";
  q.rel = "/r/UsedFor";
  q.limit = 1;
  Result<std::vector<Edge>> used_for = client.Query(q);
  ASSERT_TRUE(used_for.ok()) << used_for.status();
  ASSERT_EQ(used_for->size(), 1u);
  EXPECT_EQ(used_for->front().end, "/c/en/stir_soup");

  Result<double> related = client.Relatedness("/c/en/knife", "/c/en/fork");
  ASSERT_TRUE(related.ok()) << related.status();
  EXPECT_GT(*related, 0.5);
  Result<std::string> uri = client.Uri("en", "Wooden Spoon");
  ASSERT_TRUE(uri.ok()) << uri.status();
  EXPECT_EQ(*uri, "/c/en/wooden_spoon");
  EXPECT_EQ(fake_->targets().at(0), "/c/en/knife?limit=100");
  EXPECT_EQ(fake_->targets().at(3), "/uri?language=en&text=Wooden%20Spoon");

  // The key is the path and the sorted query: the same request, the same key.
  EXPECT_EQ((ConceptNetRequest{"/query", {{"rel", "/r/IsA"}, {"node", "/c/en/spoon"}}, 1}.key()),
            "/query?node=/c/en/spoon&rel=/r/IsA");

  // 404 is NotFound, not retried.
  Result<std::string> none = client.Fetch({"/nothing", {}, 1});
  EXPECT_EQ(none.status().code(), StatusCode::kNotFound) << none.status();
  EXPECT_EQ(fake_->requests(), 5u);
}

// Two 500s, then the answer: three requests, backoffs of 200 and 400 ms.
TEST_F(ConceptNetClientTest, RetriesWithExponentialBackoffThenSucceeds) {
  fake_->FailNext(2);
  ConceptNetClient client(Options());
  Result<std::vector<Edge>> edges = client.Node("/c/en/spoon", 10);
  ASSERT_TRUE(edges.ok()) << edges.status();
  EXPECT_EQ(fake_->requests(), 3u);
  EXPECT_EQ(env_.sleeps(), (std::vector<milliseconds>{milliseconds(200), milliseconds(400)}));
  EXPECT_EQ(client.counters().failures, 2u);
  EXPECT_EQ(client.counters().breaker, BreakerState::kClosed) << "a success resets the count";
}

// 429 with Retry-After: 2 waits 2 s (longer than the 200 ms backoff), and
// ends as ResourceExhausted when every attempt was refused.
TEST_F(ConceptNetClientTest, HonoursRetryAfter) {
  fake_->SetMode(FakeConceptNet::Mode::kRateLimiting);
  fake_->SetRetryAfter(2);
  ConceptNetClientOptions o = Options();
  o.max_attempts = 2;
  ConceptNetClient client(o);
  Result<std::string> r = client.Fetch(ConceptNetRequest::Node("/c/en/spoon", 10));
  EXPECT_EQ(r.status().code(), StatusCode::kResourceExhausted) << r.status();
  EXPECT_EQ(env_.sleeps(), (std::vector<milliseconds>{milliseconds(2000)}));
  EXPECT_EQ(fake_->requests(), 2u);
  // A Retry-After beyond max_retry_after ends the retries at once.
  fake_->SetRetryAfter(3600);
  ConceptNetClient impatient(o);
  EXPECT_EQ(impatient.Fetch(ConceptNetRequest::Node("/c/en/fork", 10)).status().code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(fake_->requests(), 3u);
}

// Three failed requests open the breaker; the fourth call fails fast with no
// request reaching the server; after the cooldown one trial goes through.
TEST_F(ConceptNetClientTest, BreakerOpensFailsFastAndHalfOpensAfterTheCooldown) {
  fake_->SetMode(FakeConceptNet::Mode::kFailing);
  ConceptNetClientOptions o = Options();
  o.max_attempts = 1;
  o.breaker_failures = 3;
  o.breaker_cooldown = std::chrono::seconds(30);
  ConceptNetClient client(o);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(client.Node("/c/en/spoon", 10).status().code(), StatusCode::kUnavailable);
  EXPECT_EQ(client.counters().breaker, BreakerState::kOpen);
  EXPECT_EQ(fake_->requests(), 3u);
  Result<std::vector<Edge>> fast = client.Node("/c/en/spoon", 10);
  EXPECT_EQ(fast.status().code(), StatusCode::kUnavailable);
  EXPECT_NE(fast.status().message().find("circuit breaker open"), std::string::npos) << fast.status();
  EXPECT_EQ(fake_->requests(), 3u) << "no request while open";
  EXPECT_EQ(client.counters().fast_failures, 1u);

  // Half-open: the trial fails, so it opens again at once.
  env_.Advance(std::chrono::seconds(30));
  EXPECT_EQ(client.Node("/c/en/spoon", 10).status().code(), StatusCode::kUnavailable);
  EXPECT_EQ(fake_->requests(), 4u);
  EXPECT_EQ(client.counters().breaker, BreakerState::kOpen);
  EXPECT_EQ(client.Node("/c/en/spoon", 10).status().code(), StatusCode::kUnavailable);
  EXPECT_EQ(fake_->requests(), 4u);

  // Half-open again, and the trial succeeds: closed.
  fake_->SetMode(FakeConceptNet::Mode::kNormal);
  env_.Advance(std::chrono::seconds(31));
  EXPECT_TRUE(client.Node("/c/en/spoon", 10).ok());
  EXPECT_EQ(client.counters().breaker, BreakerState::kClosed);
  EXPECT_EQ(fake_->requests(), 5u);
}

// A bucket of 5: five requests, then ResourceExhausted without a request;
// 2 s later (at 3600/h, one token a second) a /relatedness (cost 2) fits.
TEST_F(ConceptNetClientTest, RateLimiterRefusesBeyondTheBurst) {
  ConceptNetClientOptions o = Options();
  o.burst = 5;
  ConceptNetClient client(o);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(client.Node("/c/en/spoon", 1).ok()) << i;
  Result<std::vector<Edge>> refused = client.Node("/c/en/spoon", 1);
  EXPECT_EQ(refused.status().code(), StatusCode::kResourceExhausted) << refused.status();
  EXPECT_EQ(fake_->requests(), 5u);
  env_.Advance(std::chrono::seconds(1));
  EXPECT_EQ(client.Relatedness("/c/en/knife", "/c/en/fork").status().code(), StatusCode::kResourceExhausted)
      << "one token is not enough for /relatedness";
  env_.Advance(std::chrono::seconds(1));
  EXPECT_TRUE(client.Relatedness("/c/en/knife", "/c/en/fork").ok());
  EXPECT_EQ(fake_->requests(), 6u);
}

// A black hole (accepts, never answers) costs at most the request timeout
// per attempt; a refused port fails at once; Cancel() ends a transfer early.
TEST_F(ConceptNetClientTest, TimeoutsAreBoundedAndCancelIsPrompt) {
  fake_->SetMode(FakeConceptNet::Mode::kBlackHole);
  ConceptNetClientOptions o = Options();
  o.max_attempts = 2;
  o.request_timeout = milliseconds(300);
  ConceptNetClient client(o);
  auto t0 = std::chrono::steady_clock::now();
  Result<std::string> r = client.Fetch(ConceptNetRequest::Node("/c/en/spoon", 10));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.status().code(), StatusCode::kUnavailable);
  EXPECT_NE(r.status().message().find("timed out"), std::string::npos) << r.status();
  EXPECT_LT(seconds, 1.5) << "two attempts of 300 ms (and no real backoff sleep)";
  EXPECT_EQ(fake_->requests(), 2u);

  ConceptNetClientOptions refused = Options();
  refused.base_url = "http://127.0.0.1:1";  // nothing listens on port 1
  refused.max_attempts = 1;
  t0 = std::chrono::steady_clock::now();
  Result<std::string> down = ConceptNetClient(refused).Fetch(ConceptNetRequest::Node("/c/en/spoon", 10));
  EXPECT_EQ(down.status().code(), StatusCode::kUnavailable);
  EXPECT_NE(down.status().message().find("unreachable"), std::string::npos) << down.status();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.5);

  ConceptNetClientOptions slow = Options();
  slow.request_timeout = milliseconds(10000);
  ConceptNetClient cancelled(slow);
  std::thread stopper([&] {
    std::this_thread::sleep_for(milliseconds(100));
    cancelled.Cancel();
  });
  t0 = std::chrono::steady_clock::now();
  Result<std::string> c = cancelled.Fetch(ConceptNetRequest::Node("/c/en/spoon", 10));
  stopper.join();
  EXPECT_EQ(c.status().code(), StatusCode::kCancelled) << c.status();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.5);
}

}  // namespace
}  // namespace anchoring::affordance
