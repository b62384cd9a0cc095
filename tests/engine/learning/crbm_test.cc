// Tests of the conditional RBM action model (Taylor et al. 2007; Persson et
// al. 2017 §3.3.2, Eqs. 3-5): its equations against the energy and against
// finite differences, CD's statistics, the classifier's gradient, learning
// on synthetic sequences, online = batch, save/load, and its errors.
#include "anchoring/learning/crbm.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace anchoring::learning {
namespace {

using MatrixD = Eigen::MatrixXd;
using VectorD = Eigen::VectorXd;

// Central differences in double: truncation ~h^2, rounding ~1e-16/h.
constexpr double kStep = 1e-5;
constexpr double kGradientTolerance = 1e-6;  // relative to max(1, |analytic|, |numeric|)
constexpr double kExactTolerance = 1e-10;    // identities that hold up to rounding

constexpr int kSeed = 20170222;  // each test that draws from it names its seed on failure

MatrixD RandomMatrix(Eigen::Index rows, Eigen::Index cols, std::mt19937_64& g, double scale = 1.0) {
  std::normal_distribution<double> normal(0.0, scale);
  MatrixD m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = normal(g);
  return m;
}

CrbmParameters<double> RandomParameters(int hidden, int width, int order, std::mt19937_64& g) {
  CrbmParameters<double> p;
  p.weights = RandomMatrix(hidden, width, g, 0.5);
  p.autoregressive = RandomMatrix(width, width * order, g, 0.3);
  p.past_to_hidden = RandomMatrix(hidden, width * order, g, 0.3);
  p.hidden_bias = RandomMatrix(hidden, 1, g, 0.5);
  p.visible_bias = RandomMatrix(width, 1, g, 0.5);
  return p;
}

// Every entry of the parameters, one matrix at a time, to perturb or compare.
template <typename Pointer>
struct Entry {
  std::string name;
  Pointer data;
  Eigen::Index size;
};
template <typename Parameters, typename Pointer = decltype(std::declval<Parameters&>().weights.data())>
std::vector<Entry<Pointer>> Entries(Parameters& p) {
  return {{"W", p.weights.data(), p.weights.size()},
          {"A", p.autoregressive.data(), p.autoregressive.size()},
          {"B", p.past_to_hidden.data(), p.past_to_hidden.size()},
          {"b", p.hidden_bias.data(), p.hidden_bias.size()},
          {"c", p.visible_bias.data(), p.visible_bias.size()}};
}

void ExpectGradientNear(double analytic, double numeric, const std::string& what) {
  const double scale = std::max({1.0, std::abs(analytic), std::abs(numeric)});
  EXPECT_LE(std::abs(analytic - numeric), kGradientTolerance * scale)
      << what << ": analytic " << analytic << ", numeric " << numeric;
}

// Eq. 3 in its Gaussian-visible form, written out here independently of the
// library: E(v, h | past) = 1/2 |v - c - A p|^2 - h'W v - h'(b + B p).
double Energy(const CrbmParameters<double>& p, const VectorD& v, const VectorD& past, const VectorD& h) {
  const VectorD visible_bias = p.visible_bias + p.autoregressive * past;
  const VectorD hidden_bias = p.hidden_bias + p.past_to_hidden * past;
  return 0.5 * (v - visible_bias).squaredNorm() - h.dot(p.weights * v) - h.dot(hidden_bias);
}

VectorD HiddenState(int bits, int hidden) {
  VectorD h(hidden);
  for (int j = 0; j < hidden; ++j) h(j) = (bits >> j) & 1;
  return h;
}

// The free energy is -log sum_h exp(-E), Eq. 4 is the exact posterior of
// each hidden unit, and Eq. 5 (Taylor's Gaussian form) is the minimiser of E
// in v with unit curvature: checked by enumerating all 2^H hidden states.
TEST(CrbmEquations, AgreeWithEnumerationOfTheEnergy) {
  constexpr int kHidden = 4, kWidth = 3, kOrder = 2, kColumns = 5;
  std::mt19937_64 g(kSeed);
  SCOPED_TRACE("seed " + std::to_string(kSeed));
  const CrbmParameters<double> p = RandomParameters(kHidden, kWidth, kOrder, g);
  const MatrixD v = RandomMatrix(kWidth, kColumns, g);
  const MatrixD past = RandomMatrix(kWidth * kOrder, kColumns, g);

  const VectorD free_energy = crbm::FreeEnergy<double>(p, v, past);
  const MatrixD posterior = crbm::HiddenProbabilities<double>(p, v, past);
  for (int m = 0; m < kColumns; ++m) {
    double z = 0;
    VectorD expected_h = VectorD::Zero(kHidden);
    for (int bits = 0; bits < (1 << kHidden); ++bits) {
      const VectorD h = HiddenState(bits, kHidden);
      const double weight = std::exp(-Energy(p, v.col(m), past.col(m), h));
      z += weight;
      expected_h += weight * h;
    }
    EXPECT_NEAR(free_energy(m), -std::log(z), kExactTolerance) << "column " << m;
    for (int j = 0; j < kHidden; ++j)
      EXPECT_NEAR(posterior(j, m), expected_h(j) / z, kExactTolerance) << "unit " << j << ", column " << m;
  }

  MatrixD states(kHidden, kColumns);
  for (int m = 0; m < kColumns; ++m) states.col(m) = HiddenState(m * 3 % 16, kHidden);
  const MatrixD mean = crbm::VisibleMean<double>(p, states, past);
  for (int m = 0; m < kColumns; ++m) {
    const VectorD delta = RandomMatrix(kWidth, 1, g);
    const double rise = Energy(p, mean.col(m) + delta, past.col(m), states.col(m)) -
                        Energy(p, mean.col(m), past.col(m), states.col(m));
    EXPECT_NEAR(rise, 0.5 * delta.squaredNorm(), kExactTolerance) << "column " << m;
  }
}

// dF/dtheta (what CD's positive and negative phases average) against central
// differences of the mean free energy, for every entry of W, A, B, b and c.
TEST(CrbmEquations, FreeEnergyGradientMatchesFiniteDifferences) {
  constexpr int kHidden = 5, kWidth = 3, kOrder = 2, kColumns = 7;
  std::mt19937_64 g(kSeed + 1);
  SCOPED_TRACE("seed " + std::to_string(kSeed + 1));
  CrbmParameters<double> p = RandomParameters(kHidden, kWidth, kOrder, g);
  const MatrixD v = RandomMatrix(kWidth, kColumns, g);
  const MatrixD past = RandomMatrix(kWidth * kOrder, kColumns, g);
  const CrbmParameters<double> analytic = crbm::FreeEnergyGradient<double>(p, v, past);

  const auto entries = Entries(p);
  const auto gradients = Entries(analytic);
  int checked = 0;
  for (std::size_t e = 0; e < entries.size(); ++e) {
    ASSERT_EQ(entries[e].size, gradients[e].size) << entries[e].name;
    for (Eigen::Index i = 0; i < entries[e].size; ++i) {
      double& x = entries[e].data[i];
      const double saved = x;
      x = saved + kStep;
      const double up = crbm::FreeEnergy<double>(p, v, past).mean();
      x = saved - kStep;
      const double down = crbm::FreeEnergy<double>(p, v, past).mean();
      x = saved;
      ExpectGradientNear(gradients[e].data[i], (up - down) / (2 * kStep),
                         entries[e].name + "[" + std::to_string(i) + "]");
      ++checked;
    }
  }
  EXPECT_EQ(checked, kHidden * kWidth + kWidth * kWidth * kOrder + kHidden * kWidth * kOrder + kHidden + kWidth);
}

// CD-1 as Fit runs it (fused) is exactly <dF/dtheta> at the reconstruction
// minus <dF/dtheta> at the data, with binary states [u < P(h | v)] and the
// reconstruction E[v | h] (Taylor's mean-field visible step).
TEST(CrbmEquations, ContrastiveDivergenceIsTheDifferenceOfFreeEnergyGradients) {
  constexpr int kHidden = 6, kWidth = 4, kOrder = 3, kColumns = 9;
  std::mt19937_64 g(kSeed + 2);
  SCOPED_TRACE("seed " + std::to_string(kSeed + 2));
  const CrbmParameters<double> p = RandomParameters(kHidden, kWidth, kOrder, g);
  const MatrixD v = RandomMatrix(kWidth, kColumns, g);
  const MatrixD past = RandomMatrix(kWidth * kOrder, kColumns, g);
  const MatrixD uniforms = (MatrixD::Random(kHidden, kColumns).array() + 1.0) / 2.0;

  MatrixD reconstruction, positive;
  const CrbmParameters<double> cd =
      crbm::ContrastiveDivergence<double>(p, v, past, uniforms, &reconstruction, &positive);

  const MatrixD probabilities = crbm::HiddenProbabilities<double>(p, v, past);
  EXPECT_LT((positive - probabilities).cwiseAbs().maxCoeff(), kExactTolerance);
  const MatrixD states = (uniforms.array() < probabilities.array()).cast<double>().matrix();
  EXPECT_GT(states.sum(), 0);  // some units on and some off, or the test proves little
  EXPECT_LT(states.sum(), states.size());
  const MatrixD expected_reconstruction = crbm::VisibleMean<double>(p, states, past);
  EXPECT_LT((reconstruction - expected_reconstruction).cwiseAbs().maxCoeff(), kExactTolerance);

  const CrbmParameters<double> data = crbm::FreeEnergyGradient<double>(p, v, past);
  const CrbmParameters<double> model = crbm::FreeEnergyGradient<double>(p, reconstruction, past);
  const auto c = Entries(cd);
  const auto d = Entries(data);
  const auto m = Entries(model);
  for (std::size_t e = 0; e < c.size(); ++e)
    for (Eigen::Index i = 0; i < c[e].size; ++i)
      EXPECT_NEAR(c[e].data[i], m[e].data[i] - d[e].data[i], kExactTolerance) << c[e].name << "[" << i << "]";
}

// The classifier's cross-entropy gradient against central differences, for
// its own weights and bias and, backpropagated through Eq. 4, for W, B and
// b (A and c do not enter P(h | v, past), so theirs must be zero).
TEST(CrbmEquations, ClassifierGradientMatchesFiniteDifferences) {
  constexpr int kHidden = 5, kWidth = 3, kOrder = 2, kColumns = 8, kClasses = 3;
  std::mt19937_64 g(kSeed + 3);
  SCOPED_TRACE("seed " + std::to_string(kSeed + 3));
  CrbmParameters<double> p = RandomParameters(kHidden, kWidth, kOrder, g);
  MatrixD u = RandomMatrix(kClasses, kHidden, g);
  MatrixD d = RandomMatrix(kClasses, 1, g);
  const MatrixD v = RandomMatrix(kWidth, kColumns, g);
  const MatrixD past = RandomMatrix(kWidth * kOrder, kColumns, g);
  std::vector<int> labels;
  for (int m = 0; m < kColumns; ++m) labels.push_back(m % kClasses);

  auto loss = [&] { return crbm::ClassifierCrossEntropy<double>(p, u, d.col(0), v, past, labels); };
  crbm::ClassifierGradient<double> gradient;
  const double value = crbm::ClassifierCrossEntropy<double>(p, u, d.col(0), v, past, labels, &gradient);
  EXPECT_NEAR(value, loss(), kExactTolerance);

  auto check = [&](const std::string& name, double* x, Eigen::Index size, const double* analytic) {
    for (Eigen::Index i = 0; i < size; ++i) {
      const double saved = x[i];
      x[i] = saved + kStep;
      const double up = loss();
      x[i] = saved - kStep;
      const double down = loss();
      x[i] = saved;
      ExpectGradientNear(analytic[i], (up - down) / (2 * kStep), name + "[" + std::to_string(i) + "]");
    }
  };
  check("classifier_weights", u.data(), u.size(), gradient.weights.data());
  check("classifier_bias", d.data(), d.size(), gradient.bias.data());
  const auto entries = Entries(p);
  const auto analytic = Entries(gradient.crbm);
  for (std::size_t e = 0; e < entries.size(); ++e) {
    ASSERT_EQ(entries[e].size, analytic[e].size) << entries[e].name;
    check(entries[e].name, entries[e].data, entries[e].size, analytic[e].data);
  }
  EXPECT_EQ(gradient.crbm.autoregressive.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(gradient.crbm.past_to_hidden.cwiseAbs().maxCoeff(), 1e-3);  // the check above is not vacuous
}

// Fit's fused minibatch step is CD-1 + sparsity - weight * the classifier's
// gradient, each checked above, with the classifier's own gradient too.
TEST(CrbmEquations, TrainingStepIsTheSumOfItsCheckedParts) {
  constexpr int kHidden = 6, kWidth = 3, kOrder = 2, kColumns = 10, kClasses = 3;
  constexpr double kWeight = 0.7;
  std::mt19937_64 g(kSeed + 6);
  SCOPED_TRACE("seed " + std::to_string(kSeed + 6));
  const CrbmParameters<double> p = RandomParameters(kHidden, kWidth, kOrder, g);
  const MatrixD u = RandomMatrix(kClasses, kHidden, g);
  const VectorD d = RandomMatrix(kClasses, 1, g);
  const MatrixD v = RandomMatrix(kWidth, kColumns, g);
  const MatrixD past = RandomMatrix(kWidth * kOrder, kColumns, g);
  const MatrixD uniforms = (MatrixD::Random(kHidden, kColumns).array() + 1.0) / 2.0;
  const VectorD sparsity = RandomMatrix(kHidden, 1, g, 0.1);
  std::vector<int> labels;
  for (int m = 0; m < kColumns; ++m) labels.push_back((m * 7) % kClasses);

  crbm::TrainingStep<double> step;
  // A first, shorter minibatch: the second call reuses storage of another size.
  crbm::Train<double>(p, u, d, v.leftCols(4), past.leftCols(4), std::vector<int>(labels.begin(), labels.begin() + 4),
                      uniforms.leftCols(4), kWeight, sparsity, step);
  crbm::Train<double>(p, u, d, v, past, labels, uniforms, kWeight, sparsity, step);

  MatrixD reconstruction, positive;
  const CrbmParameters<double> cd =
      crbm::ContrastiveDivergence<double>(p, v, past, uniforms, &reconstruction, &positive);
  crbm::ClassifierGradient<double> classifier;
  const double loss = crbm::ClassifierCrossEntropy<double>(p, u, d, v, past, labels, &classifier);
  CrbmParameters<double> expected = cd;
  expected.weights += sparsity * v.rowwise().mean().transpose() - kWeight * classifier.crbm.weights;
  expected.past_to_hidden += sparsity * past.rowwise().mean().transpose() - kWeight * classifier.crbm.past_to_hidden;
  expected.hidden_bias += sparsity - kWeight * classifier.crbm.hidden_bias;

  const auto got = Entries(step.crbm);
  const auto want = Entries(expected);
  for (std::size_t e = 0; e < got.size(); ++e)
    for (Eigen::Index i = 0; i < got[e].size; ++i)
      EXPECT_NEAR(got[e].data[i], want[e].data[i], kExactTolerance) << got[e].name << "[" << i << "]";
  EXPECT_LT((step.classifier_weights - classifier.weights).cwiseAbs().maxCoeff(), kExactTolerance);
  EXPECT_LT((step.classifier_bias - classifier.bias).cwiseAbs().maxCoeff(), kExactTolerance);
  EXPECT_LT((step.reconstruction - reconstruction).cwiseAbs().maxCoeff(), kExactTolerance);
  EXPECT_LT((step.positive_hidden - positive).cwiseAbs().maxCoeff(), kExactTolerance);
  EXPECT_NEAR(step.cross_entropy, loss, kExactTolerance);
}

// The softmax layer alone: its gradient with respect to its input features
// (what the backpropagation above starts from).
TEST(CrbmEquations, SoftmaxGradientWithRespectToFeaturesMatchesFiniteDifferences) {
  constexpr int kFeatures = 4, kColumns = 6, kClasses = 3;
  std::mt19937_64 g(kSeed + 4);
  SCOPED_TRACE("seed " + std::to_string(kSeed + 4));
  const MatrixD u = RandomMatrix(kClasses, kFeatures, g);
  const VectorD d = RandomMatrix(kClasses, 1, g);
  MatrixD features = RandomMatrix(kFeatures, kColumns, g);
  const std::vector<int> labels = {0, 1, 2, 2, 1, 0};
  MatrixD analytic;
  crbm::SoftmaxCrossEntropy<double>(u, d, features, labels, nullptr, nullptr, &analytic);
  for (Eigen::Index i = 0; i < features.size(); ++i) {
    const double saved = features.data()[i];
    features.data()[i] = saved + kStep;
    const double up = crbm::SoftmaxCrossEntropy<double>(u, d, features, labels);
    features.data()[i] = saved - kStep;
    const double down = crbm::SoftmaxCrossEntropy<double>(u, d, features, labels);
    features.data()[i] = saved;
    ExpectGradientNear(analytic.data()[i], (up - down) / (2 * kStep), "features[" + std::to_string(i) + "]");
  }
}

// Fit trains in float: the float equations agree with the double ones.
TEST(CrbmEquations, FloatAgreesWithDouble) {
  constexpr int kHidden = 20, kWidth = 12, kOrder = 10, kColumns = 30;
  std::mt19937_64 g(kSeed + 5);
  SCOPED_TRACE("seed " + std::to_string(kSeed + 5));
  const CrbmParameters<double> pd = RandomParameters(kHidden, kWidth, kOrder, g);
  CrbmParameters<float> pf;
  pf.weights = pd.weights.cast<float>();
  pf.autoregressive = pd.autoregressive.cast<float>();
  pf.past_to_hidden = pd.past_to_hidden.cast<float>();
  pf.hidden_bias = pd.hidden_bias.cast<float>();
  pf.visible_bias = pd.visible_bias.cast<float>();
  const MatrixD v = RandomMatrix(kWidth, kColumns, g);
  const MatrixD past = RandomMatrix(kWidth * kOrder, kColumns, g);
  const MatrixD hd = crbm::HiddenProbabilities<double>(pd, v, past);
  const Eigen::MatrixXf hf = crbm::HiddenProbabilities<float>(pf, v.cast<float>(), past.cast<float>());
  EXPECT_LT((hf.cast<double>() - hd).cwiseAbs().maxCoeff(), 1e-5);
  const VectorD fd = crbm::FreeEnergy<double>(pd, v, past);
  const Eigen::VectorXf ff = crbm::FreeEnergy<float>(pf, v.cast<float>(), past.cast<float>());
  EXPECT_LT(((ff.cast<double>() - fd).array() / fd.array().abs().max(1.0)).abs().maxCoeff(), 1e-5);
}

// --- The model -------------------------------------------------------------

// Three classes of 4-D sinusoids that differ in frequency only (random phase
// per dimension and sequence, Gaussian noise), scaled to about unit variance
// as normalised inputs are. A linear function of a window cannot tell them
// apart (each class has zero mean), so accuracy needs learned features.
std::vector<Sequence> Sinusoids(int per_class, int length, std::uint64_t seed) {
  constexpr double kFrequency[3] = {0.04, 0.08, 0.16};  // cycles per sample (10 Hz)
  constexpr int kWidth = 4;
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * M_PI);
  std::normal_distribution<double> noise(0.0, 0.2);
  std::vector<Sequence> out;
  for (int i = 0; i < per_class; ++i) {
    for (int c = 0; c < 3; ++c) {
      Sequence s;
      s.label = c;
      s.x.resize(length, kWidth);
      for (int d = 0; d < kWidth; ++d) {
        const double ph = phase(g);
        for (int t = 0; t < length; ++t)
          s.x(t, d) = static_cast<float>(std::sqrt(2.0) * std::sin(2.0 * M_PI * kFrequency[c] * t + ph) + noise(g));
      }
      out.push_back(std::move(s));
    }
  }
  return out;
}

CrbmOptions SmallOptions() {
  CrbmOptions o;
  o.order = 5;
  o.hidden_units = 32;
  o.learning_rate = 1e-2f;  // a few dozen minibatches an epoch here, thousands in the paper's data
  return o;
}

double Accuracy(const CrbmModel& model, const std::vector<Sequence>& set) {
  long right = 0, total = 0;
  for (const Sequence& s : set) {
    const Eigen::MatrixXf p = model.Predict(s.x);
    for (Eigen::Index t = 0; t < p.rows(); ++t) {
      Eigen::Index best = 0;
      p.row(t).maxCoeff(&best);
      right += best == s.label;
      ++total;
    }
  }
  return static_cast<double>(right) / static_cast<double>(total);
}

CrbmModel FitSmall(std::uint64_t seed = 3, int max_epochs = 60) {
  CrbmModel model(SmallOptions());
  FitOptions fit;
  fit.seed = seed;
  fit.max_epochs = max_epochs;
  const Status status = model.Fit(Sinusoids(30, 80, 11), Sinusoids(10, 80, 12), 3, fit);
  EXPECT_TRUE(status.ok()) << status;
  return model;
}

// A short fit separates the three frequencies sample by sample on held-out
// sequences (chance is 1/3), and CD lowers the reconstruction error.
TEST(CrbmModel, LearnsThreeSinusoidClassesWellAboveChance) {
  constexpr double kMinimumAccuracy = 0.7;  // chance is 1/3; about 0.8 is reached
  const CrbmModel model = FitSmall();
  const double accuracy = Accuracy(model, Sinusoids(20, 80, 13));
  EXPECT_GE(accuracy, kMinimumAccuracy);
  const CrbmTrainingLog& log = model.training_log();
  ASSERT_GE(log.epochs, 2);
  EXPECT_LT(log.reconstruction_error.back(), log.reconstruction_error.front());
  EXPECT_GE(log.best_epoch, 1);
  EXPECT_LE(log.best_epoch, log.epochs);
  EXPECT_EQ(model.classes(), 3);
  EXPECT_EQ(model.input_width(), 4);
  EXPECT_EQ(model.kind(), "crbm");
}

// Online Step gives exactly Predict's rows (the same arithmetic), two
// sequences stepped interleaved do not disturb each other, rows sum to 1.
TEST(CrbmModel, StepGivesExactlyThePredictRows) {
  const CrbmModel model = FitSmall(3, 5);
  const std::vector<Sequence> seqs = Sinusoids(1, 40, 21);
  const Eigen::MatrixXf a = model.Predict(seqs[0].x);
  const Eigen::MatrixXf b = model.Predict(seqs[1].x);
  ASSERT_EQ(a.rows(), 40);
  ASSERT_EQ(a.cols(), 3);
  std::unique_ptr<OnlineState> sa = model.Start();
  std::unique_ptr<OnlineState> sb = model.Start();
  for (Eigen::Index t = 0; t < 40; ++t) {
    const Eigen::VectorXf ra = model.Step(*sa, seqs[0].x.row(t).transpose());
    const Eigen::VectorXf rb = model.Step(*sb, seqs[1].x.row(t).transpose());
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(ra(c), a(t, c)) << "t " << t;
      EXPECT_EQ(rb(c), b(t, c)) << "t " << t;
    }
    EXPECT_NEAR(a.row(t).sum(), 1.0f, 1e-5f);
  }
}

