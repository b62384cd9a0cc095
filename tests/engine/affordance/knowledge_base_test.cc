// The offline ConceptNet knowledge base (affordance/knowledge_base.h): both
// import formats, ConceptNet-style queries, and the paper's Table 3 question
// on the real edges in ../shared/data/conceptnet.
#include "anchoring/affordance/knowledge_base.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

#include "anchoring/testing/data.h"

namespace anchoring::affordance {
namespace {

class KnowledgeBaseTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("anchord_kb_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    Result<std::unique_ptr<KnowledgeBase>> kb = KnowledgeBase::Open((dir_ / "anchord.db").string());
    ASSERT_TRUE(kb.ok()) << kb.status();
    kb_ = std::move(kb).value();
  }
  void TearDown() override {
    kb_.reset();
    std::filesystem::remove_all(dir_);
  }
  std::filesystem::path Write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
    return dir_ / name;
  }

  std::filesystem::path dir_;
  std::unique_ptr<KnowledgeBase> kb_;
};

TEST(StemTest, ActionsMatchTheirForms) {
  for (const char* w : {"stir", "stirring", "stirs", "stirred"}) EXPECT_EQ(Stem(w), "stir") << w;
  for (const char* w : {"slice", "slicing", "slices", "sliced"}) EXPECT_EQ(Stem(w), "slic") << w;
  for (const char* w : {"pour", "pouring", "pours"}) EXPECT_EQ(Stem(w), "pour") << w;
  for (const char* w : {"grate", "grating"}) EXPECT_EQ(Stem(w), "grat") << w;
  for (const char* w : {"cut", "cutting", "cuts"}) EXPECT_EQ(Stem(w), "cut") << w;
  EXPECT_NE(Stem("stab"), Stem("stir"));
  EXPECT_EQ(ConceptUri("Wooden Spoon"), "/c/en/wooden_spoon");
  EXPECT_EQ(ConceptUri("wooden_spoon"), "/c/en/wooden_spoon");
  EXPECT_EQ(ConceptUri("/c/en/spoon/n/wn/artifact"), "/c/en/spoon");
}

TEST_F(KnowledgeBaseTest, TheFlattenedCsvIsImportedOnceAndQueriedAsConceptNetIs) {
  const auto file = Write("spoon.csv",
                          "subject,subject_id,relation,object,object_id,surface_text,weight\n"
                          "a spoon,/c/en/spoon,UsedFor,stir soup,/c/en/stir_soup,You can use [[a spoon]] to [[stir soup]],1.0\n"
                          "a spoon,/c/en/spoon,UsedFor,stir soup,/c/en/stir_soup,You can use [[a spoon]] to [[stir soup]],1.0\n"
                          "spoon,/c/en/spoon/n/wn/artifact,IsA,cutlery,/c/en/cutlery/n,\"[[spoon]] is a kind of [[cutlery]], say\",2.0\n"
                          "\"sudu,camca\",/c/id/sudu/n,Synonym,cuchara,/c/es/cuchara,,1.0\n");
  Result<ImportStats> stats = kb_->Import(file);
  ASSERT_TRUE(stats.ok()) << stats.status();
  EXPECT_EQ(stats->format, "flattened");
  EXPECT_EQ(stats->rows, 4u);
  EXPECT_EQ(stats->imported, 2u);
  EXPECT_EQ(stats->duplicates, 1u);
  EXPECT_EQ(stats->skipped, 1u) << "no English end";
  EXPECT_EQ(*kb_->EdgeCount(), 2u);

  Result<std::vector<Edge>> all = kb_->Query([] { EdgeQuery q; q.node = "/c/en/spoon"; return q; }());
  ASSERT_TRUE(all.ok()) << all.status();
  ASSERT_EQ(all->size(), 2u) << "the concept matches its senses (/c/en/spoon/n/wn/artifact)";
  EXPECT_EQ((*all)[0].rel, "/r/IsA") << "strongest first";
  EXPECT_EQ((*all)[0].surface_text, "[[spoon]] is a kind of [[cutlery]], say");
  EXPECT_EQ((*all)[1].uri, "/a/[/r/UsedFor/,/c/en/spoon/,/c/en/stir_soup/]");
  EXPECT_EQ(kb_->Query([] { EdgeQuery q; q.rel = "/r/UsedFor"; return q; }())->size(), 1u);
  EXPECT_EQ(kb_->Query([] { EdgeQuery q; q.start = "/c/en/spoon/n"; return q; }())->size(), 1u) << "a sense path matches itself and below only";
  EXPECT_EQ(kb_->Query([] { EdgeQuery q; q.node = "/c/en/cutlery"; q.other = "/c/en/spoon"; return q; }())->size(), 1u);
  EXPECT_EQ(kb_->Query([] { EdgeQuery q; q.node = "/c/en/spoon"; q.limit = 1; return q; }())->size(), 1u);
  EXPECT_EQ(kb_->Query([] { EdgeQuery q; q.start = "/c/en/spoon/n/w_"; return q; }())->size(), 0u)
      << "a URI's _ is a character, not a LIKE wildcard";
  EXPECT_EQ(kb_->Query([] { EdgeQuery q; q.start = "/c/en/spoon/n/wn"; return q; }())->size(), 1u);
  EXPECT_EQ(kb_->Query([] { EdgeQuery q; q.other = "/c/en/spoon"; return q; }()).status().code(), StatusCode::kInvalidArgument);
}

