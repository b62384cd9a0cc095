#include "anchoring/history/store.h"

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "anchoring/anchors/anchorer.h"

namespace anchoring::history {
namespace {

using anchors::Anchorer;
using anchors::AnchorerOptions;

// A real database file in a fresh temporary directory.
class StoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("anchord_store_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / "anchord.db").string();
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::unique_ptr<Store> OpenStore() {
    Result<std::unique_ptr<Store>> store = Store::Open(path_);
    EXPECT_TRUE(store.ok()) << store.status();
    return store.ok() ? std::move(store).value() : nullptr;
  }

  std::filesystem::path dir_;
  std::string path_;
};

Percept MakePercept(const std::string& category, float probability, Eigen::Vector3f position) {
  Percept p;
  p.categories = {{category, probability}};
  p.position = position;
  return p;
}

PerceptSet At(double seconds, std::vector<Percept> percepts) {
  PerceptSet set;
  set.stamp = TimeFromSeconds(1000 + seconds);
  set.percepts = std::move(percepts);
  return set;
}

Time T(double seconds) { return TimeFromSeconds(1000 + seconds); }

// A mug seen for 2 s moving along x, and an orange seen once at 0.5 s and
// deleted when its lifespan ran out (at 3.0 s); the mug is lost at 4.5 s.
void RecordScene(Anchorer& anchorer, Store& store) {
  for (int i = 0; i <= 20; ++i) {
    std::vector<Percept> percepts = {MakePercept("coffee_mug", 0.6f, Eigen::Vector3f(0.01f * i, 0, 1))};
    if (i == 5) percepts.push_back(MakePercept("orange", 0.4f, Eigen::Vector3f(0.3f, 0, 1)));
    store.Append(anchorer.Update(At(0.1 * i, percepts)));
  }
  for (int i = 21; i <= 50; ++i) store.Append(anchorer.Update(At(0.1 * i, {})));
}

TEST_F(StoreTest, OpenAppliesTheMigrations) {
  auto store = OpenStore();
  ASSERT_NE(store, nullptr);
  ASSERT_FALSE(Migrations().empty());
  EXPECT_EQ(store->schema_version(), Migrations().back().first);
}

// What was appended can be read back: anchors, one anchor's history in a
// window (with a limit), and events in a window.
TEST_F(StoreTest, RecordsAnchorsSamplesAndEvents) {
  auto store = OpenStore();
  Anchorer anchorer(AnchorerOptions{});
  RecordScene(anchorer, *store);
  ASSERT_TRUE(store->Flush().ok());

  Result<AnchorRecord> mug = store->FindAnchor(AnchorId("coffee-mug-1"));
  ASSERT_TRUE(mug.ok()) << mug.status();
  EXPECT_EQ(mug->anchor.category, "coffee_mug");
  EXPECT_NEAR(mug->anchor.confidence, 0.6, 1e-6);
  EXPECT_EQ(mug->anchor.observations, 21u);
  EXPECT_TRUE(mug->anchor.last_position().isApprox(Eigen::Vector3f(0.2f, 0, 1)));

  Result<std::vector<PositionRecord>> window = store->History(AnchorId("coffee-mug-1"), T(0.5), T(1.0), 100);
  ASSERT_TRUE(window.ok());
  ASSERT_EQ(window->size(), 6u);
  EXPECT_EQ(window->front().t, T(0.5));
  EXPECT_NEAR(window->front().position.x(), 0.05f, 1e-6);
  EXPECT_EQ(store->History(AnchorId("coffee-mug-1"), T(0), T(10), 3)->size(), 3u);

  EventQuery all;
  Result<std::vector<EventRecord>> events = store->Events(all);
  ASSERT_TRUE(events.ok());
  std::vector<std::string> kinds;
  for (const EventRecord& e : *events) kinds.push_back(std::string(anchors::EventKindName(e.event.kind)) + ":" +
                                                       e.event.anchor_id.value());
  // Continuous re-acquires (the mug seen frame after frame) are not stored by default.
  EXPECT_EQ(kinds.front(), "acquire:coffee-mug-1");
  EXPECT_NE(std::find(kinds.begin(), kinds.end(), "acquire:orange-1"), kinds.end());
  EXPECT_NE(std::find(kinds.begin(), kinds.end(), "delete:orange-1"), kinds.end());
  EXPECT_NE(std::find(kinds.begin(), kinds.end(), "lost:coffee-mug-1"), kinds.end());
  EventQuery orange;
  orange.anchor_id = AnchorId("orange-1");
  EXPECT_EQ(store->Events(orange)->size(), 2u);
}

// Issue 7: the feedback's repairs are kept. A spoon's track breaks and a
// "nematode" is acquired where it went; merged and relabelled, the history
// has the merge and relabel events, the nematode deleted, and the spoon's
// trajectory through the nematode's samples.
TEST_F(StoreTest, KeepsMergesAndRelabels) {
  auto store = OpenStore();
  Anchorer anchorer(AnchorerOptions{});
  for (int i = 0; i < 10; ++i)
    store->Append(anchorer.Update(At(0.1 * i, {MakePercept("wooden_spoon", 0.8f, Eigen::Vector3f(0, 0, 1))})));
  for (int i = 0; i < 5; ++i)
    store->Append(anchorer.Update(At(1.5 + 0.1 * i, {MakePercept("nematode", 0.6f, Eigen::Vector3f(0.2f, 0, 1))})));
  Result<anchors::AnchorDelta> merged = anchorer.Merge(AnchorId("nematode-1"), AnchorId("wooden-spoon-1"), T(2.0));
  ASSERT_TRUE(merged.ok()) << merged.status();
  store->Append(std::move(merged).value());
  Result<anchors::AnchorDelta> relabelled = anchorer.Relabel(AnchorId("wooden-spoon-1"), "ladle", T(2.0));
  ASSERT_TRUE(relabelled.ok()) << relabelled.status();
  store->Append(std::move(relabelled).value());
  ASSERT_TRUE(store->Flush().ok());

  EventQuery nematode;
  nematode.anchor_id = AnchorId("nematode-1");
  const Result<std::vector<EventRecord>> events = store->Events(nematode);
  ASSERT_TRUE(events.ok()) << events.status();
  ASSERT_FALSE(events->empty());
  EXPECT_EQ(events->back().event.kind, anchors::EventKind::kMerge);
  EXPECT_EQ(events->back().event.details.at("into"), "wooden-spoon-1");
  EXPECT_EQ(store->FindAnchor(AnchorId("nematode-1"))->state, "deleted");

  const Result<AnchorRecord> spoon = store->FindAnchor(AnchorId("wooden-spoon-1"));
  ASSERT_TRUE(spoon.ok()) << spoon.status();
  EXPECT_EQ(spoon->anchor.category, "ladle");
  EXPECT_EQ(spoon->anchor.observations, 15u);
  const Result<std::vector<PositionRecord>> path = store->History(AnchorId("wooden-spoon-1"), T(0), T(3), 100);
  ASSERT_TRUE(path.ok());
  EXPECT_EQ(path->size(), 15u);
  EXPECT_NEAR(path->back().position.x(), 0.2f, 1e-6);
  EventQuery spoon_events;
  spoon_events.anchor_id = AnchorId("wooden-spoon-1");
  EXPECT_EQ(store->Events(spoon_events)->back().event.kind, anchors::EventKind::kRelabel);
  EXPECT_TRUE(spoon->anchor.category_decided);
}

// A wooden spoon seen for a second (10 frames, 0.8), that feedback relabels
// a ladle at 1 s.
void RecordRelabelledSpoon(Anchorer& anchorer, Store& store) {
  for (int i = 0; i < 10; ++i)
    store.Append(anchorer.Update(At(0.1 * i, {MakePercept("wooden_spoon", 0.8f, Eigen::Vector3f(0, 0, 1))})));
  Result<anchors::AnchorDelta> relabelled = anchorer.Relabel(AnchorId("wooden-spoon-1"), "ladle", T(1.0));
  ASSERT_TRUE(relabelled.ok()) << relabelled.status();
  store.Append(std::move(relabelled).value());
}

// A category that feedback decided stays decided across a restart: the
// restored ladle is not read back into a wooden spoon by the percepts that
// the classifier still reads as one.
TEST_F(StoreTest, RestartKeepsADecidedCategory) {
  {
    auto store = OpenStore();
    Anchorer anchorer(AnchorerOptions{});
    RecordRelabelledSpoon(anchorer, *store);
  }  // the destructor commits what is queued
  auto store = OpenStore();
  Result<StoredState> state = store->LoadState();
  ASSERT_TRUE(state.ok()) << state.status();
  ASSERT_EQ(state->anchors.size(), 1u);
  EXPECT_TRUE(state->anchors[0].category_decided);
  Anchorer anchorer(AnchorerOptions{});
  anchorer.Restore(state->anchors, state->symbol_counters);
  for (int i = 0; i < 10; ++i)
    anchorer.Update(At(2 + 0.1 * i, {MakePercept("wooden_spoon", 0.9f, Eigen::Vector3f(0, 0, 1))}));
  const anchors::Anchor* restored = anchorer.snapshot()->Find(AnchorId("wooden-spoon-1"));
  ASSERT_NE(restored, nullptr);
  EXPECT_EQ(restored->category, "ladle");
  EXPECT_TRUE(restored->category_decided);
}

// The anchor space as it was: the orange existed at 1 s and was gone at 3.5 s;
// the mug was at x = 0.1 at 1 s, and lost at 4.8 s.
TEST_F(StoreTest, AnswersTheAnchorSpaceAtAPastTime) {
  auto store = OpenStore();
  Anchorer anchorer(AnchorerOptions{});
  RecordScene(anchorer, *store);
  ASSERT_TRUE(store->Flush().ok());

  Result<std::vector<AnchorRecord>> at1 = store->AnchorsAt(T(1.0));
  ASSERT_TRUE(at1.ok()) << at1.status();
  ASSERT_EQ(at1->size(), 2u);
  EXPECT_EQ((*at1)[0].anchor.anchor_id.value(), "coffee-mug-1");
  EXPECT_NEAR((*at1)[0].anchor.last_position().x(), 0.10f, 1e-6);
  EXPECT_EQ((*at1)[0].state, "active");
  EXPECT_EQ((*at1)[1].anchor.anchor_id.value(), "orange-1");

  Result<std::vector<AnchorRecord>> at4 = store->AnchorsAt(T(4.8));
  ASSERT_EQ(at4->size(), 1u);
  EXPECT_EQ((*at4)[0].state, "lost");
  EXPECT_TRUE(store->AnchorsAt(T(-1.0))->empty());
  EXPECT_EQ(store->AnchorsAt(T(1.0), std::string("orange"))->size(), 1u);
}

// The anchor space at a past time has the categories it had then: a spoon
// that feedback relabelled a ladle at 1 s was a wooden spoon at 0.5 s, not
// yet decided, and the category filter asks for that one.
TEST_F(StoreTest, AnswersTheCategoryAnAnchorHadThen) {
  auto store = OpenStore();
  Anchorer anchorer(AnchorerOptions{});
  RecordRelabelledSpoon(anchorer, *store);
  ASSERT_TRUE(store->Flush().ok());

  Result<std::vector<AnchorRecord>> before = store->AnchorsAt(T(0.5));
  ASSERT_TRUE(before.ok()) << before.status();
  ASSERT_EQ(before->size(), 1u);
  EXPECT_EQ((*before)[0].anchor.category, "wooden_spoon");
  EXPECT_NEAR((*before)[0].anchor.confidence, 0.8, 0.02);
  EXPECT_FALSE((*before)[0].anchor.category_decided);
  Result<std::vector<AnchorRecord>> after = store->AnchorsAt(T(1.5));
  ASSERT_TRUE(after.ok()) << after.status();
  ASSERT_EQ(after->size(), 1u);
  EXPECT_EQ((*after)[0].anchor.category, "ladle");
  EXPECT_TRUE((*after)[0].anchor.category_decided);

  EXPECT_EQ(store->AnchorsAt(T(0.5), std::string("wooden_spoon"))->size(), 1u);
  EXPECT_TRUE(store->AnchorsAt(T(0.5), std::string("ladle"))->empty());
  EXPECT_TRUE(store->AnchorsAt(T(1.5), std::string("wooden_spoon"))->empty());
  EXPECT_EQ(store->AnchorsAt(T(1.5), std::string("ladle"))->size(), 1u);
}

// A restarted daemon continues where it stopped: anchors and counters survive,
// so the next orange is orange-2, and the mug comes back as coffee-mug-1.
TEST_F(StoreTest, RestartContinuesAnchorsAndSymbols) {
  {
    auto store = OpenStore();
    Anchorer anchorer(AnchorerOptions{});
    RecordScene(anchorer, *store);
  }  // the destructor commits what is queued
  auto store = OpenStore();
  Result<StoredState> state = store->LoadState();
  ASSERT_TRUE(state.ok()) << state.status();
  ASSERT_EQ(state->anchors.size(), 1u);
  EXPECT_EQ(state->symbol_counters.at("orange"), 1u);
  Anchorer anchorer(AnchorerOptions{});
  anchorer.Restore(state->anchors, state->symbol_counters);
  const auto delta = anchorer.Update(At(10, {MakePercept("coffee_mug", 0.6f, Eigen::Vector3f(0.2f, 0, 1)),
                                             MakePercept("orange", 0.4f, Eigen::Vector3f(-0.3f, 0, 1))}));
  std::vector<std::string> ids;
  for (const auto& e : delta.events) ids.push_back(e.anchor_id.value());
  EXPECT_EQ(ids, (std::vector<std::string>{"coffee-mug-1", "orange-2"}));
}

TEST_F(StoreTest, UnknownAnchorIsNotFound) {
  auto store = OpenStore();
  const Status s = store->FindAnchor(AnchorId("a-42")).status();
  EXPECT_EQ(s.code(), StatusCode::kNotFound);
  EXPECT_EQ(s.message(), "anchor 'a-42' does not exist");
  EXPECT_EQ(store->History(AnchorId("a-42"), T(0), T(1), 10).status().code(), StatusCode::kNotFound);
}

TEST_F(StoreTest, NotADatabaseIsDataLoss) {
  std::ofstream(path_) << "this is a text file, not SQLite, and it is long enough to have a header page";
  const Status s = Store::Open(path_).status();
  EXPECT_EQ(s.code(), StatusCode::kDataLoss) << s;
}

TEST_F(StoreTest, NewerSchemaIsRefused) {
  OpenStore().reset();
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "INSERT INTO schema_migrations VALUES (9999, 0)", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
  const Status s = Store::Open(path_).status();
  EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition) << s;
  EXPECT_NE(s.message().find("9999"), std::string::npos);
}

TEST_F(StoreTest, AVersion1DatabaseMigratesKeepingItsEventsAndTakesActionEvents) {
  // A database as the first release left it: migration 1 only, one event.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  const std::string v1 = Migrations().front().second +
                         "CREATE TABLE schema_migrations (version INTEGER PRIMARY KEY, applied_at INTEGER NOT NULL);"
                         "INSERT INTO schema_migrations VALUES (1, 0);"
                         "INSERT INTO events (t, kind, anchor_id, details) VALUES (5000000, 'acquire', 'bowl-1', '{}');";
  ASSERT_EQ(sqlite3_exec(db, v1.c_str(), nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
  sqlite3_close(db);
  std::unique_ptr<Store> store = OpenStore();
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(store->schema_version(), 4) << "0002, 0003 (episodes, issue 8) and 0004 (category_decided)";
  anchors::AnchorDelta delta;
  delta.stamp = TimeFromSeconds(6);
  anchors::AnchorEvent action;
  action.kind = anchors::EventKind::kAction;
  action.anchor_id = AnchorId("whisk-1");
  action.stamp = TimeFromSeconds(6);
  action.details = {{"phase", "start"}, {"action", "stir"}, {"with", "bowl-1"}};
  delta.events.push_back(action);
  store->Append(delta);
  ASSERT_TRUE(store->Flush().ok());
  Result<std::vector<EventRecord>> events = store->Events({});
  ASSERT_TRUE(events.ok()) << events.status();
  ASSERT_EQ(events->size(), 2u);
  EXPECT_EQ((*events)[0].event.kind, anchors::EventKind::kAcquire);
  EXPECT_EQ((*events)[0].event.anchor_id, AnchorId("bowl-1"));
  EXPECT_EQ((*events)[1].event.kind, anchors::EventKind::kAction);
  EXPECT_EQ((*events)[1].event.details.at("with"), "bowl-1");
}

TEST_F(StoreTest, UnwritableLocationIsUnavailable) {
  EXPECT_EQ(Store::Open("/nonexistent/dir/anchord.db").status().code(), StatusCode::kUnavailable);
}

// Issue 8: labelled episodes are written, listed newest first (by action
// too) and found by id, with their sentence and anchors in the order written;
// they survive a reopen.
TEST_F(StoreTest, EpisodesAreAppendedListedAndFound) {
  {
    std::unique_ptr<Store> store = OpenStore();
    ASSERT_NE(store, nullptr);
    EXPECT_EQ(store->schema_version(), Migrations().back().first);
    EpisodeRecord slice;
    slice.action = "slice";
    slice.from = TimeFromSeconds(10);
    slice.to = TimeFromSeconds(12.5);
    slice.text = "I am slicing the lemon with the knife";
    slice.created = TimeFromSeconds(20);
    slice.anchors = {{AnchorId("lemon-1"), "patient", "lemon", "lemon", "partner"},
                     {AnchorId("knife-1"), "tool", "knife", "knife", "mover"}};
    Result<EpisodeRecord> first = store->AppendEpisode(slice);
    ASSERT_TRUE(first.ok()) << first.status();
    EXPECT_EQ(first->episode_id, 1);
    EpisodeRecord stir = slice;
    stir.action = "stir";
    stir.text = "stir the bowl";
    stir.anchors = {{AnchorId("bowl-1"), "patient", "bowl", "bowl", "mover"}};
    Result<EpisodeRecord> second = store->AppendEpisode(stir);
    ASSERT_TRUE(second.ok()) << second.status();
    EXPECT_EQ(second->episode_id, 2);
  }
  std::unique_ptr<Store> store = OpenStore();
  ASSERT_NE(store, nullptr);
  Result<std::vector<EpisodeRecord>> all = store->Episodes({});
  ASSERT_TRUE(all.ok()) << all.status();
  ASSERT_EQ(all->size(), 2u);
  EXPECT_EQ((*all)[0].episode_id, 2) << "newest first";
  EXPECT_EQ((*all)[1].episode_id, 1);
  Result<std::vector<EpisodeRecord>> slices = store->Episodes({std::string("slice"), 10});
  ASSERT_TRUE(slices.ok());
  ASSERT_EQ(slices->size(), 1u);
  const EpisodeRecord& e = (*slices)[0];
  EXPECT_EQ(e.action, "slice");
  EXPECT_EQ(e.text, "I am slicing the lemon with the knife");
  EXPECT_EQ(e.source, "sentence");
  EXPECT_EQ(e.from, TimeFromSeconds(10));
  EXPECT_EQ(e.to, TimeFromSeconds(12.5));
  EXPECT_EQ(e.created, TimeFromSeconds(20));
  ASSERT_EQ(e.anchors.size(), 2u);
  EXPECT_EQ(e.anchors[0].anchor_id, AnchorId("lemon-1"));
  EXPECT_EQ(e.anchors[0].role, "patient");
  EXPECT_EQ(e.anchors[0].trajectory_slot, "partner");
  EXPECT_EQ(e.anchors[1].anchor_id, AnchorId("knife-1"));
  EXPECT_EQ(e.anchors[1].phrase, "knife");
  EXPECT_EQ(store->Episodes({std::nullopt, 1})->size(), 1u);
  Result<EpisodeRecord> found = store->FindEpisode(1);
  ASSERT_TRUE(found.ok()) << found.status();
  EXPECT_EQ(found->anchors.size(), 2u);
  Result<EpisodeRecord> missing = store->FindEpisode(99);
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
  EXPECT_EQ(missing.status().message(), "episode 99 does not exist");
}

// Issue 8: an episode is written whole or not at all (a slot outside the
// CHECK fails the transaction, and leaves no sentence behind).
TEST_F(StoreTest, AFailedEpisodeLeavesNothing) {
  std::unique_ptr<Store> store = OpenStore();
  ASSERT_NE(store, nullptr);
  EpisodeRecord bad;
  bad.action = "stir";
  bad.text = "stir the bowl";
  bad.anchors = {{AnchorId("bowl-1"), "patient", "bowl", "bowl", "sideways"}};
  EXPECT_EQ(store->AppendEpisode(bad).status().code(), StatusCode::kFailedPrecondition);
  EXPECT_TRUE(store->Episodes({})->empty());
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* count = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT count(*) FROM sentences", -1, &count, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(count), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(count, 0), 0);
  sqlite3_finalize(count);
  sqlite3_close(db);
}

}  // namespace
}  // namespace anchoring::history