// Predict is Eq. 4 then the softmax on each window, whose missing past (the
// first n samples) is padded with the sequence's first sample: the same
// windows Fit trains on, rebuilt here by hand and evaluated in one batch.
TEST(CrbmModel, PredictClassifiesWindowsPaddedWithTheFirstSample) {
  constexpr float kTolerance = 1e-5f;  // batched versus one-sample products
  const CrbmModel model = FitSmall(3, 5);
  const Eigen::MatrixXf x = Sinusoids(1, 12, 28)[1].x;  // 12 samples, order 5
  const int order = model.options().order, width = model.input_width();
  Eigen::MatrixXf visible = x.transpose();
  Eigen::MatrixXf past(order * width, x.rows());
  for (int t = 0; t < x.rows(); ++t)
    for (int k = 1; k <= order; ++k) past.block((k - 1) * width, t, width, 1) = x.row(std::max(t - k, 0)).transpose();
  Eigen::MatrixXf z = model.classifier_weights() * crbm::HiddenProbabilities<float>(model.parameters(), visible, past);
  z.colwise() += model.classifier_bias();
  const Eigen::MatrixXf predicted = model.Predict(x);
  for (int t = 0; t < x.rows(); ++t) {
    const Eigen::VectorXf e = (z.col(t).array() - z.col(t).maxCoeff()).exp().matrix();
    const Eigen::VectorXf softmax = e / e.sum();
    for (int c = 0; c < model.classes(); ++c) EXPECT_NEAR(predicted(t, c), softmax(c), kTolerance) << "t " << t;
  }
}

