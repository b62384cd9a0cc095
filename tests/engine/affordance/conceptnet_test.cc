// The ConceptNet service (cache + offline base + client) against the fake
// ConceptNet on loopback, with its cache and offline base in a real SQLite
// file: where each answer comes from, and the latency contract of issue 7
// (with upstream slow or down, an affordance answer within 100 ms from the
// cache or the offline base, the source marked).
#include "anchoring/affordance/conceptnet.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <thread>
#include <tuple>

#include "anchoring/testing/data.h"
#include "anchoring/testing/fake_conceptnet.h"

namespace anchoring::affordance {
namespace {

using std::chrono::milliseconds;
using testing::FakeConceptNet;
using SteadyClock = std::chrono::steady_clock;

constexpr milliseconds kLongWait{3000};    // long enough for the fake to answer
constexpr double kLatencyBoundMs = 100.0;  // issue 7: "within 100 ms"

double MsSince(SteadyClock::time_point t0) {
  return std::chrono::duration<double, std::milli>(SteadyClock::now() - t0).count();
}

class ConceptNetServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("anchord_cn_service_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    testing::WriteSmallConceptNetCsv(dir_ / "kitchen.csv");
    auto kb = KnowledgeBase::Open((dir_ / "upstream.db").string());
    ASSERT_TRUE(kb.ok()) << kb.status();
    upstream_base_ = std::move(*kb);
    ASSERT_TRUE(upstream_base_->Import(dir_ / "kitchen.csv").ok());
    fake_ = std::make_unique<FakeConceptNet>(*upstream_base_);
    ASSERT_TRUE(fake_->Start().ok());
  }
  void TearDown() override {
    service_.reset();
    fake_.reset();
    upstream_base_.reset();
    std::filesystem::remove_all(dir_);
  }
  std::string db() const { return (dir_ / "anchord.db").string(); }
  // The daemon's own offline base, filled from the same CSV.
  void ImportOffline() {
    auto kb = KnowledgeBase::Open(db());
    ASSERT_TRUE(kb.ok());
    ASSERT_TRUE((*kb)->Import(dir_ / "kitchen.csv").ok());
  }
  ConceptNetOptions Options(bool offline = false) {
    ConceptNetOptions o;
    o.db_path = db();
    o.offline = offline;
    o.client.base_url = fake_->url();
    o.client.max_attempts = 1;
    o.client.request_timeout = milliseconds(5000);
    return o;
  }
  void Open(const ConceptNetOptions& o) {
    auto s = ConceptNet::Open(o);
    ASSERT_TRUE(s.ok()) << s.status();
    service_ = std::move(*s);
  }
  // Asks with wait 0 until the answer comes from the cache (the background
  // fetch done), at most `timeout`.
  Result<Sourced<Affordance>> UntilCached(const std::string& concept_term, const std::string& action,
                                          milliseconds timeout) {
    const auto until = SteadyClock::now() + timeout;
    for (;;) {
      Result<Sourced<Affordance>> a = service_->Affords(concept_term, action, milliseconds(0));
      if (!a.ok() || a->source == Source::kCache || SteadyClock::now() > until) return a;
      std::this_thread::sleep_for(milliseconds(20));
    }
  }

