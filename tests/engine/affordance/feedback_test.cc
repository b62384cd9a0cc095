// Feedback from recognised actions into anchoring (affordance/feedback.h,
// issue 7, paper §4.4): the paper's case, a wooden spoon whose track is lost
// and a "nematode" acquired in its place while the person stirs; and the
// cases where no repair is due.
#include "anchoring/affordance/feedback.h"

#include <gtest/gtest.h>

#include <cmath>

namespace anchoring::affordance {
namespace {

// A two-class probability vector (stir, other), built as the VectorXf it is
// (a Vector2f temporary copied into one draws a false -Warray-bounds from
// GCC 12 in Eigen's vectorised copy).
Eigen::VectorXf StirOther(float stir, float other) {
  Eigen::VectorXf v(2);
  v << stir, other;
  return v;
}

using learning::OnlineState;

// A stand-in for a fitted action model: "stir" grows more probable with every
// sample it sees, so a longer trajectory (a merged one) reads as stirring;
// a short one stays "put".
class CountingModel final : public learning::ActionModel {
 public:
  struct State final : OnlineState {
    int n = 0;
  };
  std::string kind() const override { return "counting"; }
  Status Fit(const std::vector<learning::Sequence>&, const std::vector<learning::Sequence>&, int,
             const learning::FitOptions&) override {
    return OkStatus();
  }
  Eigen::MatrixXf Predict(const Eigen::MatrixXf& x) const override {
    Eigen::MatrixXf out(x.rows(), 2);
    for (int i = 0; i < x.rows(); ++i) out.row(i) = Probabilities(i + 1).transpose();
    return out;
  }
  std::unique_ptr<OnlineState> Start() const override { return std::make_unique<State>(); }
  Eigen::VectorXf Step(OnlineState& state, const Eigen::VectorXf&) const override {
    return Probabilities(++static_cast<State&>(state).n);
  }
  int classes() const override { return 2; }
  int input_width() const override { return learning::SignalsWidth(learning::Signals::kPosVel); }
  std::string Serialize() const override { return "{}"; }
  Status Deserialize(const std::string&) override { return OkStatus(); }

