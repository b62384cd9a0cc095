// GET /api/v1/affordances and the ConceptNet proxy through the real server,
// from the offline base in the daemon's real SQLite file, loaded with the
// real ConceptNet edges of ../shared/data/conceptnet (the paper's Table 3
// question: what affords stir?).
#include "anchoring/server/server.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "anchoring/affordance/knowledge_base.h"
#include "anchoring/testing/data.h"
#include "anchoring/testing/fake_conceptnet.h"
#include "served_engine.h"

namespace anchoring::server {
namespace {

using nlohmann::json;

class NoFrames final : public sensor::FrameSource {
 public:
  Status Open() override { return OkStatus(); }
  Result<Frame> Next() override { return OutOfRangeError("end"); }
  std::string description() const override { return "none"; }
};

class AffordancesApiTest : public ::testing::Test {
 protected:
  void Start(bool import, const std::string& upstream = "", bool offline = false) {
    if (import) {
      auto kb = affordance::KnowledgeBase::Open(served_.db());
      ASSERT_TRUE(kb.ok()) << kb.status();
      ASSERT_TRUE((*kb)->Import(folder_).ok());
    }
    pipeline::EngineOptions options;
    options.db_path = served_.db();
    options.conceptnet_db = served_.db();
    options.conceptnet_url = upstream;
    options.conceptnet_offline = offline;
    options.conceptnet_client.max_attempts = 1;
    ASSERT_TRUE(served_.Start(std::make_unique<NoFrames>(), options, clock_).ok());
  }
  client::Response Get(const std::string& target, int want_status = 200) { return served_.Get(target, want_status); }

