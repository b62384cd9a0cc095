// Tests of the GMM discretiser (gmm.h) and the HMM action model (hmm.h),
// paper §3.3.1 / §4.1.3: hand-computed forward-backward values, monotone EM
// (GMM and Baum-Welch), recovery of well-separated clusters, save/load, and
// learning a synthetic 3-class sequence task.
#include "anchoring/learning/hmm.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <functional>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <unistd.h>

#include "anchoring/learning/gmm.h"
#include "anchoring/learning/model.h"

namespace anchoring::learning {
namespace {

constexpr double kHandTolerance = 1e-6;        // hand-computed probabilities
constexpr double kMonotoneSlack = 1e-9;        // relative rounding allowed in an EM step
constexpr double kMeanTolerance = 0.15;        // recovered cluster mean, in units of the blobs' spread 0.5
constexpr double kWeightTolerance = 0.05;
constexpr double kVarianceTolerance = 0.08;    // true variance 0.25
constexpr double kChance3 = 1.0 / 3.0;
constexpr double kClearlyBetterThanChance = 0.65;

// The 2-state, 3-symbol HMM used by the hand computations below.
DiscreteHmm HandHmm() {
  DiscreteHmm hmm;
  hmm.initial.resize(2);
  hmm.initial << 0.6, 0.4;
  hmm.transition.resize(2, 2);
  hmm.transition << 0.7, 0.3,  //
      0.4, 0.6;
  hmm.emission.resize(2, 3);
  hmm.emission << 0.5, 0.4, 0.1,  //
      0.1, 0.3, 0.6;
  return hmm;
}

// Samples a sequence of `length` symbols from an HMM.
std::vector<int> SampleHmm(const DiscreteHmm& hmm, int length, std::mt19937_64& rng) {
  auto draw = [&](const Eigen::VectorXd& p) {
    double u = std::uniform_real_distribution<double>(0, 1)(rng);
    for (Eigen::Index i = 0; i < p.size(); ++i) {
      u -= p(i);
      if (u < 0) return static_cast<int>(i);
    }
    return static_cast<int>(p.size() - 1);
  };
  std::vector<int> out;
  int state = draw(hmm.initial);
  for (int t = 0; t < length; ++t) {
    out.push_back(draw(hmm.emission.row(state).transpose()));
    state = draw(hmm.transition.row(state).transpose());
  }
  return out;
}

Eigen::MatrixXd RandomStochastic(int rows, int cols, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.1, 1.0);
  Eigen::MatrixXd m(rows, cols);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) m(r, c) = u(rng);
    m.row(r) /= m.row(r).sum();
  }
  return m;
}

void ExpectNonDecreasing(const std::vector<double>& history) {
  ASSERT_GE(history.size(), 2u);
  for (std::size_t i = 1; i < history.size(); ++i)
    EXPECT_GE(history[i], history[i - 1] - kMonotoneSlack * std::abs(history[i - 1]))
        << "log-likelihood fell at update " << i << ": " << history[i - 1] << " -> " << history[i];
}

// Three 2-D blobs (spread 0.5) at (0,0), (8,0), (0,8), `per_blob` points
// each, in blob order; blob of row r is r / per_blob.
Eigen::MatrixXf ThreeBlobs(int per_blob, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.5f);
  const float centres[3][2] = {{0, 0}, {8, 0}, {0, 8}};
  Eigen::MatrixXf rows(3 * per_blob, 2);
  for (int b = 0; b < 3; ++b)
    for (int i = 0; i < per_blob; ++i)
      rows.row(b * per_blob + i) << centres[b][0] + noise(rng), centres[b][1] + noise(rng);
  return rows;
}