 private:
  static Eigen::VectorXf Probabilities(int n) {
    const float stir = std::min(0.95f, 0.02f * static_cast<float>(n));
    return StirOther(stir, 1.0f - stir);
  }
};

// `participants`: the experience the model file carries (none by default).
std::shared_ptr<const learning::LoadedModel> Model(learning::Participants participants = {}) {
  auto m = std::make_shared<learning::LoadedModel>();
  m->participants = std::move(participants);
  m->model = std::make_unique<CountingModel>();
  m->classes = {"stir", "put"};
  m->preprocessing.signals = learning::Signals::kPosVel;
  const int width = learning::SignalsWidth(learning::Signals::kPosVel);
  m->preprocessing.mean = Eigen::VectorXf::Zero(width);
  m->preprocessing.stddev = Eigen::VectorXf::Ones(width);
  return m;
}

// Spoons stirred soup bowls, cups were put on plates.
std::shared_ptr<const learning::LoadedModel> Experienced() {
  return Model({{"stir", {{{"soup_bowl", "wooden_spoon"}, 1.0}}}, {"put", {{{"cup", "plate"}, 1.0}}}});
}

CommonSense Knowledge() {
  CommonSense k;
  k.affords = [](const std::string& category, const std::string& action) {
    return category == "wooden_spoon" && action == "stir" ? 0.996 : 0.0;
  };
  k.related = [](const std::string& a, const std::string& b) {
    return (a == "wooden_spoon" && b == "soup_bowl") || (a == "soup_bowl" && b == "wooden_spoon") ? 0.46 : 0.0;
  };
  return k;
}

const Eigen::Vector3f kBowl(0.0f, 0.0f, 1.0f);

// The spoon circles in the bowl, 30 Hz, over [from, to] seconds.
anchors::Anchor Moving(const std::string& id, const std::string& category, double from, double to,
                       Eigen::Vector3f offset = Eigen::Vector3f::Zero()) {
  anchors::Anchor a;
  a.anchor_id = AnchorId(id);
  a.category = category;
  a.confidence = 0.7;
  a.category_distribution = {{category, 0.7}};
  a.created = TimeFromSeconds(from);
  a.last_seen = TimeFromSeconds(to);
  auto& series = a.volatile_attributes[anchors::kPositionAttribute];
  for (double t = from; t <= to + 1e-9; t += 1.0 / 30) {
    const Eigen::Vector3f p = kBowl + offset + Eigen::Vector3f(0.06f * std::sin(3 * t), 0.06f * std::cos(3 * t), 0);
    series.push_back({TimeFromSeconds(t), {p.x(), p.y(), p.z()}});
  }
  a.observations = series.size();
  return a;
}

anchors::Anchor Still(const std::string& id, const std::string& category, double from, double to) {
  anchors::Anchor a = Moving(id, category, from, to);
  for (anchors::Sample& s : a.volatile_attributes[anchors::kPositionAttribute]) s.values = {kBowl.x(), kBowl.y(), kBowl.z()};
  return a;
}

// The nematode as the paper's CNN saw it: mostly a nematode, partly a spoon.
anchors::Anchor Nematode(double from, double to, Eigen::Vector3f offset = Eigen::Vector3f::Zero()) {
  anchors::Anchor a = Moving("nematode-1", "nematode", from, to, offset);
  a.category_distribution = {{"nematode", 0.5}, {"wooden_spoon", 0.2}};
  return a;
}

anchors::AnchorSet Set(std::vector<anchors::Anchor> anchors) {
  anchors::AnchorSet set;
  set.anchors = std::move(anchors);
  std::sort(set.anchors.begin(), set.anchors.end(),
            [](const anchors::Anchor& a, const anchors::Anchor& b) { return a.anchor_id < b.anchor_id; });
  return set;
}

// The recogniser's reading of the fragment alone: a short pair, "put".
learning::PairRecognition FragmentPair() {
  learning::PairRecognition p;
  p.a = "nematode-1";
  p.b = "soup-bowl-1";
  p.samples = p.averaged = 12;
  p.mean = StirOther(0.24f, 0.76f);
  p.current = p.mean;
  return p;
}

Eigen::Vector3f Identity(const Eigen::Vector3f& p) { return p; }

TEST(FeedbackTest, TheNematodeIsMergedIntoTheLostWoodenSpoon) {
  AnchorFeedback feedback(Model(), Knowledge());
  const anchors::AnchorSet set = Set({Moving("wooden-spoon-1", "wooden_spoon", 0, 4), Nematode(4.5, 6),
                                      Still("soup-bowl-1", "soup_bowl", 0, 6)});
  const std::vector<FeedbackDecision> d = feedback.Update(set, {FragmentPair()}, TimeFromSeconds(6), Identity);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].kind, FeedbackDecision::Kind::kMerge);
  EXPECT_EQ(d[0].anchor.value(), "nematode-1");
  EXPECT_EQ(d[0].into.value(), "wooden-spoon-1");
  EXPECT_EQ(d[0].category, "wooden_spoon");  // it affords stirring and relates to the bowl; a nematode does neither
  EXPECT_EQ(d[0].action, "stir");
  EXPECT_EQ(d[0].partner, "soup-bowl-1");
  EXPECT_GT(d[0].score, d[0].alternative);
  // Decided once.
  EXPECT_TRUE(feedback.Update(set, {FragmentPair()}, TimeFromSeconds(7.5), Identity).empty());
}

TEST(FeedbackTest, NoMergeWhenTheOlderAnchorIsSeenAgainOrFarAway) {
  {
    AnchorFeedback feedback(Model(), Knowledge());
    // The spoon was seen after the nematode appeared: two objects.
    const anchors::AnchorSet set = Set({Moving("wooden-spoon-1", "wooden_spoon", 0, 5), Nematode(4.5, 6),
                                        Still("soup-bowl-1", "soup_bowl", 0, 6)});
    EXPECT_TRUE(feedback.Update(set, {FragmentPair()}, TimeFromSeconds(6), Identity).empty());
  }
  {
    AnchorFeedback feedback(Model(), Knowledge());
    // The nematode appeared a metre from where the spoon vanished.
    const anchors::AnchorSet set =
        Set({Moving("wooden-spoon-1", "wooden_spoon", 0, 4), Nematode(4.5, 6, Eigen::Vector3f(1, 0, 0)),
             Still("soup-bowl-1", "soup_bowl", 0, 6)});
    EXPECT_TRUE(feedback.Update(set, {FragmentPair()}, TimeFromSeconds(6), Identity).empty());
  }
  {
    AnchorFeedback feedback(Model(), Knowledge());
    // The classifier rules out that the newcomer is a spoon.
    anchors::Anchor sure = Nematode(4.5, 6);
    sure.category_distribution = {{"nematode", 0.9}, {"wooden_spoon", 0.05}};
    const anchors::AnchorSet set =
        Set({Moving("wooden-spoon-1", "wooden_spoon", 0, 4), sure, Still("soup-bowl-1", "soup_bowl", 0, 6)});
    EXPECT_TRUE(feedback.Update(set, {FragmentPair()}, TimeFromSeconds(6), Identity).empty());
  }
  {
    AnchorFeedback feedback(Model(), Knowledge());
    // The spoon vanished 8 s before: too long ago.
    const anchors::AnchorSet set = Set({Moving("wooden-spoon-1", "wooden_spoon", 0, 1), Nematode(9, 10.5),
                                        Still("soup-bowl-1", "soup_bowl", 0, 10.5)});
    EXPECT_TRUE(feedback.Update(set, {FragmentPair()}, TimeFromSeconds(10.5), Identity).empty());
  }
}

