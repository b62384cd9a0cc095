// Online recognition (learning/recognizer.h): a pair starts when an anchor
// moves near another, is fed to the model exactly as its training data were
// preprocessed, is announced, and ends when both anchors are still.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "anchoring/learning/recognizer.h"

namespace anchoring::learning {
namespace {

constexpr double kFps = 30.0;

// A small LSTM fitted for one epoch on random pos+vel sequences: enough to
// give distinct, input-dependent probabilities.
std::shared_ptr<const LoadedModel> SmallModel(Signals signals) {
  std::mt19937 rng(3);
  std::normal_distribution<float> noise;
  std::vector<Sequence> data;
  const int width = SignalsWidth(signals);
  for (int i = 0; i < 6; ++i) {
    Sequence s;
    s.label = i % 3;
    s.x = Eigen::MatrixXf::NullaryExpr(20, width, [&] { return noise(rng) + 0.5f * s.label; });
    data.push_back(std::move(s));
  }
  auto loaded = std::make_shared<LoadedModel>();
  loaded->model = std::move(MakeModel("lstm")).value();
  FitOptions fit;
  fit.max_epochs = 1;
  EXPECT_TRUE(loaded->model->Fit(data, data, 3, fit).ok());
  loaded->classes = {"pour", "stir", "slice"};
  loaded->preprocessing.signals = signals;
  loaded->preprocessing.mean = Eigen::VectorXf::Constant(width, 0.01f);
  loaded->preprocessing.stddev = Eigen::VectorXf::Constant(width, 0.05f);
  return loaded;
}

// The spoon circles in the bowl from t = 1 s to t = 4 s; before and after
// it lies still. The bowl stays put; the plate is far away.
Eigen::Vector3f Spoon(double t) {
  const double u = std::clamp(t - 1.0, 0.0, 3.0);
  return {static_cast<float>(0.3 + 0.05 * std::sin(4 * u)), static_cast<float>(0.1 + 0.05 * (1 - std::cos(4 * u))),
          static_cast<float>(0.05 + 0.02 * u)};
}
const Eigen::Vector3f kBowl(0.32f, 0.12f, 0.04f);
const Eigen::Vector3f kPlate(1.2f, -0.5f, 0.01f);

std::vector<ObjectPosition> Scene(double t) {
  return {{"spoon-1", "wooden-spoon", Spoon(t)}, {"bowl-1", "bowl", kBowl}, {"plate-1", "plate", kPlate}};
}

class RecognizerTest : public ::testing::TestWithParam<Signals> {};

TEST_P(RecognizerTest, OnlinePredictionsEqualTheBatchPreprocessingAndModel) {
  const auto model = SmallModel(GetParam());
  ActionRecognizer recognizer(model);
  std::vector<double> stamps;
  std::optional<PairRecognition> pair;
  for (int k = 0; k <= static_cast<int>(3.0 * kFps); ++k) {  // up to t = 3 s, while it moves
    const double t = k / kFps;
    stamps.push_back(t);
    recognizer.Update(t, Scene(t));
  }
  const std::vector<PairRecognition> live = recognizer.live();
  ASSERT_EQ(live.size(), 1u) << "the spoon pairs with the bowl only; the plate is far";
  pair = live[0];
  EXPECT_EQ(pair->a, "spoon-1");
  EXPECT_EQ(pair->b, "bowl-1");
  EXPECT_GE(pair->start, 0.0);
  EXPECT_LE(pair->start, 1.1) << "the pair starts within the window before the motion was noticed";
  // The same trajectory, preprocessed in one go from the pair's start.
  Trajectory tr;
  for (double t : stamps) {
    if (t < pair->start - 1e-12) continue;
    tr.t.push_back(t);
    tr.a.push_back(Spoon(t));
    tr.b.push_back(kBowl);
  }
  Result<Eigen::MatrixXf> x = Features(tr, model->preprocessing);
  ASSERT_TRUE(x.ok()) << x.status();
  const Eigen::MatrixXf expected = model->model->Predict(Normalise(*x, model->preprocessing));
  ASSERT_EQ(pair->samples, expected.rows());
  for (Eigen::Index c = 0; c < expected.cols(); ++c) {
    EXPECT_NEAR(pair->current(c), expected(expected.rows() - 1, c), 1e-4) << c;
    EXPECT_NEAR(pair->mean(c), expected.col(c).mean(), 1e-4) << c;
  }
}

INSTANTIATE_TEST_SUITE_P(Signals, RecognizerTest,
                         ::testing::Values(Signals::kPos, Signals::kPosVel, Signals::kPosVelAcc));

TEST(RecognizerEventsTest, APairIsAnnouncedThenEndsWhenBothAreStill) {
  ActionRecognizer recognizer(SmallModel(Signals::kPosVel));
  std::vector<RecognizerEvent> events;
  for (int k = 0; k <= static_cast<int>(8.0 * kFps); ++k) {
    const double t = k / kFps;
    for (RecognizerEvent& e : recognizer.Update(t, Scene(t))) {
      if (e.kind == RecognizerEvent::Kind::kStart) {
        EXPECT_GE(e.pair.samples, 5) << "announced after half a second";
      }
      if (e.kind == RecognizerEvent::Kind::kEnd) {
        ASSERT_TRUE(e.pair.end.has_value());
        EXPECT_GT(*e.pair.end, 4.0 + 2.0 - 0.1) << "2 s after the spoon stopped";
        EXPECT_LT(*e.pair.end, 4.0 + 3.0 + 0.1);
        // Samples from 1 s after the spoon's last move on are not averaged.
        EXPECT_LT(e.pair.averaged, e.pair.samples - 15) << "the still tail is left out of the mean";
        EXPECT_GT(e.pair.averaged, 30) << "the 3 s of stirring are in it";
      }
      events.push_back(std::move(e));
    }
  }
  ASSERT_GE(events.size(), 2u);
  EXPECT_EQ(events.front().kind, RecognizerEvent::Kind::kStart);
  EXPECT_EQ(events.back().kind, RecognizerEvent::Kind::kEnd);
  EXPECT_GE(events.back().pair.label(), 0);
  EXPECT_TRUE(recognizer.live().empty());
  ASSERT_EQ(recognizer.finished().size(), 1u);
  EXPECT_EQ(recognizer.finished().front().action_id, events.front().pair.action_id);
  EXPECT_NEAR(recognizer.finished().front().mean.sum(), 1.0f, 1e-4);
}

// A new model mid-action (a training job's): the old recogniser's live pair
// ends then, with an end event, stays in the finished list, and the new
// recogniser numbers its pairs after it (found in review: ids restarted at 1
// and the pair never ended in the history).
TEST(RecognizerEventsTest, ANewRecogniserEndsTheOldLivePairsAndContinuesTheIds) {
  auto old = std::make_unique<ActionRecognizer>(SmallModel(Signals::kPosVel));
  double t = 0;
  std::uint64_t live_id = 0;
  for (int k = 0; k <= static_cast<int>(2.0 * kFps) && live_id == 0; ++k) {
    t = k / kFps;
    for (const RecognizerEvent& e : old->Update(t, Scene(t)))
      if (e.kind == RecognizerEvent::Kind::kStart) live_id = e.pair.action_id;
  }
  ASSERT_NE(live_id, 0u) << "no pair announced within 2 s";
  ActionRecognizer next(SmallModel(Signals::kPosVel));
  const std::vector<RecognizerEvent> ended = next.ContinueFrom(*old, t);
  ASSERT_EQ(ended.size(), 1u);
  EXPECT_EQ(ended[0].kind, RecognizerEvent::Kind::kEnd);
  EXPECT_EQ(ended[0].pair.action_id, live_id);
  EXPECT_EQ(ended[0].pair.end, t);
  EXPECT_TRUE(old->live().empty());
  ASSERT_EQ(next.finished().size(), 1u);
  EXPECT_EQ(next.finished().front().action_id, live_id);
  old.reset();  // the new one owns nothing of the old
  std::uint64_t new_id = 0;
  for (int k = static_cast<int>(t * kFps) + 1; k <= static_cast<int>(8.0 * kFps) && new_id == 0; ++k) {
    const double tk = k / kFps;
    for (const RecognizerEvent& e : next.Update(tk, Scene(tk)))
      if (e.kind == RecognizerEvent::Kind::kStart) new_id = e.pair.action_id;
  }
  ASSERT_NE(new_id, 0u) << "the spoon still stirs: a new pair starts";
  EXPECT_GT(new_id, live_id);
}

TEST(RecognizerEventsTest, TheHandAndStillObjectsStartNothing) {
  ActionRecognizer recognizer(SmallModel(Signals::kPosVel));
  for (int k = 0; k <= static_cast<int>(5.0 * kFps); ++k) {
    const double t = k / kFps;
    // The hand sweeps over the bowl; the bowl and the plate lie still.
    const Eigen::Vector3f hand(0.1f + 0.1f * static_cast<float>(t), 0.1f, 0.15f);
    EXPECT_TRUE(recognizer.Update(t, {{"hand-1", "hand", hand}, {"bowl-1", "bowl", kBowl}, {"plate-1", "plate", kPlate}})
                    .empty());
  }
  EXPECT_TRUE(recognizer.live().empty());
}

TEST(RecognizerEventsTest, AnAnchorThatDisappearsEndsItsPair) {
  ActionRecognizer recognizer(SmallModel(Signals::kPosVel));
  bool ended = false;
  for (int k = 0; k <= static_cast<int>(7.0 * kFps); ++k) {
    const double t = k / kFps;
    std::vector<ObjectPosition> scene = Scene(std::min(t, 2.5));  // it keeps moving until it vanishes at 2.5 s
    if (t > 2.5) scene.erase(scene.begin());
    for (const RecognizerEvent& e : recognizer.Update(t, scene)) {
      if (e.kind != RecognizerEvent::Kind::kEnd) continue;
      ended = true;
      EXPECT_NEAR(*e.pair.end, 2.5 + 2.0, 0.1);
    }
  }
  EXPECT_TRUE(ended);
}

// A new scene (the simulator's next scenario; Frame::new_scene) ends the
// live pairs, with an end event, as a new model does. Found in the daemon's
// playlist (2026-12-24): a stir's pair lived on through the next scenario
// and took its pour's readings.
TEST(RecognizerEventsTest, ANewSceneEndsTheLivePairs) {
  ActionRecognizer recognizer(SmallModel(Signals::kPosVel));
  double t = 0;
  std::uint64_t live_id = 0;
  for (int k = 0; k <= static_cast<int>(2.0 * kFps); ++k) {
    t = k / kFps;
    for (const RecognizerEvent& e : recognizer.Update(t, Scene(t)))
      if (e.kind == RecognizerEvent::Kind::kStart) live_id = e.pair.action_id;
  }
  ASSERT_NE(live_id, 0u) << "no pair announced within 2 s";
  const std::vector<RecognizerEvent> ended = recognizer.Restart(t);
  ASSERT_EQ(ended.size(), 1u);
  EXPECT_EQ(ended[0].kind, RecognizerEvent::Kind::kEnd);
  EXPECT_EQ(ended[0].pair.action_id, live_id);
  EXPECT_EQ(ended[0].pair.end, t);
  EXPECT_TRUE(recognizer.live().empty());
  ASSERT_EQ(recognizer.finished().size(), 1u);
}

// After a new scene, an anchor found elsewhere has not moved there: the
// spoon and the bowl of the next scenario lie 20 cm from where the last
// one's were, and stay still. Without the restart, that jump is a motion
// and starts a pair (in the daemon's playlist such jumps started pairs that
// the service named as being stirred).
TEST(RecognizerEventsTest, AfterANewSceneAnAnchorFoundElsewhereHasNotMoved) {
  const Eigen::Vector3f shift(0.2f, 0.05f, 0.0f);
  std::vector<ObjectPosition> next_scene = Scene(0);
  for (ObjectPosition& o : next_scene) o.position += shift;
  for (const bool restart : {true, false}) {
    ActionRecognizer recognizer(SmallModel(Signals::kPosVel));
    const int cut = static_cast<int>(9.0 * kFps);  // the stir's pair ended by 7 s
    for (int k = 0; k < cut; ++k) recognizer.Update(k / kFps, Scene(k / kFps));
    ASSERT_TRUE(recognizer.live().empty());
    ASSERT_EQ(recognizer.finished().size(), 1u);
    if (restart) {
      EXPECT_TRUE(recognizer.Restart(cut / kFps).empty()) << "nothing was live";
    }
    int started = 0;
    for (int k = cut; k <= cut + static_cast<int>(4.0 * kFps); ++k)
      for (const RecognizerEvent& e : recognizer.Update(k / kFps, next_scene))
        started += e.kind == RecognizerEvent::Kind::kStart;
    if (restart) {
      EXPECT_EQ(started, 0) << "the jump into the new scene started a pair";
      EXPECT_EQ(recognizer.finished().size(), 1u) << "the finished pairs are kept";
    } else {
      EXPECT_GT(started, 0) << "without the restart the jump is a motion (the test would show nothing)";
    }
  }
}

TEST(MovingSamplesTest, TheBatchRuleFlagsTheStirAndNotTheStillnessAroundIt) {
  std::vector<double> t;
  std::vector<Eigen::Vector3f> p;
  for (int k = 0; k <= static_cast<int>(8.0 * kFps); ++k) {
    t.push_back(k / kFps);
    p.push_back(Spoon(t.back()));
  }
  const std::vector<bool> moving = MovingSamples(t, p);
  ASSERT_EQ(moving.size(), t.size());
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (t[k] < 1.0) {
      EXPECT_FALSE(moving[k]) << t[k];
    }
    if (t[k] > 1.5 && t[k] < 4.0) {
      EXPECT_TRUE(moving[k]) << t[k];
    }
    if (t[k] > 5.05) {
      EXPECT_FALSE(moving[k]) << t[k] << ": a second after the last move, still";
    }
  }
}

}  // namespace
}  // namespace anchoring::learning