// A synthetic 3-class sequence data set: every class starts at the origin
// and drifts along its own direction (class 0 along +x, 1 along +y, 2 along
// -x-y) with noise, so early samples are ambiguous and the evidence builds up.
std::vector<Sequence> DriftingSequences(int per_class, std::mt19937_64& rng) {
  constexpr int kWidth = 4;
  std::normal_distribution<float> noise(0.0f, 0.6f);
  std::uniform_int_distribution<int> length(25, 45);
  Eigen::Matrix<float, 3, kWidth> drift;
  drift << 1, 0, 0.3f, 0,  //
      0, 1, 0, 0.3f,       //
      -0.7f, -0.7f, 0, 0;
  std::vector<Sequence> out;
  for (int n = 0; n < per_class; ++n) {
    for (int c = 0; c < 3; ++c) {
      Sequence seq;
      seq.label = c;
      const int t_count = length(rng);
      seq.x.resize(t_count, kWidth);
      for (int t = 0; t < t_count; ++t)
        for (int d = 0; d < kWidth; ++d)
          seq.x(t, d) = drift(c, d) * 3.0f * static_cast<float>(t) / static_cast<float>(t_count) + noise(rng);
      out.push_back(std::move(seq));
    }
  }
  return out;
}

double PerSampleAccuracy(const ActionModel& model, const std::vector<Sequence>& sequences) {
  double correct = 0, total = 0;
  for (const Sequence& seq : sequences) {
    const Eigen::MatrixXf p = model.Predict(seq.x);
    for (Eigen::Index t = 0; t < p.rows(); ++t) {
      Eigen::Index best = 0;
      p.row(t).maxCoeff(&best);
      correct += best == seq.label ? 1 : 0;
      total += 1;
    }
  }
  return correct / total;
}

HmmOptions SmallOptions() {
  HmmOptions options;
  options.candidate_components = {4, 12, 24};
  options.gmm_iterations = 50;
  return options;
}

// A fitted model on the drifting data (shared set-up of the model tests).
struct Fitted {
  std::vector<Sequence> train, validation, test;
  HmmModel model{SmallOptions()};
};
Fitted FitDrifting() {
  Fitted f;
  std::mt19937_64 rng(20170101);
  f.train = DriftingSequences(30, rng);
  f.validation = DriftingSequences(8, rng);
  f.test = DriftingSequences(15, rng);
  FitOptions options;
  options.seed = 3;
  const Status status = f.model.Fit(f.train, f.validation, 3, options);
  EXPECT_TRUE(status.ok()) << status;
  return f;
}

// --- Discrete HMM -----------------------------------------------------------

// Forward-backward on the 2-state HMM with observations (0, 1, 2), by hand:
//   alpha_1 = (0.6*0.5, 0.4*0.1)                          = (0.30, 0.04)
//   alpha_2 = ((0.30*0.7 + 0.04*0.4)*0.4, (0.30*0.3 + 0.04*0.6)*0.3)
//           = (0.226*0.4, 0.114*0.3)                      = (0.0904, 0.0342)
//   alpha_3 = ((0.0904*0.7 + 0.0342*0.4)*0.1, (0.0904*0.3 + 0.0342*0.6)*0.6)
//           = (0.07696*0.1, 0.04764*0.6)                  = (0.007696, 0.028584)
//   P(O) = 0.007696 + 0.028584                            = 0.03628
//   beta_3 = (1, 1); beta_2 = (0.7*0.1 + 0.3*0.6, 0.4*0.1 + 0.6*0.6) = (0.25, 0.40)
//   beta_1 = (0.7*0.4*0.25 + 0.3*0.3*0.40, 0.4*0.4*0.25 + 0.6*0.3*0.40) = (0.106, 0.112)
//   check: sum_i alpha_1(i) beta_1(i) = 0.30*0.106 + 0.04*0.112 = 0.0318 + 0.00448 = 0.03628
//   gamma_1 = (0.0318, 0.00448) / 0.03628; filtered_3 = alpha_3 / 0.03628.
TEST(DiscreteHmmTest, ForwardBackwardMatchesHandComputation) {
  const DiscreteHmm hmm = HandHmm();
  const ForwardBackwardResult r = ForwardBackward(hmm, {0, 1, 2});
  EXPECT_NEAR(std::exp(r.log_likelihood), 0.03628, kHandTolerance);
  EXPECT_NEAR(r.log_likelihood, std::log(0.03628), kHandTolerance);
  EXPECT_NEAR(r.posterior(0, 0), 0.0318 / 0.03628, kHandTolerance);
  EXPECT_NEAR(r.posterior(0, 1), 0.00448 / 0.03628, kHandTolerance);
  // gamma_2 = alpha_2 .* beta_2 / P = (0.0904*0.25, 0.0342*0.40) / 0.03628
  EXPECT_NEAR(r.posterior(1, 0), 0.0904 * 0.25 / 0.03628, kHandTolerance);
  EXPECT_NEAR(r.posterior(1, 1), 0.0342 * 0.40 / 0.03628, kHandTolerance);
  EXPECT_NEAR(r.filtered(0, 0), 0.30 / 0.34, kHandTolerance);
  EXPECT_NEAR(r.filtered(1, 0), 0.0904 / (0.0904 + 0.0342), kHandTolerance);
  EXPECT_NEAR(r.filtered(2, 0), 0.007696 / 0.03628, kHandTolerance);
  EXPECT_NEAR(r.filtered(2, 1), 0.028584 / 0.03628, kHandTolerance);
}

