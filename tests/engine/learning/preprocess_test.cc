// Preprocessing and the evaluation protocol (paper §4.1.2-4.3).
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "anchoring/learning/experiment.h"
#include "anchoring/learning/preprocess.h"

namespace anchoring::learning {
namespace {

// Anchor a moves along x at 0.2 m/s from (1, 2, 0.5); b stays at (1, 2.5, 0.5).
// Samples at 30 Hz for 2 s.
Trajectory Line() {
  Trajectory tr;
  for (int k = 0; k <= 60; ++k) {
    const double t = 5.0 + k / 30.0;
    tr.t.push_back(t);
    tr.a.emplace_back(1.0f + 0.2f * (k / 30.0f), 2.0f, 0.5f);
    tr.b.emplace_back(1.0f, 2.5f, 0.5f);
  }
  return tr;
}

TEST(PreprocessTest, ResamplesTo10HzAndStartsAtTheOrigin) {
  Preprocessing p;
  p.signals = Signals::kPos;
  Result<Eigen::MatrixXf> x = Features(Line(), p);
  ASSERT_TRUE(x.ok()) << x.status();
  ASSERT_EQ(x->rows(), 21);  // 0, 0.1, ..., 2.0 s
  ASSERT_EQ(x->cols(), 6);
  EXPECT_NEAR((*x)(0, 0), 0.0f, 1e-6);
  EXPECT_NEAR((*x)(10, 0), 0.2f, 1e-5);  // 1 s at 0.2 m/s
  EXPECT_NEAR((*x)(20, 0), 0.4f, 1e-5);
  // b keeps its place relative to a's start.
  EXPECT_NEAR((*x)(0, 4), 0.5f, 1e-6);
  EXPECT_NEAR((*x)(20, 3), 0.0f, 1e-6);
}

TEST(PreprocessTest, VelocityIsThePerSampleDifferenceSaturatedAtPointOne) {
  Trajectory tr = Line();
  tr.a[30].x() += 1.0f;  // a 1 m glitch at t = 1 s
  Preprocessing p;
  p.signals = Signals::kVel;
  Result<Eigen::MatrixXf> v = Features(tr, p);
  ASSERT_TRUE(v.ok()) << v.status();
  EXPECT_NEAR((*v)(0, 0), 0.0f, 1e-6);
  EXPECT_NEAR((*v)(5, 0), 0.02f, 1e-5);  // 0.2 m/s over 0.1 s
  EXPECT_FLOAT_EQ((*v)(10, 0), 0.1f);    // saturated
  EXPECT_FLOAT_EQ((*v)(11, 0), -0.1f);
  p.signals = Signals::kPosVelAcc;
  Result<Eigen::MatrixXf> all = Features(tr, p);
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->cols(), 18);
}

TEST(PreprocessTest, RotationTurnsAboutTheVerticalAxisAndSwapExchangesTheAnchors) {
  Preprocessing p;
  p.signals = Signals::kPos;
  Result<Eigen::MatrixXf> turned = Features(Line(), p, 3.14159265358979 / 2);
  ASSERT_TRUE(turned.ok());
  EXPECT_NEAR((*turned)(20, 0), 0.0f, 1e-5);  // x -> y
  EXPECT_NEAR((*turned)(20, 1), 0.4f, 1e-5);
  EXPECT_NEAR((*turned)(20, 2), 0.0f, 1e-6);  // z unchanged
  Result<Eigen::MatrixXf> swapped = Features(Line(), p, 0.0, /*swap_anchors=*/true);
  ASSERT_TRUE(swapped.ok());
  EXPECT_NEAR((*swapped)(20, 0), 0.0f, 1e-6);  // the still anchor comes first, at the origin
  EXPECT_NEAR((*swapped)(20, 3), 0.4f, 1e-5);
  EXPECT_NEAR((*swapped)(20, 4), -0.5f, 1e-5);
}

TEST(PreprocessTest, RejectsMalformedTrajectoriesNamingTheProblem) {
  Trajectory tr = Line();
  tr.t[3] = tr.t[2];
  Result<Eigen::MatrixXf> x = Features(tr, Preprocessing{});
  ASSERT_FALSE(x.ok());
  EXPECT_EQ(x.status().message(), "trajectory: stamps do not increase at 3");
  tr = Line();
  tr.b.pop_back();
  EXPECT_EQ(Features(tr, Preprocessing{}).status().message(), "trajectory: 61 stamps but 61 and 60 positions");
  EXPECT_EQ(ParseSignals("position").status().message(),
            "signals: 'position' is none of pos, vel, acc, pos+vel, pos+vel+acc");
}

TEST(PreprocessTest, NormalisationUsesTheTrainingRowsOnly) {
  Eigen::MatrixXf a(2, 2), b(2, 2);
  a << 0, 10, 2, 10;
  b << 4, 10, 6, 10;
  Preprocessing p;
  FitNormalisation({a, b}, p);
  EXPECT_NEAR(p.mean(0), 3.0f, 1e-6);
  EXPECT_NEAR(p.stddev(0), std::sqrt(5.0f), 1e-5);
  EXPECT_NEAR(p.stddev(1), 1e-6f, 1e-9);  // constant: floored, not zero
  const Eigen::MatrixXf n = Normalise(b, p);
  EXPECT_NEAR(n(1, 0), 3.0f / std::sqrt(5.0f), 1e-5);
}

std::vector<LabelledTrajectory> Episodes(int n) {
  std::vector<LabelledTrajectory> out;
  for (int i = 0; i < n; ++i) out.push_back({Line(), i % 5, "episode-" + std::to_string(i), {}});
  return out;
}

TEST(ProtocolTest, RandomSplitIsEightyTenTenOfTheRotationsWithTrainingDoubled) {
  ProtocolOptions o;
  Result<PreparedData> d = Prepare(Episodes(32), o);
  ASSERT_TRUE(d.ok()) << d.status();
  // 32 episodes x 36 rotations = 1,152 (the paper's count).
  EXPECT_EQ(d->validation.size(), 115u);
  EXPECT_EQ(d->train.size(), 2u * 922u);
  EXPECT_EQ(d->test.size(), 1152u - 922u - 115u);
  EXPECT_EQ(d->preprocessing.mean.size(), 12);
}

TEST(ProtocolTest, BySceneSplitKeepsEveryRotationOfAnEpisodeInOnePart) {
  std::vector<LabelledTrajectory> episodes = Episodes(30);
  // Tag each episode by the height of b above a (unchanged by moving to the
  // origin and by turning about the vertical axis).
  for (std::size_t i = 0; i < episodes.size(); ++i)
    for (auto& p : episodes[i].trajectory.b) p.z() += 0.01f * i;
  ProtocolOptions o;
  o.split = Split::kByScenario;
  o.swap_anchors = false;
  Result<PreparedData> d = Prepare(episodes, o);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->train.size(), 24u * 36u);
  EXPECT_EQ(d->validation.size(), 3u * 36u);
  EXPECT_EQ(d->test.size(), 3u * 36u);
  auto tags = [](const std::vector<Sequence>& part) {
    std::map<long, int> count;  // tag -> sequences
    for (const Sequence& s : part) ++count[std::lround(s.x(0, 5) * 1000)];
    return count;
  };
  const auto train = tags(d->train), test = tags(d->test);
  EXPECT_EQ(train.size(), 24u);
  EXPECT_EQ(test.size(), 3u);
  for (const auto& [tag, n] : test) {
    EXPECT_EQ(n, 36);
    EXPECT_EQ(train.count(tag), 0u) << "an episode in both training and test";
  }
}