TEST(FeedbackTest, AnUnannouncedOrUnlikelyActionDecidesNothing) {
  AnchorFeedback feedback(Model(), Knowledge());
  const anchors::AnchorSet set = Set({Moving("wooden-spoon-1", "wooden_spoon", 0, 4), Nematode(4.5, 6),
                                      Still("soup-bowl-1", "soup_bowl", 0, 6)});
  learning::PairRecognition early = FragmentPair();
  early.samples = early.averaged = 2;  // before min_samples
  EXPECT_TRUE(feedback.Update(set, {early}, TimeFromSeconds(6), Identity).empty());
  learning::PairRecognition unsure = FragmentPair();
  unsure.mean = StirOther(0.45f, 0.45f);  // below min_action_probability
  EXPECT_TRUE(feedback.Update(set, {unsure}, TimeFromSeconds(6), Identity).empty());
}

TEST(FeedbackTest, AnAnchorThatDoesNotAffordTheActionTakesItsSecondCategoryThatDoes) {
  AnchorFeedback feedback(Model(), Knowledge());
  anchors::Anchor fork = Moving("fork-1", "fork", 0, 3);
  fork.category_distribution = {{"fork", 0.5}, {"wooden_spoon", 0.3}, {"knife", 0.05}};
  const anchors::AnchorSet set = Set({fork, Still("soup-bowl-1", "soup_bowl", 0, 3)});
  learning::PairRecognition stir = FragmentPair();
  stir.a = "fork-1";
  stir.mean = StirOther(0.8f, 0.2f);
  const std::vector<FeedbackDecision> d = feedback.Update(set, {stir}, TimeFromSeconds(3), Identity);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].kind, FeedbackDecision::Kind::kRelabel);
  EXPECT_EQ(d[0].anchor.value(), "fork-1");
  EXPECT_EQ(d[0].category, "wooden_spoon");
  // Stirring with a beer bottle: the spoon is no closer kin to it than the
  // fork; a misread action relabels nothing.
  AnchorFeedback misread(Model(), Knowledge());
  const anchors::AnchorSet with_bottle = Set({fork, Still("beer-bottle-1", "beer_bottle", 0, 3)});
  learning::PairRecognition bottle = stir;
  bottle.b = "beer-bottle-1";
  EXPECT_TRUE(misread.Update(with_bottle, {bottle}, TimeFromSeconds(3), Identity).empty());
  // Without commonsense there is no second opinion to take.
  AnchorFeedback blind(Model(), CommonSense{});
  EXPECT_TRUE(blind.Update(set, {stir}, TimeFromSeconds(3), Identity).empty());
}

// The paper's nematode, read with confidence (a cheese fragment read as a
// wooden spoon at 0.95 is the simulator's case): the classifier rules out
// that it is the lost spoon, but in training nematodes never did the
// recognised action with a soup bowl and spoons stirred one, and the joined
// trajectory reads as stirring: experience overrules the classifier.
// Experience alone, without commonsense.
TEST(FeedbackTest, TheRecognisedActionOverrulesAConfidentMisreading) {
  const auto experienced = Experienced();
  anchors::Anchor sure = Nematode(4.5, 6);
  sure.category_distribution = {{"nematode", 0.9}, {"wooden_spoon", 0.05}};
  const anchors::AnchorSet set =
      Set({Moving("wooden-spoon-1", "wooden_spoon", 0, 4), sure, Still("soup-bowl-1", "soup_bowl", 0, 6)});
  learning::PairRecognition stir = FragmentPair();
  stir.mean = StirOther(0.8f, 0.2f);
  AnchorFeedback feedback(experienced, CommonSense{});
  const std::vector<FeedbackDecision> d = feedback.Update(set, {stir}, TimeFromSeconds(6), Identity);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].kind, FeedbackDecision::Kind::kMerge);
  EXPECT_EQ(d[0].anchor.value(), "nematode-1");
  EXPECT_EQ(d[0].into.value(), "wooden-spoon-1");
  EXPECT_EQ(d[0].category, "wooden_spoon");
  // Even announced as putting (the fragment alone is short): the joined one stirs.
  AnchorFeedback putting(experienced, CommonSense{});
  const std::vector<FeedbackDecision> put = putting.Update(set, {FragmentPair()}, TimeFromSeconds(6), Identity);
  ASSERT_EQ(put.size(), 1u);
  EXPECT_EQ(put[0].into.value(), "wooden-spoon-1");
  EXPECT_EQ(put[0].action, "stir");
  // A lost cup never did anything with a soup bowl: the classifier's word stands.
  AnchorFeedback cup(experienced, CommonSense{});
  const anchors::AnchorSet lost_cup =
      Set({Moving("cup-1", "cup", 0, 4), sure, Still("soup-bowl-1", "soup_bowl", 0, 6)});
  EXPECT_TRUE(cup.Update(lost_cup, {stir}, TimeFromSeconds(6), Identity).empty());
  // A model without experience (and no commonsense) cannot overrule it.
  AnchorFeedback inexperienced(Model(), CommonSense{});
  EXPECT_TRUE(inexperienced.Update(set, {stir}, TimeFromSeconds(6), Identity).empty());
}