// The same likelihood by enumerating all 8 state paths: guards the hand
// numbers above against a typo.
TEST(DiscreteHmmTest, ForwardLikelihoodEqualsSumOverPaths) {
  const DiscreteHmm hmm = HandHmm();
  const std::vector<int> obs = {0, 1, 2};
  double total = 0;
  for (int path = 0; path < 8; ++path) {
    const int s[3] = {path & 1, (path >> 1) & 1, (path >> 2) & 1};
    double p = hmm.initial(s[0]) * hmm.emission(s[0], obs[0]);
    for (int t = 1; t < 3; ++t) p *= hmm.transition(s[t - 1], s[t]) * hmm.emission(s[t], obs[t]);
    total += p;
  }
  EXPECT_NEAR(total, 0.03628, kHandTolerance);
  EXPECT_NEAR(std::exp(ForwardBackward(hmm, obs).log_likelihood), total, kHandTolerance);
}

// ForwardStep, the online filter, reproduces the forward pass's filtered rows.
TEST(DiscreteHmmTest, ForwardStepEqualsFilteredRows) {
  const DiscreteHmm hmm = HandHmm();
  const std::vector<int> obs = {2, 2, 0, 1, 0};
  const ForwardBackwardResult r = ForwardBackward(hmm, obs);
  Eigen::VectorXd belief;
  for (std::size_t t = 0; t < obs.size(); ++t) {
    EXPECT_TRUE(ForwardStep(hmm, t == 0, obs[t], belief));
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(belief(i), r.filtered(static_cast<Eigen::Index>(t), i), 1e-12);
  }
}

// Scaling keeps long sequences finite: 5,000 steps would underflow unscaled.
TEST(DiscreteHmmTest, ScaledForwardHandlesLongSequences) {
  const DiscreteHmm hmm = HandHmm();
  std::mt19937_64 rng(11);
  const std::vector<int> obs = SampleHmm(hmm, 5000, rng);
  const ForwardBackwardResult r = ForwardBackward(hmm, obs);
  EXPECT_TRUE(std::isfinite(r.log_likelihood));
  EXPECT_LT(r.log_likelihood, -1000);
  for (Eigen::Index t = 0; t < r.posterior.rows(); t += 997) EXPECT_NEAR(r.posterior.row(t).sum(), 1.0, 1e-9);
}

// An observation impossible in every state is ignored by the filter, not a
// division by zero; the sequence's likelihood is 0.
TEST(DiscreteHmmTest, ImpossibleObservationIsIgnoredOnline) {
  DiscreteHmm hmm = HandHmm();
  hmm.emission.col(2).setZero();
  hmm.emission.row(0) << 0.5, 0.5, 0;
  hmm.emission.row(1) << 0.2, 0.8, 0;
  EXPECT_EQ(ForwardBackward(hmm, {0, 2}).log_likelihood, -std::numeric_limits<double>::infinity());
  Eigen::VectorXd belief;
  EXPECT_TRUE(ForwardStep(hmm, true, 0, belief));
  const Eigen::VectorXd predicted = hmm.transition.transpose() * belief;
  EXPECT_FALSE(ForwardStep(hmm, false, 2, belief));
  EXPECT_NEAR((belief - predicted).norm(), 0, 1e-12);
}