  std::filesystem::path dir_;
  std::unique_ptr<KnowledgeBase> upstream_base_;
  std::unique_ptr<FakeConceptNet> fake_;
  std::unique_ptr<ConceptNet> service_;
};

// First from upstream (the concept and its IsA parent), then from the cache
// with no new request; the score is the offline base's for the same edges.
TEST_F(ConceptNetServiceTest, UpstreamFirstThenTheCache) {
  Open(Options());
  Result<Sourced<Affordance>> first = service_->Affords("wooden spoon", "stir", kLongWait);
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_EQ(first->source, Source::kUpstream);
  EXPECT_TRUE(first->value.affords);
  EXPECT_EQ(first->value.via, std::vector<std::string>{"/c/en/spoon"});
  EXPECT_EQ(fake_->targets(), (std::vector<std::string>{"/c/en/wooden_spoon?limit=1000", "/c/en/spoon?limit=1000"}));

  Result<Sourced<Affordance>> second = service_->Affords("wooden spoon", "stir", kLongWait);
  ASSERT_TRUE(second.ok());
  EXPECT_EQ(second->source, Source::kCache);
  EXPECT_EQ(second->value.score, first->value.score);
  EXPECT_EQ(fake_->requests(), 2u);
  // The same scoring as the offline base over the same edges.
  EXPECT_DOUBLE_EQ(first->value.score, upstream_base_->Affords("wooden spoon", "stir")->score);

  Result<Sourced<RelatednessValue>> related = service_->Relatedness("knife", "fork", kLongWait);
  ASSERT_TRUE(related.ok()) << related.status();
  EXPECT_EQ(related->source, Source::kUpstream);
  EXPECT_EQ(related->value.measure, "conceptnet");
  EXPECT_EQ(service_->Relatedness("knife", "fork", kLongWait)->source, Source::kCache);
  EdgeQuery q;
  q.node = "/c/en/knife";
  q.rel = "/r/UsedFor";
  Result<Sourced<std::vector<Edge>>> edges = service_->Query(q, kLongWait);
  ASSERT_TRUE(edges.ok()) << edges.status();
  EXPECT_EQ(edges->source, Source::kUpstream);
  ASSERT_EQ(edges->value.size(), 1u);
  EXPECT_EQ(edges->value[0].end, "/c/en/slicing");
  EXPECT_EQ(service_->Uri("en", "Cutting Board", kLongWait)->value, "/c/en/cutting_board");

  // An unknown concept: an empty answer, cached as a negative entry.
  Result<Sourced<Affordance>> nematode = service_->Affords("nematode", "stir", kLongWait);
  ASSERT_TRUE(nematode.ok()) << nematode.status();
  EXPECT_EQ(nematode->source, Source::kUpstream);
  EXPECT_EQ(nematode->value.score, 0.0);
  EXPECT_EQ(service_->Affords("nematode", "stir", kLongWait)->source, Source::kCache);
  const ConceptNetHealth h = service_->health();
  EXPECT_FALSE(h.offline);
  EXPECT_GE(h.cache_hits, 4u);
  EXPECT_EQ(h.client.requests, fake_->requests());
  EXPECT_EQ(h.client.breaker, BreakerState::kClosed);
}

// --conceptnet-offline: never a request, every answer from the offline base.
TEST_F(ConceptNetServiceTest, OfflineNeverSendsARequest) {
  ImportOffline();
  Open(Options(/*offline=*/true));
  Result<Sourced<Affordance>> a = service_->Affords("wooden spoon", "stir", kLongWait);
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_EQ(a->source, Source::kOffline);
  EXPECT_TRUE(a->value.affords);
  EdgeQuery q;
  q.node = "/c/en/spoon";
  EXPECT_EQ(service_->Query(q, kLongWait)->source, Source::kOffline);
  Result<Sourced<RelatednessValue>> r = service_->Relatedness("knife", "fork", kLongWait);
  EXPECT_EQ(r->source, Source::kOffline);
  EXPECT_EQ(r->value.measure, "graph");
  EXPECT_EQ(service_->Uri("en", "Wooden Spoon", kLongWait)->value, "/c/en/wooden_spoon");
  EXPECT_EQ(fake_->requests(), 0u);
  EXPECT_TRUE(service_->health().offline);
}

// Issue 7's "Done means": upstream slow (2 s) -> the answer within 100 ms
// from the offline base; once the fetch is done, from the cache.
TEST_F(ConceptNetServiceTest, SlowUpstreamAnswersWithin100msThenFromTheCache) {
  ImportOffline();
  fake_->SetDelay(milliseconds(2000));
  Open(Options());
  const auto t0 = SteadyClock::now();
  Result<Sourced<Affordance>> a = service_->Affords("knife", "slice", milliseconds(20));
  const double ms = MsSince(t0);
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_LT(ms, kLatencyBoundMs);
  EXPECT_EQ(a->source, Source::kOffline);
  EXPECT_TRUE(a->value.affords);
  // The pipeline's wait 0 never blocks either.
  const auto t1 = SteadyClock::now();
  EXPECT_EQ(service_->Affords("knife", "slice", milliseconds(0))->source, Source::kOffline);
  EXPECT_LT(MsSince(t1), kLatencyBoundMs);

  Result<Sourced<Affordance>> later = UntilCached("knife", "slice", milliseconds(6000));
  ASSERT_TRUE(later.ok()) << later.status();
  EXPECT_EQ(later->source, Source::kCache);
  EXPECT_DOUBLE_EQ(later->value.score, a->value.score);
  EXPECT_EQ(fake_->requests(), 1u) << "one request: the in-flight key is not asked twice";
}

// Upstream down (a black hole, then a refused port): within 100 ms from the
// offline base; Stop() is prompt with a transfer in flight.
TEST_F(ConceptNetServiceTest, DownUpstreamAnswersWithin100msAndStopIsPrompt) {
  ImportOffline();
  fake_->SetMode(FakeConceptNet::Mode::kBlackHole);
  Open(Options());
  for (int i = 0; i < 5; ++i) {
    const auto t0 = SteadyClock::now();
    Result<Sourced<Affordance>> a = service_->Affords("knife", "slice", milliseconds(20));
    ASSERT_TRUE(a.ok()) << a.status();
    EXPECT_LT(MsSince(t0), kLatencyBoundMs) << i;
    EXPECT_EQ(a->source, Source::kOffline);
  }
  const auto t0 = SteadyClock::now();
  service_->Stop();
  EXPECT_LT(MsSince(t0), 500.0) << "the 5 s transfer in flight is cancelled";
  EXPECT_EQ(service_->Affords("knife", "slice", milliseconds(20))->source, Source::kOffline);
  service_.reset();

  ConceptNetOptions refused = Options();
  refused.client.base_url = "http://127.0.0.1:1";
  Open(refused);
  const auto t1 = SteadyClock::now();
  Result<Sourced<Affordance>> a = service_->Affords("knife", "slice", milliseconds(20));
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_LT(MsSince(t1), kLatencyBoundMs);
  EXPECT_EQ(a->source, Source::kOffline);
}

// Expired entries are served, marked stale, while upstream fails; with no
// offline base and nothing cached, the error says how to import one.
TEST_F(ConceptNetServiceTest, StaleCacheWhenUpstreamFailsAndAnEmptyBaseSaysHowToFillIt) {
  ConceptNetOptions o = Options();
  o.cache.positive_ttl = std::chrono::seconds(0);  // stale as soon as stored
  o.cache.negative_ttl = std::chrono::seconds(0);
  Open(o);
  ASSERT_EQ(service_->Affords("wooden spoon", "stir", kLongWait)->source, Source::kUpstream);
  fake_->SetMode(FakeConceptNet::Mode::kFailing);
  const auto t0 = SteadyClock::now();
  Result<Sourced<Affordance>> stale = service_->Affords("wooden spoon", "stir", milliseconds(50));
  ASSERT_TRUE(stale.ok()) << stale.status();
  EXPECT_LT(MsSince(t0), kLatencyBoundMs);
  EXPECT_EQ(stale->source, Source::kStaleCache);
  EXPECT_TRUE(stale->value.affords);
  EXPECT_GE(service_->health().stale_served, 1u);

  Result<Sourced<Affordance>> none = service_->Affords("fork", "eat", milliseconds(50));
  EXPECT_EQ(none.status().code(), StatusCode::kUnavailable);
  EXPECT_NE(none.status().message().find("anchord conceptnet import"), std::string::npos) << none.status();
  EXPECT_EQ(service_->Affords("", "stir", kLongWait).status().details().at("field"), "concept");
  EXPECT_EQ(service_->Affords("fork", "  ", kLongWait).status().details().at("field"), "action");
  EXPECT_EQ(service_->Uri("EN!", "fork", kLongWait).status().details().at("field"), "language");
  EXPECT_EQ(service_->Uri("en", "", kLongWait).status().details().at("field"), "text");
}

// The fake upstream serving the real ConceptNet edges of ../shared/data
// (the 2020 API answers for 31 kitchen concepts): the paper's Table 3
// answers come from upstream, then the cache, as they do offline.
TEST_F(ConceptNetServiceTest, RealEdgesFromUpstreamAffordAsOffline) {
  ANCHORING_SHARED_DATA_OR_SKIP(folder, "conceptnet/kitchen_robot_kg_requests_output");
  fake_->Stop();
  auto kb = KnowledgeBase::Open((dir_ / "real_upstream.db").string());
  ASSERT_TRUE(kb.ok()) << kb.status();
  ASSERT_TRUE((*kb)->Import(folder).ok());
  FakeConceptNet real(**kb);
  ASSERT_TRUE(real.Start().ok());
  ConceptNetOptions o = Options();
  o.client.base_url = real.url();
  Open(o);
  for (const auto& [concept_term, action, affords] :
       std::vector<std::tuple<std::string, std::string, bool>>{
           {"wooden spoon", "stir", true}, {"knife", "slice", true}, {"nematode", "stir", false}}) {
    Result<Sourced<Affordance>> a = service_->Affords(concept_term, action, kLongWait);
    ASSERT_TRUE(a.ok()) << a.status();
    EXPECT_EQ(a->source, Source::kUpstream) << concept_term;
    EXPECT_EQ(a->value.affords, affords) << concept_term << " " << action << ": " << a->value.score;
    EXPECT_EQ(a->value.affords, (*kb)->Affords(concept_term, action)->affords) << "as the offline base says";
    EXPECT_EQ(service_->Affords(concept_term, action, kLongWait)->source, Source::kCache) << concept_term;
  }
  service_.reset();
}

}  // namespace
}  // namespace anchoring::affordance
