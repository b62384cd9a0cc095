// ConceptNetCache in a real SQLite file: positive and negative entries,
// their TTLs, stale entries, and a reopen.
#include "anchoring/affordance/conceptnet_cache.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

namespace anchoring::affordance {
namespace {

using std::chrono::hours;
using std::chrono::seconds;

class ConceptNetCacheTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("anchord_cn_cache_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string db() const { return (dir_ / "anchord.db").string(); }
  std::filesystem::path dir_;
  const std::chrono::system_clock::time_point t0_{seconds(1'700'000'000)};
};

// Positive entries last 30 days, negative ones 1 day; past that they are
// returned stale; everything survives closing and reopening the file.
TEST_F(ConceptNetCacheTest, PositiveAndNegativeEntriesExpireAndSurviveReopen) {
  {
    auto cache = ConceptNetCache::Open(db());
    ASSERT_TRUE(cache.ok()) << cache.status();
    ASSERT_TRUE((*cache)->PutPositive("/c/en/spoon?limit=1000", R"({"edges": [1]})", t0_).ok());
    ASSERT_TRUE((*cache)->PutNegative("/c/en/nematode?limit=1000", CacheEntryKind::kEmpty, t0_).ok());
    ASSERT_TRUE((*cache)->PutNegative("/c/xx/nothing?limit=1000", CacheEntryKind::kNotFound, t0_).ok());
    Result<std::optional<CacheEntry>> none = (*cache)->Get("/c/en/fork?limit=1000", t0_);
    ASSERT_TRUE(none.ok());
    EXPECT_FALSE(none->has_value());
  }
  auto cache = ConceptNetCache::Open(db());
  ASSERT_TRUE(cache.ok()) << cache.status();
  EXPECT_EQ(*(*cache)->EntryCount(), 3u);
  auto spoon = (*cache)->Get("/c/en/spoon?limit=1000", t0_ + hours(24 * 29));
  ASSERT_TRUE(spoon.ok() && spoon->has_value());
  EXPECT_EQ((*spoon)->kind, CacheEntryKind::kPositive);
  EXPECT_EQ((*spoon)->body, R"({"edges": [1]})");
  EXPECT_FALSE((*spoon)->stale);
  EXPECT_EQ((*spoon)->fetched_at, t0_);
  EXPECT_EQ((*spoon)->expires_at, t0_ + hours(24 * 30));
  EXPECT_TRUE((*(*cache)->Get("/c/en/spoon?limit=1000", t0_ + hours(24 * 30)))->stale);

  auto nematode = (*cache)->Get("/c/en/nematode?limit=1000", t0_ + hours(23));
  ASSERT_TRUE(nematode.ok() && nematode->has_value());
  EXPECT_EQ((*nematode)->kind, CacheEntryKind::kEmpty);
  EXPECT_TRUE((*nematode)->negative());
  EXPECT_FALSE((*nematode)->stale);
  EXPECT_TRUE((*(*cache)->Get("/c/en/nematode?limit=1000", t0_ + hours(24)))->stale);
  EXPECT_EQ((*(*cache)->Get("/c/xx/nothing?limit=1000", t0_))->kind, CacheEntryKind::kNotFound);

  // A new answer replaces the old one and its expiry.
  ASSERT_TRUE((*cache)->PutPositive("/c/en/nematode?limit=1000", R"({"edges": [2]})", t0_ + hours(48)).ok());
  auto again = (*cache)->Get("/c/en/nematode?limit=1000", t0_ + hours(48));
  EXPECT_EQ((*again)->kind, CacheEntryKind::kPositive);
  EXPECT_FALSE((*again)->stale);
  EXPECT_EQ(*(*cache)->EntryCount(), 3u);
}

// Configurable TTLs; a zero TTL is stale at once.
TEST_F(ConceptNetCacheTest, TtlsAreConfigurable) {
  ConceptNetCacheOptions o;
  o.positive_ttl = seconds(10);
  o.negative_ttl = seconds(0);
  auto cache = ConceptNetCache::Open(db(), o);
  ASSERT_TRUE(cache.ok());
  ASSERT_TRUE((*cache)->PutPositive("k", "{}", t0_).ok());
  ASSERT_TRUE((*cache)->PutNegative("n", CacheEntryKind::kNotFound, t0_).ok());
  EXPECT_FALSE((*(*cache)->Get("k", t0_ + seconds(9)))->stale);
  EXPECT_TRUE((*(*cache)->Get("k", t0_ + seconds(10)))->stale);
  EXPECT_TRUE((*(*cache)->Get("n", t0_))->stale);
}

}  // namespace
}  // namespace anchoring::affordance
