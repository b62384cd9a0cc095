#include "anchoring/anchors/anchorer.h"

#include <gtest/gtest.h>

namespace anchoring::anchors {
namespace {

Percept MakePercept(const std::string& category, float probability, Eigen::Vector3f position,
                    std::optional<std::uint32_t> track = std::nullopt) {
  Percept p;
  if (!category.empty()) p.categories = {{category, probability}};
  p.position = position;
  if (track) p.track = TrackId(*track);
  return p;
}

PerceptSet At(double seconds, std::vector<Percept> percepts) {
  PerceptSet set;
  set.stamp = TimeFromSeconds(1000 + seconds);
  set.percepts = std::move(percepts);
  return set;
}

std::vector<std::string> Kinds(const AnchorDelta& d) {
  std::vector<std::string> kinds;
  for (const AnchorEvent& e : d.events) kinds.push_back(std::string(EventKindName(e.kind)) + ":" + e.anchor_id.value());
  return kinds;
}

const Eigen::Vector3f kMugAt(0.0f, 0.1f, 1.0f);

// A first percept acquires "coffee-mug-1"; the same object a frame later re-acquires it.
TEST(AnchorerTest, AcquiresThenReacquires) {
  Anchorer anchorer(AnchorerOptions{});
  EXPECT_EQ(Kinds(anchorer.Update(At(0, {MakePercept("coffee_mug", 0.6f, kMugAt)}))),
            std::vector<std::string>{"acquire:coffee-mug-1"});
  EXPECT_EQ(Kinds(anchorer.Update(At(0.1, {MakePercept("coffee_mug", 0.55f, kMugAt)}))),
            std::vector<std::string>{"reacquire:coffee-mug-1"});
  const auto set = anchorer.snapshot();
  ASSERT_EQ(set->anchors.size(), 1u);
  EXPECT_EQ(set->anchors[0].volatile_attributes.at(kPositionAttribute).size(), 2u);
  EXPECT_EQ(set->anchors[0].observations, 2u);
}

// Re-acquire needs d_obj > 0.3 or d_pos > 0.9 (paper §3.2). Each case starts
// from one mug anchor (confidence 0.6) and shows one percept.
TEST(AnchorerTest, ThresholdsDecideAcquireOrReacquire) {
  auto first_event = [](const Percept& p) {
    Anchorer anchorer(AnchorerOptions{});
    anchorer.Update(At(0, {MakePercept("coffee_mug", 0.6f, kMugAt)}));
    return Kinds(anchorer.Update(At(0.1, {p})));
  };
  using Events = std::vector<std::string>;
  // Another category 5 cm away: d_obj = 0, d_pos = 0.95 > 0.9.
  EXPECT_EQ(first_event(MakePercept("cup", 0.6f, kMugAt + Eigen::Vector3f(0.05f, 0, 0))),
            Events{"reacquire:coffee-mug-1"});
  // Another category 20 cm away: d_obj = 0, d_pos = 0.82.
  EXPECT_EQ(first_event(MakePercept("cup", 0.6f, kMugAt + Eigen::Vector3f(0.2f, 0, 0))), Events{"acquire:cup-1"});
  // The same category 50 cm away, a close confidence: d_obj = exp(-0.05/0.33) = 0.86.
  EXPECT_EQ(first_event(MakePercept("coffee_mug", 0.55f, kMugAt + Eigen::Vector3f(0, 0.5f, 0))),
            Events{"reacquire:coffee-mug-1"});
  // The same category 50 cm away, a far confidence: d_obj = exp(-0.4/0.12) = 0.036.
  EXPECT_EQ(first_event(MakePercept("coffee_mug", 0.2f, kMugAt + Eigen::Vector3f(0, 0.5f, 0))),
            Events{"acquire:coffee-mug-2"});
}

TEST(AnchorerTest, SymbolsComeFromTheCategory) {
  EXPECT_EQ(MakeSymbol("coffee_mug", 1), "coffee-mug-1");
  EXPECT_EQ(MakeSymbol("wooden spoon", 12), "wooden-spoon-12");
  EXPECT_EQ(MakeSymbol("", 3), "object-3");
  EXPECT_EQ(CategoryOfSymbol("coffee-mug-1"), "coffee_mug");
  EXPECT_EQ(CategoryOfSymbol(MakeSymbol("beer_bottle", 12)), "beer_bottle");
  EXPECT_EQ(CategoryOfSymbol("coffee-mug"), "");
  EXPECT_EQ(CategoryOfSymbol("-3"), "");
  EXPECT_EQ(CategoryOfSymbol("mug-"), "");
  Anchorer anchorer(AnchorerOptions{});
  anchorer.Update(At(0, {MakePercept("", 0, kMugAt)}));
  EXPECT_EQ(anchorer.snapshot()->anchors[0].anchor_id.value(), "object-1");
}

// An unconfirmed anchor is deleted once 2.5 s pass without an update.
TEST(AnchorerTest, LifespanDeletesNewAnchors) {
  Anchorer anchorer(AnchorerOptions{});
  anchorer.Update(At(0, {MakePercept("orange", 0.4f, kMugAt)}));
  EXPECT_TRUE(anchorer.Update(At(1.0, {})).events.empty());
  EXPECT_TRUE(anchorer.Update(At(2.4, {})).events.empty());
  EXPECT_EQ(Kinds(anchorer.Update(At(2.6, {}))), std::vector<std::string>{"delete:orange-1"});
  EXPECT_TRUE(anchorer.snapshot()->anchors.empty());
}

// Each update resets the lifespan.
TEST(AnchorerTest, UpdatesResetTheLifespan) {
  Anchorer anchorer(AnchorerOptions{});
  for (int i = 0; i <= 4; ++i) anchorer.Update(At(2.0 * i, {MakePercept("orange", 0.4f, kMugAt)}));
  EXPECT_TRUE(anchorer.Update(At(8.0 + 2.4, {})).events.empty());
}

// A confirmed anchor becomes lost, keeps its symbol, and is re-acquired when
// the object comes back; the paper's rule (delete_confirmed) deletes it.
TEST(AnchorerTest, ConfirmedAnchorsAreLostThenReacquired) {
  Anchorer anchorer(AnchorerOptions{});
  for (int i = 0; i <= 12; ++i) anchorer.Update(At(0.1 * i, {MakePercept("orange", 0.4f, kMugAt)}));
  EXPECT_TRUE(anchorer.snapshot()->anchors[0].confirmed);
  EXPECT_EQ(Kinds(anchorer.Update(At(1.2 + 2.6, {}))), std::vector<std::string>{"lost:orange-1"});
  EXPECT_EQ(anchorer.snapshot()->anchors[0].state, AnchorState::kLost);
  EXPECT_TRUE(anchorer.Update(At(30, {})).events.empty());  // lost anchors do not count down
  EXPECT_EQ(Kinds(anchorer.Update(At(31, {MakePercept("orange", 0.42f, kMugAt)}))),
            std::vector<std::string>{"reacquire:orange-1"});
  EXPECT_EQ(anchorer.snapshot()->anchors[0].state, AnchorState::kActive);

  AnchorerOptions paper;
  paper.delete_confirmed = true;
  Anchorer strict(paper);
  for (int i = 0; i <= 12; ++i) strict.Update(At(0.1 * i, {MakePercept("orange", 0.4f, kMugAt)}));
  EXPECT_EQ(Kinds(strict.Update(At(1.2 + 2.6, {}))), std::vector<std::string>{"delete:orange-1"});
}

// A percept from a tracker bound to an anchor appends to it (track), however
// far it moved and whatever the classifier says meanwhile.
TEST(AnchorerTest, TrackAppendsUnderTheBoundAnchor) {
  Anchorer anchorer(AnchorerOptions{});
  anchorer.Update(At(0, {MakePercept("wooden_spoon", 0.7f, kMugAt, 7)}));
  const Eigen::Vector3f far = kMugAt + Eigen::Vector3f(0.4f, 0, 0);
  EXPECT_EQ(Kinds(anchorer.Update(At(0.1, {MakePercept("knife", 0.9f, far, 7)}))),
            std::vector<std::string>{"track:wooden-spoon-1"});
  const Anchor& a = anchorer.snapshot()->anchors[0];
  EXPECT_EQ(a.track, TrackId(7));
  EXPECT_TRUE(a.last_position().isApprox(far));
}

// While its tracker lives (the spoon is occluded, or in contact with the
// bowl), an anchor is held: a percept of another tracker close to it (the
// hand reaching in) acquires its own anchor instead of re-acquiring it. Once
// that tracker is gone, the paper's rule applies again.
TEST(AnchorerTest, ALiveTrackerHoldsItsAnchor) {
  Anchorer anchorer(AnchorerOptions{});
  PerceptSet first = At(0, {MakePercept("wooden_spoon", 0.7f, kMugAt, 7)});
  first.live_tracks = {TrackId(7)};
  anchorer.Update(first);
  PerceptSet hand = At(0.1, {MakePercept("hand", 0.9f, kMugAt + Eigen::Vector3f(0.03f, 0, 0), 8)});
  hand.live_tracks = {TrackId(7), TrackId(8)};
  EXPECT_EQ(Kinds(anchorer.Update(hand)), std::vector<std::string>{"acquire:hand-1"});
  PerceptSet again = At(0.2, {MakePercept("wooden_spoon", 0.7f, kMugAt, 9)});
  again.live_tracks = {TrackId(8), TrackId(9)};
  EXPECT_EQ(Kinds(anchorer.Update(again)), std::vector<std::string>{"reacquire:wooden-spoon-1"});
}

// Two mugs next to one anchor: one-to-one gives the second its own anchor;
// the paper's literal rule lets both re-acquire the same one.
TEST(AnchorerTest, OneToOneVersusPaperAssignment) {
  const std::vector<Percept> two = {MakePercept("coffee_mug", 0.6f, kMugAt),
                                    MakePercept("coffee_mug", 0.6f, kMugAt + Eigen::Vector3f(0.08f, 0, 0))};
  Anchorer one_to_one(AnchorerOptions{});
  one_to_one.Update(At(0, {MakePercept("coffee_mug", 0.6f, kMugAt)}));
  EXPECT_EQ(Kinds(one_to_one.Update(At(0.1, two))),
            (std::vector<std::string>{"reacquire:coffee-mug-1", "acquire:coffee-mug-2"}));

  AnchorerOptions options;
  options.assignment = AnchorerOptions::Assignment::kPaper;
  Anchorer paper(options);
  paper.Update(At(0, {MakePercept("coffee_mug", 0.6f, kMugAt)}));
  EXPECT_EQ(Kinds(paper.Update(At(0.1, two))), std::vector<std::string>{"reacquire:coffee-mug-1"});
  EXPECT_EQ(paper.snapshot()->anchors.size(), 1u);
}

// The category distribution is the mean over observations; the category and
// confidence are its maximum.
TEST(AnchorerTest, CategoryDistributionAccumulates) {
  Anchorer anchorer(AnchorerOptions{});
  Percept first = MakePercept("cup", 0.5f, kMugAt);
  first.categories.push_back({"coffee_mug", 0.4f});
  anchorer.Update(At(0, {first}));
  Percept second = MakePercept("coffee_mug", 0.8f, kMugAt);
  anchorer.Update(At(0.1, {second}));
  const Anchor& a = anchorer.snapshot()->anchors[0];
  EXPECT_NEAR(a.category_distribution.at("cup"), 0.25, 1e-6);
  EXPECT_NEAR(a.category_distribution.at("coffee_mug"), 0.6, 1e-6);
  EXPECT_EQ(a.category, "coffee_mug");
  EXPECT_NEAR(a.confidence, 0.6, 1e-6);
  EXPECT_EQ(a.anchor_id.value(), "cup-1");  // the symbol stays what it was
}

// A further volatile attribute is recorded beside the position.
class MeanColour final : public VolatileAttributeExtractor {
 public:
  std::string name() const override { return "colour"; }
  std::optional<std::vector<float>> Extract(const Percept& p) const override {
    return std::vector<float>{static_cast<float>(p.point_count), 0.5f, 0.25f};
  }
};

TEST(AnchorerTest, ExtraVolatileAttributes) {
  std::vector<std::unique_ptr<VolatileAttributeExtractor>> extra;
  extra.push_back(std::make_unique<MeanColour>());
  Anchorer anchorer(AnchorerOptions{}, std::move(extra));
  const AnchorDelta d = anchorer.Update(At(0, {MakePercept("lemon", 0.5f, kMugAt)}));
  ASSERT_EQ(d.samples.size(), 2u);
  EXPECT_EQ(d.samples[1].attribute, "colour");
  EXPECT_EQ(anchorer.snapshot()->anchors[0].volatile_attributes.at("colour").back().values[1], 0.5f);
}

// A restart continues symbols from the stored counters.
TEST(AnchorerTest, RestoreContinuesSymbols) {
  Anchorer first(AnchorerOptions{});
  first.Update(At(0, {MakePercept("lemon", 0.5f, kMugAt)}));
  Anchor saved = first.snapshot()->anchors[0];
  Anchorer second(AnchorerOptions{});
  second.Restore({saved}, first.symbol_counters());
  EXPECT_EQ(second.snapshot()->anchors[0].state, AnchorState::kLost);
  EXPECT_EQ(Kinds(second.Update(At(5, {MakePercept("lemon", 0.5f, kMugAt + Eigen::Vector3f(0.6f, 0, 0)),
                                       MakePercept("lemon", 0.05f, kMugAt + Eigen::Vector3f(-0.6f, 0, 0))}))),
            (std::vector<std::string>{"reacquire:lemon-1", "acquire:lemon-2"}));
}

TEST(AnchorerTest, BadOptionsThrow) {
  AnchorerOptions bad;
  bad.th_pos = 1.5;
  EXPECT_THROW(Anchorer{bad}, ProgrammerError);
}

}  // namespace

// Issue 7 (feedback, paper §4.4): a spoon's track breaks and a "nematode" is
// acquired where it went; merged, the spoon's anchor takes the nematode's
// samples, evidence and tracker, and the nematode goes with one merge event.
TEST(AnchorerFeedbackTest, MergeJoinsTheFragmentIntoTheOlderAnchor) {
  Anchorer anchorer(AnchorerOptions{});
  for (int i = 0; i < 10; ++i) anchorer.Update(At(0.1 * i, {MakePercept("wooden_spoon", 0.8f, kMugAt, 1)}));
  const Eigen::Vector3f moved = kMugAt + Eigen::Vector3f(0.2f, 0, 0);
  for (int i = 0; i < 5; ++i) anchorer.Update(At(1.5 + 0.1 * i, {MakePercept("nematode", 0.6f, moved, 2)}));
  ASSERT_NE(anchorer.snapshot()->Find(AnchorId("nematode-1")), nullptr);

  const Result<AnchorDelta> merged =
      anchorer.Merge(AnchorId("nematode-1"), AnchorId("wooden-spoon-1"), TimeFromSeconds(1002), {{"action", "stir"}});
  ASSERT_TRUE(merged.ok()) << merged.status();
  ASSERT_EQ(Kinds(*merged), std::vector<std::string>{"merge:nematode-1"});
  EXPECT_EQ(merged->events[0].details.at("into"), "wooden-spoon-1");
  EXPECT_EQ(merged->events[0].details.at("action"), "stir");
  EXPECT_EQ(merged->samples.size(), 5u);  // the fragment's samples, now the spoon's
  for (const AnchorDelta::NewSample& s : merged->samples) EXPECT_EQ(s.anchor_id.value(), "wooden-spoon-1");

  const std::shared_ptr<const AnchorSet> set = anchorer.snapshot();
  EXPECT_EQ(set->Find(AnchorId("nematode-1")), nullptr);
  const Anchor* spoon = set->Find(AnchorId("wooden-spoon-1"));
  ASSERT_NE(spoon, nullptr);
  EXPECT_EQ(spoon->observations, 15u);
  EXPECT_EQ(spoon->volatile_attributes.at(kPositionAttribute).size(), 15u);
  EXPECT_TRUE(spoon->last_position().isApprox(moved));
  EXPECT_EQ(spoon->category, "wooden_spoon");  // 10 x 0.8 outweighs 5 x 0.6
  EXPECT_NEAR(spoon->category_distribution.at("nematode"), 5 * 0.6 / 15, 1e-6);
  // The nematode's tracker now measures the spoon.
  EXPECT_EQ(Kinds(anchorer.Update(At(2.0, {MakePercept("nematode", 0.6f, moved, 2)}))),
            std::vector<std::string>{"track:wooden-spoon-1"});
}

TEST(AnchorerFeedbackTest, MergeRefusesTwoObjectsSeenAtOnceAndUnknownAnchors) {
  Anchorer anchorer(AnchorerOptions{});
  anchorer.Update(At(0, {MakePercept("cup", 0.8f, kMugAt), MakePercept("plate", 0.8f, kMugAt + Eigen::Vector3f(0.5f, 0, 0))}));
  const Result<AnchorDelta> both = anchorer.Merge(AnchorId("plate-1"), AnchorId("cup-1"), TimeFromSeconds(1000));
  EXPECT_EQ(both.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(both.status().message(), "anchors plate-1 and cup-1 were seen at the same time: they are two objects");
  EXPECT_EQ(anchorer.Merge(AnchorId("fork-1"), AnchorId("cup-1"), TimeFromSeconds(1000)).status().code(),
            StatusCode::kNotFound);
  EXPECT_EQ(anchorer.Merge(AnchorId("cup-1"), AnchorId("cup-1"), TimeFromSeconds(1000)).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_NE(anchorer.snapshot()->Find(AnchorId("plate-1")), nullptr);  // nothing lost
}

// A relabel is feedback's decision (paper §4.4): the classifier goes on
// reading the object as it read the percepts that feedback overruled, and
// must not undo the decision a few frames later. Its evidence still
// accumulates; another relabel changes the category.
TEST(AnchorerFeedbackTest, RelabelHoldsAgainstLaterPercepts) {
  Anchorer anchorer(AnchorerOptions{});
  Percept p = MakePercept("", 0, kMugAt, 1);
  p.categories = {{"fork", 0.5}, {"wooden_spoon", 0.4}};
  anchorer.Update(At(0, {p}));
  EXPECT_FALSE(anchorer.snapshot()->Find(AnchorId("fork-1"))->category_decided);
  const Result<AnchorDelta> relabelled = anchorer.Relabel(AnchorId("fork-1"), "wooden_spoon", TimeFromSeconds(1000.1));
  ASSERT_TRUE(relabelled.ok()) << relabelled.status();
  ASSERT_EQ(Kinds(*relabelled), std::vector<std::string>{"relabel:fork-1"});
  EXPECT_EQ(relabelled->events[0].details.at("from"), "fork");
  EXPECT_EQ(relabelled->events[0].details.at("to"), "wooden_spoon");
  EXPECT_EQ(anchorer.snapshot()->Find(AnchorId("fork-1"))->category, "wooden_spoon");
  // Twenty more percepts read as a fork: the category holds, the evidence moves.
  Percept fork = MakePercept("fork", 0.9f, kMugAt, 1);
  for (int i = 1; i <= 20; ++i) anchorer.Update(At(0.1 * i, {fork}));
  const Anchor* a = anchorer.snapshot()->Find(AnchorId("fork-1"));
  EXPECT_EQ(a->category, "wooden_spoon");
  EXPECT_TRUE(a->category_decided);
  EXPECT_GT(a->category_distribution.at("fork"), a->category_distribution.at("wooden_spoon"));
  EXPECT_DOUBLE_EQ(a->confidence, a->category_distribution.at("wooden_spoon"));
  EXPECT_EQ(anchorer.Relabel(AnchorId("fork-1"), "wooden_spoon", TimeFromSeconds(1000.2)).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(anchorer.Relabel(AnchorId("fork-1"), "", TimeFromSeconds(1000.2)).status().code(),
            StatusCode::kInvalidArgument);
  ASSERT_TRUE(anchorer.Relabel(AnchorId("fork-1"), "fork", TimeFromSeconds(1000.3)).ok());
  EXPECT_EQ(anchorer.snapshot()->Find(AnchorId("fork-1"))->category, "fork");
}

// A merge that feedback chose the category for decides it, when the merged
// evidence already names it; without one, the evidence decides as before.
TEST(AnchorerFeedbackTest, MergeWithTheChosenCategoryDecidesIt) {
  for (const std::string& chosen : {std::string("cheese"), std::string()}) {
    Anchorer anchorer(AnchorerOptions{});
    for (int i = 0; i < 10; ++i) anchorer.Update(At(0.1 * i, {MakePercept("cheese", 0.9f, kMugAt, 1)}));
    const Eigen::Vector3f moved = kMugAt + Eigen::Vector3f(0.2f, 0, 0);
    for (int i = 0; i < 5; ++i) anchorer.Update(At(1.5 + 0.1 * i, {MakePercept("wooden_spoon", 0.9f, moved, 2)}));
    const Result<AnchorDelta> merged =
        anchorer.Merge(AnchorId("wooden-spoon-1"), AnchorId("cheese-1"), TimeFromSeconds(1002), {}, chosen);
    ASSERT_TRUE(merged.ok()) << merged.status();
    // The fragment's tracker goes on reading wooden spoon.
    for (int i = 0; i < 20; ++i) anchorer.Update(At(2.1 + 0.1 * i, {MakePercept("wooden_spoon", 0.9f, moved, 2)}));
    const Anchor* cheese = anchorer.snapshot()->Find(AnchorId("cheese-1"));
    ASSERT_NE(cheese, nullptr);
    EXPECT_EQ(cheese->category_decided, !chosen.empty()) << chosen;
    EXPECT_EQ(cheese->category, chosen.empty() ? "wooden_spoon" : "cheese") << chosen;
  }
}

}  // namespace anchoring::anchors