// hmmestimate by hand: observations (0, 1, 1) in states (0, 0, 1), add-one:
//   initial counts (1, 0) + 1 = (2, 1) / 3
//   transitions 0->0: 1, 0->1: 1, from 1: none; + 1 -> rows (2, 2)/4, (1, 1)/2
//   emissions state 0: symbols 0, 1 -> (2, 2)/4; state 1: symbol 1 -> (1, 2)/3
TEST(DiscreteHmmTest, EstimateCountsWithAddOneSmoothing) {
  const DiscreteHmm hmm = EstimateHmm({{0, 1, 1}}, {{0, 0, 1}}, 2, 2, 1.0);
  EXPECT_NEAR(hmm.initial(0), 2.0 / 3, kHandTolerance);
  EXPECT_NEAR(hmm.initial(1), 1.0 / 3, kHandTolerance);
  EXPECT_NEAR(hmm.transition(0, 0), 0.5, kHandTolerance);
  EXPECT_NEAR(hmm.transition(0, 1), 0.5, kHandTolerance);
  EXPECT_NEAR(hmm.transition(1, 0), 0.5, kHandTolerance);
  EXPECT_NEAR(hmm.emission(0, 0), 0.5, kHandTolerance);
  EXPECT_NEAR(hmm.emission(1, 0), 1.0 / 3, kHandTolerance);
  EXPECT_NEAR(hmm.emission(1, 1), 2.0 / 3, kHandTolerance);
  // Without pseudocounts: maximum likelihood, and an unvisited row is uniform.
  const DiscreteHmm ml = EstimateHmm({{0, 1, 1}}, {{0, 0, 1}}, 2, 2, 0.0);
  EXPECT_NEAR(ml.initial(0), 1.0, kHandTolerance);
  EXPECT_NEAR(ml.emission(1, 1), 1.0, kHandTolerance);
  EXPECT_NEAR(ml.transition(1, 0), 0.5, kHandTolerance);
}

// One Baum-Welch update of the 2-state HMM on (0, 1, 2), by hand from the
// alphas and betas above (P = 0.03628):
//   xi_1(0,0) = 0.30*0.7*0.4*0.25 = 0.021,     xi_2(0,0) = 0.0904*0.7*0.1*1 = 0.006328
//   xi_1(0,1) = 0.30*0.3*0.3*0.40 = 0.0108,    xi_2(0,1) = 0.0904*0.3*0.6*1 = 0.016272
//   (all / P); gamma_t(0) * P = 0.0318, 0.0226, 0.007696
//   T_00 = (0.021 + 0.006328) / (0.0318 + 0.0226) = 0.027328 / 0.0544
//   T_01 = (0.0108 + 0.016272) / 0.0544        = 0.027072 / 0.0544
//   E_00 = 0.0318 / (0.0318 + 0.0226 + 0.007696) = 0.0318 / 0.062096
//   pi_0 = gamma_1(0) = 0.0318 / 0.03628
TEST(DiscreteHmmTest, BaumWelchUpdateMatchesHandComputation) {
  DiscreteHmm hmm = HandHmm();
  const std::vector<double> history = BaumWelch(hmm, {{0, 1, 2}}, 1, /*tolerance=*/0.0, /*pseudocount=*/0.0);
  ASSERT_EQ(history.size(), 2u);
  EXPECT_NEAR(history[0], std::log(0.03628), kHandTolerance);
  EXPECT_NEAR(hmm.transition(0, 0), 0.027328 / 0.0544, kHandTolerance);
  EXPECT_NEAR(hmm.transition(0, 1), 0.027072 / 0.0544, kHandTolerance);
  EXPECT_NEAR(hmm.emission(0, 0), 0.0318 / 0.062096, kHandTolerance);
  EXPECT_NEAR(hmm.emission(0, 1), 0.0226 / 0.062096, kHandTolerance);
  EXPECT_NEAR(hmm.initial(0), 0.0318 / 0.03628, kHandTolerance);
  EXPECT_GE(history[1], history[0]);
}