  std::filesystem::path folder_;
  FakeClock clock_;
  ServedEngine served_{"api_affordances"};
};

TEST_F(AffordancesApiTest, SpoonStirsKnifeSlicesNematodeDoesNotFromTheOfflineBase) {
  ANCHORING_SHARED_DATA_OR_SKIP(folder, "conceptnet/kitchen_robot_kg_requests_output");
  folder_ = folder;
  Start(true);
  const client::Response spoon = Get("/api/v1/affordances?concept=wooden_spoon&action=stir");
  EXPECT_EQ(spoon.headers.at("x-anchord-source"), "offline");
  const json a = spoon.json();
  EXPECT_EQ(a["concept"], "/c/en/wooden_spoon");
  EXPECT_TRUE(a["affords"].get<bool>()) << a.dump();
  EXPECT_EQ(a["via"], json({"/c/en/spoon"}));
  EXPECT_EQ(a["source"], "offline");
  ASSERT_FALSE(a["edges"].empty());
  const json& edge = a["edges"][0];
  EXPECT_EQ(edge["@type"], "Edge");
  EXPECT_EQ(edge["rel"]["label"], "UsedFor");
  EXPECT_EQ(edge["start"]["term"], "/c/en/spoon");
  EXPECT_NE(edge["end"]["label"].get<std::string>().find("stir"), std::string::npos) << edge.dump();

  const json knife = Get("/api/v1/affordances?concept=knife&action=slice").json();
  EXPECT_TRUE(knife["affords"].get<bool>()) << knife.dump();
  const json nematode = Get("/api/v1/affordances?concept=nematode&action=stir").json();
  EXPECT_FALSE(nematode["affords"].get<bool>());
  EXPECT_EQ(nematode["score"].get<double>(), 0.0);
  EXPECT_TRUE(nematode["edges"].empty());

  const client::Response query = Get("/api/v1/conceptnet/query?node=/c/en/spoon&rel=UsedFor&limit=3");
  EXPECT_EQ(query.headers.at("x-anchord-source"), "offline");
  const json q = query.json();
  ASSERT_EQ(q["edges"].size(), 3u) << q.dump();
  for (const json& e : q["edges"]) EXPECT_EQ(e["rel"]["@id"], "/r/UsedFor");
  EXPECT_GE(q["edges"][0]["weight"].get<double>(), q["edges"][2]["weight"].get<double>()) << "strongest first";
  const client::Response related = Get("/api/v1/conceptnet/relatedness?node1=/c/en/spoon&node2=fork");
  EXPECT_EQ(related.headers.at("x-anchord-source"), "offline");
  EXPECT_EQ(related.json()["@id"], "/relatedness?node1=/c/en/spoon&node2=/c/en/fork");
  EXPECT_GT(related.json()["value"].get<double>(), 0.5) << related.body;
  EXPECT_EQ(Get("/api/v1/conceptnet/relatedness?node1=spoon", 400).json()["error"]["details"]["field"], "node2");
  const json node = Get("/api/v1/conceptnet/c/en/knife?limit=5").json();
  EXPECT_EQ(node["@id"], "/c/en/knife");
  EXPECT_EQ(node["edges"].size(), 5u);
}

TEST_F(AffordancesApiTest, MissingParametersAreA400AndAnEmptyBaseSaysHowToFillIt) {
  Start(false);
  EXPECT_EQ(Get("/api/v1/affordances?action=stir", 400).json()["error"]["details"]["field"], "concept");
  EXPECT_EQ(Get("/api/v1/affordances?concept=spoon", 400).json()["error"]["details"]["field"], "action");
  EXPECT_EQ(Get("/api/v1/affordances?concept=spoon&action=stir&mood=happy", 400).json()["error"]["details"]["field"],
            "mood");
  EXPECT_EQ(Get("/api/v1/conceptnet/query?node=", 400).json()["error"]["details"]["field"], "node");
  const json empty = Get("/api/v1/affordances?concept=spoon&action=stir", 503).json();
  EXPECT_NE(empty["error"]["message"].get<std::string>().find("anchord conceptnet import"), std::string::npos)
      << empty.dump();
}

// The fake ConceptNet upstream on loopback, answering from the small inline
// CSV (no shared data needed); the daemon's own offline base stays empty.
class UpstreamApiTest : public AffordancesApiTest {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("anchord_api_upstream_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    testing::WriteSmallConceptNetCsv(dir_ / "kitchen.csv");
    auto kb = affordance::KnowledgeBase::Open((dir_ / "upstream.db").string());
    ASSERT_TRUE(kb.ok()) << kb.status();
    upstream_ = std::move(*kb);
    ASSERT_TRUE(upstream_->Import(dir_ / "kitchen.csv").ok());
    fake_ = std::make_unique<testing::FakeConceptNet>(*upstream_);
    ASSERT_TRUE(fake_->Start().ok());
  }
  void TearDown() override {
    fake_->Stop();
    std::filesystem::remove_all(dir_);
  }
  std::filesystem::path dir_;
  std::unique_ptr<affordance::KnowledgeBase> upstream_;
  std::unique_ptr<testing::FakeConceptNet> fake_;
};

// X-Anchord-Source says upstream for the first answer, cache for the
// second; health counts the requests and shows the breaker.
TEST_F(UpstreamApiTest, SourceHeaderIsUpstreamThenCache) {
  Start(false, fake_->url());
  const client::Response first = Get("/api/v1/affordances?concept=knife&action=slice");
  EXPECT_EQ(first.headers.at("x-anchord-source"), "upstream");
  EXPECT_EQ(first.json()["source"], "upstream");
  EXPECT_TRUE(first.json()["affords"].get<bool>()) << first.body;
  const client::Response second = Get("/api/v1/affordances?concept=knife&action=slice");
  EXPECT_EQ(second.headers.at("x-anchord-source"), "cache");
  EXPECT_EQ(second.json()["source"], "cache");
  EXPECT_EQ(second.json()["score"], first.json()["score"]);

  const client::Response node = Get("/api/v1/conceptnet/c/en/knife?limit=2");
  EXPECT_EQ(node.headers.at("x-anchord-source"), "upstream");
  EXPECT_EQ(node.json()["edges"].size(), 2u);
  EXPECT_EQ(Get("/api/v1/conceptnet/c/en/knife?limit=2").headers.at("x-anchord-source"), "cache");
  const client::Response related = Get("/api/v1/conceptnet/relatedness?node1=knife&node2=fork");
  EXPECT_EQ(related.headers.at("x-anchord-source"), "upstream");
  EXPECT_EQ(related.json()["measure"], "conceptnet");
  const client::Response uri = Get("/api/v1/conceptnet/uri?language=en&text=Wooden%20Spoon");
  EXPECT_EQ(uri.json()["@id"], "/c/en/wooden_spoon") << uri.body;
  EXPECT_EQ(uri.headers.at("x-anchord-source"), "upstream");

  const json health = Get("/api/v1/health").json()["conceptnet"];
  EXPECT_EQ(health["offline"], false) << health.dump();
  EXPECT_EQ(health["upstream"], fake_->url());
  EXPECT_EQ(health["breaker"], "closed");
  EXPECT_EQ(health["upstream_requests"].get<std::uint64_t>(), fake_->requests());
  EXPECT_EQ(health["cache_hits"].get<std::uint64_t>(), 2u);
}

// --conceptnet-offline with an upstream configured: offline, and the fake
// sees no request; bad input is a 400 naming the field.
TEST_F(UpstreamApiTest, OfflineFlagNeverAsksUpstreamAndBadInputNamesTheField) {
  folder_ = dir_ / "kitchen.csv";
  Start(true, fake_->url(), /*offline=*/true);
  const client::Response a = Get("/api/v1/affordances?concept=wooden_spoon&action=stir");
  EXPECT_EQ(a.headers.at("x-anchord-source"), "offline");
  EXPECT_EQ(a.json()["source"], "offline");
  EXPECT_TRUE(a.json()["affords"].get<bool>()) << a.body;
  EXPECT_EQ(Get("/api/v1/conceptnet/uri?language=en&text=Wooden%20Spoon").headers.at("x-anchord-source"), "offline");
  EXPECT_EQ(fake_->requests(), 0u);
  EXPECT_EQ(Get("/api/v1/health").json()["conceptnet"]["offline"], true);
  EXPECT_EQ(Get("/api/v1/conceptnet/uri?language=en", 400).json()["error"]["details"]["field"], "text");
  EXPECT_EQ(Get("/api/v1/conceptnet/uri?language=E!&text=spoon", 400).json()["error"]["details"]["field"], "language");
  EXPECT_EQ(Get("/api/v1/affordances?concept=%20&action=stir", 400).json()["error"]["details"]["field"], "concept");
}

}  // namespace
}  // namespace anchoring::server