// Row t depends on samples 0..t only.
TEST(CrbmModel, PredictIsCausal) {
  const CrbmModel model = FitSmall(3, 5);
  Eigen::MatrixXf x = Sinusoids(1, 30, 22)[2].x;
  const Eigen::MatrixXf before = model.Predict(x);
  x.bottomRows(15).setConstant(5.0f);
  const Eigen::MatrixXf after = model.Predict(x);
  EXPECT_EQ(before.topRows(15), after.topRows(15));
  EXPECT_NE(before.bottomRows(15), after.bottomRows(15));
}

// Serialize -> Deserialize (into a model made with other options) predicts
// identically, and serialises to the same text.
TEST(CrbmModel, SaveLoadRoundTripPredictsIdentically) {
  const CrbmModel model = FitSmall(3, 5);
  const std::string text = model.Serialize();
  CrbmModel loaded;  // default order 10, 500 hidden: replaced by the file's
  ASSERT_TRUE(loaded.Deserialize(text).ok());
  EXPECT_EQ(loaded.options().order, 5);
  EXPECT_EQ(loaded.options().hidden_units, 32);
  EXPECT_EQ(loaded.classes(), 3);
  EXPECT_EQ(loaded.input_width(), 4);
  EXPECT_EQ(loaded.Serialize(), text);
  for (const Sequence& s : Sinusoids(1, 50, 23)) EXPECT_EQ(loaded.Predict(s.x), model.Predict(s.x));
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// A malformed model is DataLoss naming the member; the model is unchanged.
TEST(CrbmModel, DeserializeNamesTheMalformedMember) {
  const CrbmModel model = FitSmall(3, 2);
  const std::string text = model.Serialize();
  CrbmModel loaded(SmallOptions());
  ASSERT_TRUE(loaded.Deserialize(text).ok());
  const Eigen::MatrixXf x = Sinusoids(1, 20, 24)[0].x;
  const Eigen::MatrixXf expected = loaded.Predict(x);

  Status s = loaded.Deserialize(Replace(text, "\"W\":", "\"V\":"));
  EXPECT_EQ(s.code(), StatusCode::kDataLoss);
  EXPECT_EQ(s.message(), "crbm: member 'W' is missing (expected 32 x 4 numbers)");

  s = loaded.Deserialize(Replace(text, "\"hidden_units\":32", "\"hidden_units\":33"));
  EXPECT_EQ(s.code(), StatusCode::kDataLoss);
  EXPECT_EQ(s.message(), "crbm: member 'W' has 128 numbers (expected 33 x 4 numbers)");

  s = loaded.Deserialize(Replace(text, "\"classifier_bias\":[", "\"classifier_bias\":[\"x\","));
  EXPECT_EQ(s.code(), StatusCode::kDataLoss);
  EXPECT_EQ(s.message(), "crbm: member 'classifier_bias' has 4 numbers (expected 3 x 1 numbers)");

  s = loaded.Deserialize(Replace(text, "\"classifier_bias\":[", "\"classifier_bias\":[null,0,0],\"old\":["));
  EXPECT_EQ(s.code(), StatusCode::kDataLoss);
  EXPECT_EQ(s.message(), "crbm: member 'classifier_bias' has a value that is not a number (expected 3 x 1 numbers)");

  s = loaded.Deserialize(Replace(text, "\"order\":5", "\"order\":\"5\""));
  EXPECT_EQ(s.code(), StatusCode::kDataLoss);
  EXPECT_EQ(s.message(), "crbm: member 'order' is missing or not an integer >= 1");

  s = loaded.Deserialize(text.substr(0, text.size() / 2));
  EXPECT_EQ(s.code(), StatusCode::kDataLoss);
  EXPECT_EQ(s.message().rfind("crbm: model is not JSON: ", 0), 0u) << s.message();

  EXPECT_EQ(loaded.Predict(x), expected);
}

// Fit rejects bad input with InvalidArgument naming the set and sequence.
TEST(CrbmModel, FitRejectsBadInput) {
  CrbmModel model(SmallOptions());
  const FitOptions fit;
  std::vector<Sequence> good = Sinusoids(1, 10, 25);

  Status s = model.Fit({}, good, 3, fit);
  EXPECT_EQ(s, InvalidArgumentError("crbm: no training sequences"));

  std::vector<Sequence> bad = good;
  bad[1].x = Eigen::MatrixXf::Zero(10, 5);
  s = model.Fit(bad, good, 3, fit);
  EXPECT_EQ(s, InvalidArgumentError("crbm: train sequence 1 has 5 features, expected 4"));

  bad = good;
  bad[2].label = 3;
  s = model.Fit(good, bad, 3, fit);
  EXPECT_EQ(s, InvalidArgumentError("crbm: validation sequence 2 has label 3, outside [0, 3)"));

  bad = good;
  bad[0].x.resize(0, 4);
  s = model.Fit(good, bad, 3, fit);
  EXPECT_EQ(s, InvalidArgumentError("crbm: validation sequence 0 has no samples"));

  bad = good;
  bad[1].x(3, 2) = std::numeric_limits<float>::quiet_NaN();
  s = model.Fit(bad, good, 3, fit);
  EXPECT_EQ(s, InvalidArgumentError("crbm: train sequence 1 has a value that is not finite"));

  EXPECT_EQ(model.classes(), 0);  // still unfitted
}

// The same seed gives the same model; another seed another.
TEST(CrbmModel, FitIsDeterministicForASeed) {
  EXPECT_EQ(FitSmall(5, 3).Serialize(), FitSmall(5, 3).Serialize());
  EXPECT_NE(FitSmall(5, 3).Serialize(), FitSmall(6, 3).Serialize());
}

// on_epoch is called once per epoch, in order, with the stopping rule's
// numbers; early stopping ends `patience` epochs after the best one.
TEST(CrbmModel, ReportsEveryEpochAndStopsEarly) {
  CrbmOptions o = SmallOptions();
  o.patience = 2;
  CrbmModel model(o);
  std::vector<EpochReport> reports;
  FitOptions fit;
  fit.max_epochs = 60;
  fit.on_epoch = [&](const EpochReport& r) { reports.push_back(r); };
  ASSERT_TRUE(model.Fit(Sinusoids(4, 40, 26), Sinusoids(2, 40, 27), 3, fit).ok());
  const CrbmTrainingLog& log = model.training_log();
  ASSERT_EQ(static_cast<int>(reports.size()), log.epochs);
  for (std::size_t i = 0; i < reports.size(); ++i) {
    EXPECT_EQ(reports[i].epoch, static_cast<int>(i) + 1);
    EXPECT_EQ(reports[i].max_epochs, 60);
    EXPECT_DOUBLE_EQ(reports[i].validation_accuracy, 1.0 - log.validation_error[i]);
    EXPECT_DOUBLE_EQ(reports[i].loss, log.cross_entropy[i]);
    if (i > 0) {
      EXPECT_GE(reports[i].seconds, reports[i - 1].seconds);
    }
  }
  EXPECT_LT(log.epochs, 60);  // it did stop early
  EXPECT_EQ(log.epochs - log.best_epoch, 2);
  // The kept epoch is the best one on validation.
  for (double e : log.validation_error) EXPECT_GE(e, log.validation_error[log.best_epoch - 1]);
}

// Misuse is a ProgrammerError naming the values.
TEST(CrbmModel, MisuseThrows) {
  CrbmOptions bad = SmallOptions();
  bad.order = 0;
  EXPECT_THROW(CrbmModel{bad}, ProgrammerError);
  const CrbmModel unfitted(SmallOptions());
  EXPECT_THROW(unfitted.Predict(Eigen::MatrixXf::Zero(3, 4)), ProgrammerError);
  EXPECT_THROW(unfitted.Start(), ProgrammerError);
  const CrbmModel model = FitSmall(3, 1);
  EXPECT_THROW(model.Predict(Eigen::MatrixXf::Zero(3, 5)), ProgrammerError);
  struct Foreign : OnlineState {};
  Foreign foreign;
  EXPECT_THROW(model.Step(foreign, Eigen::VectorXf::Zero(4)), ProgrammerError);
  EXPECT_EQ(model.Predict(Eigen::MatrixXf::Zero(0, 4)).rows(), 0);
}

// MakeModel("crbm") builds this model with the paper's defaults.
TEST(CrbmModel, MadeByKind) {
  Result<std::unique_ptr<ActionModel>> made = MakeModel("crbm");
  ASSERT_TRUE(made.ok());
  EXPECT_EQ((*made)->kind(), "crbm");
  const auto* crbm = dynamic_cast<const CrbmModel*>(made->get());
  ASSERT_NE(crbm, nullptr);
  EXPECT_EQ(crbm->options().order, 10);
  EXPECT_EQ(crbm->options().hidden_units, 500);
}

}  // namespace
}  // namespace anchoring::learning