TEST_F(KnowledgeBaseTest, TheAssertionsDumpIsImported) {
  const auto file =
      Write("assertions.csv",
            "/a/[/r/CapableOf/,/c/en/knife/,/c/en/cut/]\t/r/CapableOf\t/c/en/knife\t/c/en/cut\t"
            "{\"dataset\": \"/d/conceptnet/4/en\", \"license\": \"cc:by/4.0\", \"surfaceText\": \"[[A knife]] can [[cut]]\", "
            "\"weight\": 3.46, \"surfaceStart\": \"A knife\", \"surfaceEnd\": \"cut\"}\n"
            "/a/[/r/UsedFor/,/c/en/grater/n/,/c/en/grating_cheese/]\t/r/UsedFor\t/c/en/grater/n\t/c/en/grating_cheese\t"
            "{\"weight\": 1.0}\n");
  Result<ImportStats> stats = kb_->Import(file);
  ASSERT_TRUE(stats.ok()) << stats.status();
  EXPECT_EQ(stats->format, "assertions");
  EXPECT_EQ(stats->imported, 2u);
  Result<std::vector<Edge>> knife = kb_->Query([] { EdgeQuery q; q.start = "/c/en/knife"; return q; }());
  ASSERT_EQ(knife->size(), 1u);
  EXPECT_EQ((*knife)[0].start_label, "A knife");
  EXPECT_DOUBLE_EQ((*knife)[0].weight, 3.46);
  EXPECT_EQ((*knife)[0].license, "cc:by/4.0");
  Result<std::vector<Edge>> grater = kb_->Query([] { EdgeQuery q; q.start = "/c/en/grater"; return q; }());
  ASSERT_EQ(grater->size(), 1u);
  EXPECT_EQ((*grater)[0].end_label, "grating cheese") << "labels from the URI when the dump has none";
  EXPECT_TRUE(kb_->Affords("grater", "grate")->affords);
  EXPECT_TRUE(kb_->Affords("knife", "cut")->affords);
  EXPECT_FALSE(kb_->Affords("knife", "grate")->affords);
}

TEST_F(KnowledgeBaseTest, AMalformedFileAddsNothingAndNamesItsLine) {
  const auto file = Write("bad.csv",
                          "subject,subject_id,relation,object,object_id,surface_text,weight\n"
                          "a spoon,/c/en/spoon,UsedFor,stir soup,/c/en/stir_soup,,1.0\n"
                          "a spoon,/c/en/spoon,UsedFor,eat,/c/en/eat,,heavy\n");
  Result<ImportStats> stats = kb_->Import(file);
  ASSERT_FALSE(stats.ok());
  EXPECT_EQ(stats.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(stats.status().message().find("line 3"), std::string::npos) << stats.status();
  EXPECT_NE(stats.status().message().find("heavy"), std::string::npos) << stats.status();
  EXPECT_EQ(*kb_->EdgeCount(), 0u) << "the file's transaction was rolled back";
  EXPECT_EQ(kb_->Import(dir_ / "none.csv").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(kb_->Import(Write("odd.csv", "one\ttwo\n")).status().code(), StatusCode::kDataLoss);
  EXPECT_EQ(kb_->Affords("spoon", "  ").status().code(), StatusCode::kInvalidArgument);
}

// The paper's Table 3 question, on 11,023 real ConceptNet edges.
TEST_F(KnowledgeBaseTest, TheSharedEdgesAnswerWhatAffordsStirAndSlice) {
  ANCHORING_SHARED_DATA_OR_SKIP(folder, "conceptnet/kitchen_robot_kg_requests_output");
  Result<ImportStats> stats = kb_->Import(folder);
  ASSERT_TRUE(stats.ok()) << stats.status();
  EXPECT_EQ(stats->files, 31u);
  EXPECT_EQ(stats->rows, 11023u);
  EXPECT_GT(stats->imported, 5000u);

  Result<Affordance> wooden = kb_->Affords("wooden spoon", "stir");
  ASSERT_TRUE(wooden.ok()) << wooden.status();
  EXPECT_TRUE(wooden->affords) << wooden->score;
  EXPECT_EQ(wooden->via, std::vector<std::string>{"/c/en/spoon"}) << "a wooden spoon IsA spoon";
  ASSERT_FALSE(wooden->edges.empty());
  EXPECT_EQ(wooden->edges[0].rel, "/r/UsedFor");
  Result<Affordance> nematode = kb_->Affords("nematode", "stir");
  ASSERT_TRUE(nematode.ok());
  EXPECT_FALSE(nematode->affords);
  EXPECT_EQ(nematode->score, 0.0);
  EXPECT_TRUE(kb_->Affords("knife", "slice")->affords);
  EXPECT_TRUE(kb_->Affords("spoon", "stirring")->affords);
  EXPECT_LT(kb_->Affords("knife", "stir")->score, kb_->Affords("spoon", "stir")->score);

  // Relatedness from the graph: a spoon and a fork share many neighbours
  // (cutlery, kitchen, ...); a spoon and a refrigerator fewer; a nematode none.
  const double fork = *kb_->Relatedness("spoon", "fork");
  const double fridge = *kb_->Relatedness("spoon", "refrigerator");
  EXPECT_GT(fork, fridge);
  EXPECT_GT(fork, 0.0);
  EXPECT_EQ(*kb_->Relatedness("spoon", "nematode"), 0.0);
  EXPECT_EQ(*kb_->Relatedness("spoon", "/c/en/spoon/n"), 1.0);
  EXPECT_EQ(kb_->Relatedness("spoon", "").status().code(), StatusCode::kInvalidArgument);

  Result<std::vector<Affordance>> stir = kb_->AffordingConcepts("stir", 5);
  ASSERT_TRUE(stir.ok()) << stir.status();
  ASSERT_FALSE(stir->empty());
  for (const Affordance& a : *stir) std::cout << "stir: " << a.concept_uri << " " << a.score << "\n";
  EXPECT_EQ(stir->front().concept_uri, "/c/en/spoon");
}

}  // namespace
}  // namespace anchoring::affordance