// Baum-Welch is EM: the training log-likelihood never decreases (pseudocount
// 0), and it rises well above that of the random start.
TEST(DiscreteHmmTest, BaumWelchLogLikelihoodNeverDecreases) {
  const std::uint64_t seed = 5;
  SCOPED_TRACE("seed " + std::to_string(seed));
  std::mt19937_64 rng(seed);
  DiscreteHmm truth;
  truth.initial = Eigen::Vector3d(0.5, 0.3, 0.2);
  truth.transition.resize(3, 3);
  truth.transition << 0.9, 0.05, 0.05,  //
      0.1, 0.8, 0.1,                    //
      0.05, 0.15, 0.8;
  truth.emission.resize(3, 4);
  truth.emission << 0.7, 0.1, 0.1, 0.1,  //
      0.1, 0.7, 0.1, 0.1,                //
      0.05, 0.05, 0.45, 0.45;
  std::vector<std::vector<int>> data;
  for (int n = 0; n < 20; ++n) data.push_back(SampleHmm(truth, 60, rng));
  DiscreteHmm guess;
  guess.initial = RandomStochastic(1, 3, rng).row(0).transpose();
  guess.transition = RandomStochastic(3, 3, rng);
  guess.emission = RandomStochastic(3, 4, rng);
  int calls = 0;
  const std::vector<double> history =
      BaumWelch(guess, data, 40, /*tolerance=*/0.0, /*pseudocount=*/0.0, [&](int, double) { ++calls; });
  ExpectNonDecreasing(history);
  EXPECT_EQ(calls, static_cast<int>(history.size()) - 1);
  EXPECT_GT(history.back(), history.front() + 50);
  // The final parameters are those of the last entry.
  double total = 0;
  for (const std::vector<int>& obs : data) total += ForwardBackward(guess, obs).log_likelihood;
  EXPECT_NEAR(total, history.back(), 1e-6 * std::abs(total));
  EXPECT_NEAR(guess.transition.row(1).sum(), 1.0, 1e-12);
}

// --- Gaussian mixture -------------------------------------------------------

// EM never decreases the GMM's log-likelihood, on overlapping clusters where
// it takes many updates.
TEST(GaussianMixtureTest, EmLogLikelihoodNeverDecreases) {
  const std::uint64_t seed = 17;
  SCOPED_TRACE("seed " + std::to_string(seed));
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> noise(0.0f, 1.0f);
  Eigen::MatrixXf rows(1500, 3);
  for (Eigen::Index r = 0; r < rows.rows(); ++r) {
    const float shift = (r % 3) * 1.2f;
    rows.row(r) << shift + noise(rng), noise(rng) * (1 + (r % 2)), shift * 0.5f + noise(rng);
  }
  GaussianMixture gmm;
  int calls = 0;
  ASSERT_TRUE(gmm.Fit(rows, 6, seed, 60, /*tolerance=*/0.0, GaussianMixture::kDefaultVarianceFloor,
                      [&](int, double) { ++calls; })
                  .ok());
  const std::vector<double>& history = gmm.log_likelihood_history();
  ExpectNonDecreasing(history);
  EXPECT_EQ(static_cast<int>(history.size()), gmm.iterations() + 1);
  EXPECT_EQ(calls, gmm.iterations());
  EXPECT_GT(gmm.iterations(), 10);
  EXPECT_GT(history.back(), history.front());
  // The history's last entry is the fitted parameters' likelihood (EM's
  // expanded form and LogLikelihood's direct form agree).
  EXPECT_NEAR(gmm.LogLikelihood(rows) / rows.rows(), history.back(), 1e-9 * std::abs(history.back()));
}

// Three well-separated blobs: the means, weights and variances are recovered,
// and every blob's points share one component, different for each blob.
TEST(GaussianMixtureTest, RecoversWellSeparatedClusters) {
  const std::uint64_t seed = 7;
  SCOPED_TRACE("seed " + std::to_string(seed));
  constexpr int kPerBlob = 200;
  const Eigen::MatrixXf rows = ThreeBlobs(kPerBlob, seed);
  GaussianMixture gmm;
  ASSERT_TRUE(gmm.Fit(rows, 3, seed).ok());
  EXPECT_TRUE(gmm.converged());
  const Eigen::Vector2d truth[3] = {{0, 0}, {8, 0}, {0, 8}};
  const Eigen::VectorXi components = gmm.Components(rows);
  std::set<int> used;
  for (int b = 0; b < 3; ++b) {
    const int k = components(b * kPerBlob);
    used.insert(k);
    for (int i = 0; i < kPerBlob; ++i) ASSERT_EQ(components(b * kPerBlob + i), k) << "blob " << b << " point " << i;
    EXPECT_LT((gmm.means().row(k).transpose() - truth[b]).norm(), kMeanTolerance) << "blob " << b;
    EXPECT_NEAR(gmm.weights()(k), 1.0 / 3, kWeightTolerance);
    EXPECT_NEAR(gmm.variances()(k, 0), 0.25, kVarianceTolerance);
    EXPECT_NEAR(gmm.variances()(k, 1), 0.25, kVarianceTolerance);
  }
  EXPECT_EQ(used.size(), 3u);
  for (Eigen::Index r = 0; r < rows.rows(); r += 37) EXPECT_EQ(gmm.Component(rows.row(r).transpose()), components(r));
}