// A second soup bowl that appears where the spoon vanished, beside the
// first: two anchors of one category are more likely one bowl anchored
// twice than a pair acting together, and experience of spoons stirring
// bowls does not make it the spoon.
TEST(FeedbackTest, ExperienceDoesNotOverruleForTwoAnchorsOfOneCategory) {
  anchors::Anchor bowl = Moving("soup-bowl-2", "soup_bowl", 4.5, 6);
  bowl.category_distribution = {{"soup_bowl", 0.95}};
  const anchors::AnchorSet set =
      Set({Moving("wooden-spoon-1", "wooden_spoon", 0, 4), bowl, Still("soup-bowl-1", "soup_bowl", 0, 6)});
  learning::PairRecognition pair = FragmentPair();
  pair.a = "soup-bowl-2";
  pair.mean = StirOther(0.8f, 0.2f);
  AnchorFeedback feedback(Experienced(), CommonSense{});
  EXPECT_TRUE(feedback.Update(set, {pair}, TimeFromSeconds(6), Identity).empty());
}

// The fragment is weighed with each partner: a pair with a cup that gives no
// grounds (first in the list) does not hold back the pair with the bowl.
TEST(FeedbackTest, AFragmentIsWeighedWithEachPartner) {
  anchors::Anchor sure = Nematode(4.5, 6);
  sure.category_distribution = {{"nematode", 0.9}, {"wooden_spoon", 0.05}};
  const anchors::AnchorSet set = Set({Moving("wooden-spoon-1", "wooden_spoon", 0, 4), sure,
                                      Still("cup-1", "cup", 0, 6), Still("soup-bowl-1", "soup_bowl", 0, 6)});
  learning::PairRecognition with_cup = FragmentPair();
  with_cup.b = "cup-1";
  with_cup.mean = StirOther(0.8f, 0.2f);
  learning::PairRecognition with_bowl = with_cup;
  with_bowl.b = "soup-bowl-1";
  AnchorFeedback feedback(Experienced(), CommonSense{});
  const std::vector<FeedbackDecision> d = feedback.Update(set, {with_cup, with_bowl}, TimeFromSeconds(6), Identity);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].into.value(), "wooden-spoon-1");
  EXPECT_EQ(d[0].partner, "soup-bowl-1");
}

// The spoon hidden for 2.5 s before the nematode appears: longer than the
// recogniser waits before it ends a pair whose anchor is gone, so the joined
// trajectory bridges the gap, and reads as one trajectory, as it does when
// the gap is short (the counting model's stirring grows with every sample).
TEST(FeedbackTest, TheJoinedTrajectoryBridgesTheGap) {
  auto decide = [](double lost_at) {
    AnchorFeedback feedback(Model(), Knowledge());
    const anchors::AnchorSet set = Set({Moving("wooden-spoon-1", "wooden_spoon", 0, lost_at), Nematode(4.5, 6),
                                        Still("soup-bowl-1", "soup_bowl", 0, 6)});
    return feedback.Update(set, {FragmentPair()}, TimeFromSeconds(6), Identity);
  };
  const std::vector<FeedbackDecision> short_gap = decide(4.0), long_gap = decide(2.0);
  ASSERT_EQ(short_gap.size(), 1u);
  ASSERT_EQ(long_gap.size(), 1u);
  EXPECT_EQ(long_gap[0].into.value(), "wooden-spoon-1");
  EXPECT_NEAR(long_gap[0].score, short_gap[0].score, 0.1);
}

}  // namespace
}  // namespace anchoring::affordance