// Late starts add training copies cut to begin part of the way in (pairs
// that start mid-action online); validation and test keep whole episodes.
TEST(ProtocolTest, LateStartsAddShorterTrainingCopiesOnly) {
  ProtocolOptions o;
  o.late_starts = {0.25, 0.5};
  Result<PreparedData> d = Prepare(Episodes(32), o);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->validation.size(), 115u);
  EXPECT_EQ(d->test.size(), 1152u - 922u - 115u);
  EXPECT_EQ(d->train.size(), 3u * 2u * 922u);  // whole, from 25% and from 50%; each swapped too
  // 2 s at 10 Hz: 21 rows whole, 16 from 25% (0.5 s later), 11 from 50%.
  std::map<long, int> rows;
  for (const Sequence& s : d->train) ++rows[s.x.rows()];
  EXPECT_EQ(rows, (std::map<long, int>{{11, 2 * 922}, {16, 2 * 922}, {21, 2 * 922}}));
  for (const Sequence& s : d->test) EXPECT_EQ(s.x.rows(), 21);
  o.late_starts = {1.0};
  EXPECT_EQ(Prepare(Episodes(32), o).status().message(), "protocol: a late start must be in (0, 1)");
}

TEST(ProtocolTest, TooFewEpisodesIsAnError) {
  ProtocolOptions o;
  o.split = Split::kByScenario;
  EXPECT_EQ(Prepare(Episodes(2), o).status().message(),
            "protocol: 2 items to split, at least 3 needed (by-scenario split)");
}

// A model that always says class 1, and class 0 on the first half of each sequence.
class HalfModel : public ActionModel {
 public:
  std::string kind() const override { return "half"; }
  Status Fit(const std::vector<Sequence>&, const std::vector<Sequence>&, int, const FitOptions&) override {
    return OkStatus();
  }
  Eigen::MatrixXf Predict(const Eigen::MatrixXf& x) const override {
    Eigen::MatrixXf p = Eigen::MatrixXf::Zero(x.rows(), 2);
    for (Eigen::Index k = 0; k < x.rows(); ++k) p(k, 2 * k < x.rows() ? 0 : 1) = 1;
    return p;
  }
  std::unique_ptr<OnlineState> Start() const override { return nullptr; }
  Eigen::VectorXf Step(OnlineState&, const Eigen::VectorXf&) const override { return {}; }
  int classes() const override { return 2; }
  int input_width() const override { return 1; }
  std::string Serialize() const override { return "{}"; }
  Status Deserialize(const std::string&) override { return OkStatus(); }
};

TEST(ProtocolTest, ScoresPerSampleByPercentAndAfterAveraging) {
  std::vector<Sequence> test = {{Eigen::MatrixXf::Zero(10, 1), 1}, {Eigen::MatrixXf::Zero(11, 1), 0}};
  const Scores s = Score(HalfModel(), test, 2);
  EXPECT_EQ(s.samples, 21);
  EXPECT_NEAR(s.per_sample_accuracy, (5.0 + 6.0) / 21.0, 1e-9);
  // The first 10%: sample 0 of the first (wrong), samples 0 and 1 of the second (right).
  EXPECT_NEAR(s.accuracy_by_percent[0], 2.0 / 3.0, 1e-9);
  EXPECT_NEAR(s.accuracy_by_percent[9], 0.5, 1e-9);
  // Averaging: sequence 1 has 5 of 10 rows each way (tie: the first class, 0, wrong); sequence 2 has 6 of 11 on 0.
  EXPECT_EQ(s.averaged_confusion(1, 0), 1);
  EXPECT_EQ(s.averaged_confusion(0, 0), 1);
  EXPECT_NEAR(s.averaged_accuracy, 0.5, 1e-9);
}

}  // namespace
}  // namespace anchoring::learning