// Equal seeds give equal mixtures.
TEST(GaussianMixtureTest, IsDeterministicForASeed) {
  const Eigen::MatrixXf rows = ThreeBlobs(50, 3);
  GaussianMixture a, b;
  ASSERT_TRUE(a.Fit(rows, 5, 99).ok());
  ASSERT_TRUE(b.Fit(rows, 5, 99).ok());
  EXPECT_EQ(a.means(), b.means());
  EXPECT_EQ(a.variances(), b.variances());
}

// The variance floor keeps a cluster of identical points (a resting object)
// from collapsing to a zero variance.
TEST(GaussianMixtureTest, VarianceFloorStopsCollapse) {
  Eigen::MatrixXf rows = ThreeBlobs(100, 4);
  rows.topRows(100).setZero();  // blob 0 is 100 copies of the origin
  GaussianMixture gmm;
  ASSERT_TRUE(gmm.Fit(rows, 3, 4).ok());
  EXPECT_TRUE((gmm.variances().array() > 0).all());
  EXPECT_TRUE(std::isfinite(gmm.LogLikelihood(rows)));
  ExpectNonDecreasing(gmm.log_likelihood_history());
}

TEST(GaussianMixtureTest, FitRejectsBadArguments) {
  const Eigen::MatrixXf rows = ThreeBlobs(2, 1);  // 6 rows
  GaussianMixture gmm;
  EXPECT_EQ(gmm.Fit(rows, 0, 1).code(), StatusCode::kInvalidArgument);
  const Status too_many = gmm.Fit(rows, 7, 1);
  EXPECT_EQ(too_many.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(too_many.message().find("components"), std::string::npos) << too_many;
  EXPECT_EQ(gmm.Fit(Eigen::MatrixXf(0, 2), 1, 1).code(), StatusCode::kInvalidArgument);
  Eigen::MatrixXf bad = rows;
  bad(4, 1) = std::nanf("");
  const Status not_finite = gmm.Fit(bad, 2, 1);
  EXPECT_EQ(not_finite.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(not_finite.message().find("rows(4, 1)"), std::string::npos) << not_finite;
  EXPECT_EQ(gmm.components(), 0);  // unchanged by the failures
}

// Serialize -> Deserialize gives the same components and likelihoods, bit
// for bit; malformed text is DataLoss naming the member.
TEST(GaussianMixtureTest, SerializeRoundTripsAndRejectsMalformed) {
  const Eigen::MatrixXf rows = ThreeBlobs(60, 8);
  GaussianMixture gmm;
  ASSERT_TRUE(gmm.Fit(rows, 4, 8).ok());
  GaussianMixture copy;
  ASSERT_TRUE(copy.Deserialize(gmm.Serialize()).ok());
  EXPECT_EQ(copy.Components(rows), gmm.Components(rows));
  EXPECT_EQ(copy.LogLikelihood(rows), gmm.LogLikelihood(rows));
  EXPECT_EQ(copy.Serialize(), gmm.Serialize());

  nlohmann::json j = nlohmann::json::parse(gmm.Serialize());
  j.erase("variances");
  Status s = copy.Deserialize(j.dump());
  EXPECT_EQ(s.code(), StatusCode::kDataLoss);
  EXPECT_NE(s.message().find("variances"), std::string::npos) << s;
  j = nlohmann::json::parse(gmm.Serialize());
  j["means"][2] = {1.0};
  s = copy.Deserialize(j.dump());
  EXPECT_EQ(s.code(), StatusCode::kDataLoss);
  EXPECT_NE(s.message().find("means"), std::string::npos) << s;
  EXPECT_EQ(copy.Deserialize("{not json").code(), StatusCode::kDataLoss);
  EXPECT_EQ(copy.Components(rows), gmm.Components(rows));  // unchanged by the failures
}

// --- HmmModel ---------------------------------------------------------------

// On the synthetic 3-class task the model is clearly better than chance
// (1/3) per sample on unseen sequences, and it chose its size on validation.
TEST(HmmModelTest, LearnsSyntheticThreeClassTask) {
  Fitted f = FitDrifting();
  EXPECT_EQ(f.model.kind(), "hmm");
  EXPECT_EQ(f.model.classes(), 3);
  EXPECT_EQ(f.model.input_width(), 4);
  ASSERT_EQ(f.model.candidates().size(), 3u);
  double best = 0;
  for (const HmmCandidate& c : f.model.candidates()) best = std::max(best, c.validation_accuracy);
  bool chosen_is_best = false;
  for (const HmmCandidate& c : f.model.candidates())
    chosen_is_best |= c.components == f.model.components() && c.validation_accuracy == best;
  EXPECT_TRUE(chosen_is_best);
  const double accuracy = PerSampleAccuracy(f.model, f.test);
  std::cout << "[          ] per-sample test accuracy " << accuracy << " with " << f.model.components()
            << " components (chance " << kChance3 << ")\n";
  EXPECT_GT(accuracy, kClearlyBetterThanChance);
  // Supervised estimation: transitions stay within the class (near-identity).
  for (int i = 0; i < 3; ++i) EXPECT_GT(f.model.hmm().transition(i, i), 0.99);
}

// Predict is causal and its rows are exactly the online Step outputs.
TEST(HmmModelTest, PredictRowsEqualStepOutputs) {
  Fitted f = FitDrifting();
  for (int n = 0; n < 6; ++n) {
    const Eigen::MatrixXf& x = f.test[static_cast<std::size_t>(n)].x;
    const Eigen::MatrixXf p = f.model.Predict(x);
    ASSERT_EQ(p.rows(), x.rows());
    ASSERT_EQ(p.cols(), 3);
    std::unique_ptr<OnlineState> state = f.model.Start();
    for (Eigen::Index t = 0; t < x.rows(); ++t) {
      const Eigen::VectorXf step = f.model.Step(*state, x.row(t).transpose());
      ASSERT_EQ(step.size(), 3);
      for (int c = 0; c < 3; ++c) ASSERT_EQ(step(c), p(t, c)) << "sequence " << n << " t " << t;
      EXPECT_NEAR(p.row(t).sum(), 1.0f, 1e-5f);
    }
    // Causal: a prefix predicts the same rows.
    const Eigen::Index half = x.rows() / 2;
    EXPECT_EQ(f.model.Predict(x.topRows(half)), p.topRows(half));
  }
}

// Serialize -> Deserialize in a new model gives identical predictions; bad
// text is DataLoss naming the member and leaves the model as it was.
TEST(HmmModelTest, SaveLoadPredictsIdentically) {
  Fitted f = FitDrifting();
  const std::string text = f.model.Serialize();
  HmmModel loaded;
  ASSERT_TRUE(loaded.Deserialize(text).ok());
  EXPECT_EQ(loaded.classes(), 3);
  EXPECT_EQ(loaded.input_width(), 4);
  EXPECT_EQ(loaded.components(), f.model.components());
  EXPECT_EQ(loaded.Serialize(), text);
  for (const Sequence& seq : f.test) EXPECT_EQ(loaded.Predict(seq.x), f.model.Predict(seq.x));

  struct Case {
    std::string member;
    std::function<void(nlohmann::json&)> damage;
  };
  const std::vector<Case> cases = {
      {"transition", [](nlohmann::json& j) { j.erase("transition"); }},
      {"emission", [](nlohmann::json& j) { j["emission"][1].erase(0); }},
      {"initial", [](nlohmann::json& j) { j["initial"][0] = "x"; }},
      {"classes", [](nlohmann::json& j) { j["classes"] = 0; }},
      {"means", [](nlohmann::json& j) { j["gmm"].erase("means"); }},
      {"gmm", [](nlohmann::json& j) { j["input_width"] = 5; }},
      {"candidates", [](nlohmann::json& j) { j["candidates"] = 3; }},
  };
  for (const Case& c : cases) {
    nlohmann::json j = nlohmann::json::parse(text);
    c.damage(j);
    const Status s = loaded.Deserialize(j.dump());
    EXPECT_EQ(s.code(), StatusCode::kDataLoss) << c.member;
    EXPECT_NE(s.message().find(c.member), std::string::npos) << c.member << ": " << s;
  }
  EXPECT_EQ(loaded.Deserialize("[1, 2").code(), StatusCode::kDataLoss);
  EXPECT_EQ(loaded.Serialize(), text);  // unchanged by the failures
}

// Through the ActionModel factory and the model file, as the daemon loads it.
TEST(HmmModelTest, SaveModelAndLoadModelPredictIdentically) {
  Result<std::unique_ptr<ActionModel>> made = MakeModel("hmm");
  ASSERT_TRUE(made.ok());
  EXPECT_EQ((*made)->kind(), "hmm");
  EXPECT_EQ((*made)->classes(), 0);

  Fitted f = FitDrifting();
  Preprocessing preprocessing;
  preprocessing.mean = Eigen::VectorXf::Zero(4);
  preprocessing.stddev = Eigen::VectorXf::Ones(4);
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("gmm_hmm_test_" + std::to_string(::getpid()) + ".json");
  ASSERT_TRUE(SaveModel(f.model, {"a", "b", "c"}, preprocessing, path).ok());
  Result<LoadedModel> loaded = LoadModel(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->model->kind(), "hmm");
  for (const Sequence& seq : f.test) EXPECT_EQ(loaded->model->Predict(seq.x), f.model.Predict(seq.x));
}

// on_epoch reports increasing epochs within max_epochs, ending at it.
TEST(HmmModelTest, ReportsProgress) {
  std::mt19937_64 rng(2);
  const std::vector<Sequence> train = DriftingSequences(6, rng), validation = DriftingSequences(2, rng);
  HmmOptions options;
  options.candidate_components = {3, 6};
  options.gmm_iterations = 20;
  HmmModel model(options);
  std::vector<EpochReport> reports;
  FitOptions fit;
  fit.on_epoch = [&](const EpochReport& r) { reports.push_back(r); };
  ASSERT_TRUE(model.Fit(train, validation, 3, fit).ok());
  ASSERT_GE(reports.size(), 4u);
  for (std::size_t i = 1; i < reports.size(); ++i) EXPECT_GT(reports[i].epoch, reports[i - 1].epoch);
  EXPECT_EQ(reports.back().epoch, reports.back().max_epochs);
  EXPECT_EQ(reports.back().max_epochs, 2 * (20 + 0 + 1));
  EXPECT_EQ(reports.back().validation_accuracy, model.candidates().back().validation_accuracy);
}

TEST(HmmModelTest, FitRejectsBadInput) {
  std::mt19937_64 rng(9);
  std::vector<Sequence> train = DriftingSequences(2, rng), validation = DriftingSequences(1, rng);
  HmmModel model(SmallOptions());
  auto expect_invalid = [&](const std::vector<Sequence>& t, const std::vector<Sequence>& v, int classes,
                            const std::string& names) {
    const Status s = model.Fit(t, v, classes, {});
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << names;
    EXPECT_NE(s.message().find(names), std::string::npos) << s;
  };
  expect_invalid({}, validation, 3, "train");
  expect_invalid(train, validation, 0, "classes");
  expect_invalid(train, {}, 3, "validation");  // three candidates to choose from
  std::vector<Sequence> bad = train;
  bad[1].label = 3;
  expect_invalid(bad, validation, 3, "train[1].label");
  bad = validation;
  bad[0].x.conservativeResize(Eigen::NoChange, 5);
  bad[0].x.col(4).setZero();
  expect_invalid(train, bad, 3, "validation[0].x");
  bad = train;
  bad[2].x(0, 0) = std::numeric_limits<float>::infinity();
  expect_invalid(bad, validation, 3, "train[2].x");
  EXPECT_EQ(model.classes(), 0);  // nothing fitted
  EXPECT_THROW(model.Predict(train[0].x), ProgrammerError);
}

}  // namespace
}  // namespace anchoring::learning
