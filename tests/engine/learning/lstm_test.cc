// Tests of the LSTM action classifier (Persson et al. 2017 §3.3.3, Eqs. 8-14).
#include "anchoring/learning/lstm.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace anchoring::learning {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Central differences in double: truncation ~eps^2, rounding ~1e-16/eps.
constexpr double kFiniteDifferenceStep = 1e-6;
constexpr double kGradientAbsoluteTolerance = 1e-8;
constexpr double kGradientRelativeTolerance = 1e-6;
// The float path (Eigen's rational sigmoid/tanh) against the double one.
constexpr double kFloatTolerance = 1e-4;

// A sequence of `length` samples of `width` features drawn from N(0, 1).
Sequence RandomSequence(int length, int width, int label, std::mt19937& random) {
  std::normal_distribution<float> normal(0.0f, 1.0f);
  Sequence s;
  s.x.resize(length, width);
  for (int t = 0; t < length; ++t)
    for (int d = 0; d < width; ++d) s.x(t, d) = normal(random);
  s.label = label;
  return s;
}

LstmParameters<double> RandomParameters(int inputs, int hidden, int classes, std::mt19937& random) {
  std::uniform_real_distribution<double> uniform(-0.8, 0.8);
  auto fill = [&](auto& m) {
    for (Eigen::Index k = 0; k < m.size(); ++k) m.data()[k] = uniform(random);
  };
  LstmParameters<double> p;
  p.w_x.resize(4 * hidden, inputs);
  p.w_h.resize(4 * hidden, hidden);
  p.b.resize(4 * hidden);
  p.w_z.resize(classes, hidden);
  p.b_z.resize(classes);
  fill(p.w_x);
  fill(p.w_h);
  fill(p.b);
  fill(p.w_z);
  fill(p.b_z);
  return p;
}

// The parameter blocks by name, to loop over them.
template <typename S, typename F>
void ForEachBlock(LstmParameters<S>& p, LstmParameters<S>& q, F f) {
  f("w_x", p.w_x.data(), q.w_x.data(), p.w_x.size());
  f("w_h", p.w_h.data(), q.w_h.data(), p.w_h.size());
  f("b", p.b.data(), q.b.data(), p.b.size());
  f("w_z", p.w_z.data(), q.w_z.data(), p.w_z.size());
  f("b_z", p.b_z.data(), q.b_z.data(), p.b_z.size());
}

// Three classes that differ only in their temporal pattern: feature 0 is a
// sine of random phase at 0.5, 1 or 2 Hz (sampled at 10 Hz), feature 1 is
// noise. A sine of uniform random phase has the same distribution of values
// at every sample whatever its frequency, so no memoryless classifier can
// beat chance by much; telling the classes apart needs the past samples.
std::vector<Sequence> SineActions(int per_class, std::uint32_t seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> phase(0.0, 2 * kPi);
  std::uniform_int_distribution<int> length(30, 45);
  std::normal_distribution<double> noise(0.0, 0.1);
  const double hertz[3] = {0.5, 1.0, 2.0};
  std::vector<Sequence> out;
  for (int k = 0; k < per_class; ++k)
    for (int label = 0; label < 3; ++label) {
      Sequence s;
      s.label = label;
      s.x.resize(length(random), 2);
      const double phi = phase(random);
      for (int t = 0; t < s.x.rows(); ++t) {
        s.x(t, 0) = static_cast<float>(std::sin(2 * kPi * hertz[label] * t / 10.0 + phi) + noise(random));
        s.x(t, 1) = static_cast<float>(noise(random) * 3.0);
      }
      out.push_back(std::move(s));
    }
  return out;
}

double Accuracy(const ActionModel& model, const std::vector<Sequence>& sequences) {
  long correct = 0, total = 0;
  for (const Sequence& s : sequences) {
    const Eigen::MatrixXf p = model.Predict(s.x);
    for (Eigen::Index t = 0; t < p.rows(); ++t) {
      Eigen::Index best = 0;
      p.row(t).maxCoeff(&best);
      correct += best == s.label;
      ++total;
    }
  }
  return static_cast<double>(correct) / static_cast<double>(total);
}

LstmOptions SmallOptions() {
  LstmOptions o;
  o.hidden = 16;
  o.batch_size = 16;
  return o;
}

// A small model fitted for a few epochs, shared by the tests that only need
// some fitted parameters.
LstmModel SmallFittedModel(int epochs = 3) {
  LstmModel model(SmallOptions());
  FitOptions fit;
  fit.seed = 7;
  fit.max_epochs = epochs;
  const Status status = model.Fit(SineActions(10, 1), SineActions(3, 2), 3, fit);
  EXPECT_TRUE(status.ok()) << status;
  return model;
}

// BPTT (Eqs. 8-14' backwards) equals central finite differences of the mean
// per-sample cross-entropy, for every entry of every parameter block, on a
// batch of two sequences of different lengths (so that the padding of the
// shorter one is exercised too).
TEST(LstmCrossEntropyTest, GradientMatchesFiniteDifferences) {
  std::mt19937 random(11);
  LstmParameters<double> p = RandomParameters(/*inputs=*/3, /*hidden=*/4, /*classes=*/3, random);
  const std::vector<Sequence> batch = {RandomSequence(/*length=*/5, 3, /*label=*/0, random),
                                       RandomSequence(/*length=*/3, 3, /*label=*/2, random)};
  LstmParameters<double> analytic;
  const double loss = LstmCrossEntropy(p, batch, &analytic);
  ASSERT_TRUE(std::isfinite(loss));
  ASSERT_GT(loss, 0.0);

  LstmParameters<double> probe = p;
  int checked = 0;
  ForEachBlock(probe, analytic, [&](const char* name, double* value, const double* gradient, Eigen::Index size) {
    ASSERT_GT(size, 0) << name;
    double block_norm = 0;
    for (Eigen::Index k = 0; k < size; ++k) {
      const double saved = value[k];
      value[k] = saved + kFiniteDifferenceStep;
      const double up = LstmCrossEntropy<double>(probe, batch, nullptr);
      value[k] = saved - kFiniteDifferenceStep;
      const double down = LstmCrossEntropy<double>(probe, batch, nullptr);
      value[k] = saved;
      const double numeric = (up - down) / (2 * kFiniteDifferenceStep);
      EXPECT_NEAR(gradient[k], numeric,
                  kGradientAbsoluteTolerance + kGradientRelativeTolerance * std::abs(numeric))
          << name << "[" << k << "]";
      block_norm += gradient[k] * gradient[k];
      ++checked;
    }
    EXPECT_GT(block_norm, 1e-12) << name << ": a zero gradient would pass trivially";
  });
  EXPECT_EQ(checked, 4 * 4 * 3 + 4 * 4 * 4 + 4 * 4 + 3 * 4 + 3);
}

// The loss of a padded batch is the sample-weighted mean of its sequences'
// losses: padding adds nothing.
TEST(LstmCrossEntropyTest, PaddingCarriesNoLoss) {
  std::mt19937 random(12);
  const LstmParameters<double> p = RandomParameters(3, 4, 3, random);
  const Sequence a = RandomSequence(7, 3, 1, random), b = RandomSequence(2, 3, 0, random);
  const double both = LstmCrossEntropy<double>(p, {a, b}, nullptr);
  const double alone_a = LstmCrossEntropy<double>(p, {a}, nullptr);
  const double alone_b = LstmCrossEntropy<double>(p, {b}, nullptr);
  EXPECT_NEAR(both, (7 * alone_a + 2 * alone_b) / 9, 1e-12);
}

// The float instantiation (the one Fit uses, with Eigen's float sigmoid and
// tanh) agrees with the double one.
TEST(LstmCrossEntropyTest, FloatAgreesWithDouble) {
  std::mt19937 random(13);
  const LstmParameters<double> pd = RandomParameters(3, 5, 4, random);
  LstmParameters<float> pf;
  pf.w_x = pd.w_x.cast<float>();
  pf.w_h = pd.w_h.cast<float>();
  pf.b = pd.b.cast<float>();
  pf.w_z = pd.w_z.cast<float>();
  pf.b_z = pd.b_z.cast<float>();
  const std::vector<Sequence> batch = {RandomSequence(20, 3, 3, random), RandomSequence(9, 3, 1, random)};
  LstmParameters<double> gd;
  LstmParameters<float> gf;
  const double ld = LstmCrossEntropy(pd, batch, &gd);
  const float lf = LstmCrossEntropy(pf, batch, &gf);
  EXPECT_NEAR(lf, ld, kFloatTolerance * std::abs(ld));
  EXPECT_LT((gf.w_x.cast<double>() - gd.w_x).norm(), kFloatTolerance * (1 + gd.w_x.norm()));
  EXPECT_LT((gf.w_h.cast<double>() - gd.w_h).norm(), kFloatTolerance * (1 + gd.w_h.norm()));
  EXPECT_LT((gf.b.cast<double>() - gd.b).norm(), kFloatTolerance * (1 + gd.b.norm()));
  EXPECT_LT((gf.w_z.cast<double>() - gd.w_z).norm(), kFloatTolerance * (1 + gd.w_z.norm()));
  EXPECT_LT((gf.b_z.cast<double>() - gd.b_z).norm(), kFloatTolerance * (1 + gd.b_z.norm()));
}

// Online Step gives exactly (bit for bit) the rows of Predict, and the rows
// are probabilities.
TEST(LstmModelTest, PredictRowsEqualStepOutputs) {
  const LstmModel model = SmallFittedModel();
  const std::vector<Sequence> data = SineActions(2, 5);
  for (const Sequence& s : data) {
    const Eigen::MatrixXf predicted = model.Predict(s.x);
    ASSERT_EQ(predicted.rows(), s.x.rows());
    ASSERT_EQ(predicted.cols(), 3);
    std::unique_ptr<OnlineState> state = model.Start();
    for (Eigen::Index t = 0; t < s.x.rows(); ++t) {
      const Eigen::VectorXf step = model.Step(*state, s.x.row(t).transpose());
      ASSERT_EQ(step.size(), 3);
      for (int c = 0; c < 3; ++c) EXPECT_EQ(step(c), predicted(t, c)) << "t " << t << " class " << c;
      EXPECT_NEAR(step.sum(), 1.0f, 1e-6f);
      EXPECT_GE(step.minCoeff(), 0.0f);
    }
  }
}

// Predict is causal: a row does not change when later samples change.
TEST(LstmModelTest, PredictIsCausal) {
  const LstmModel model = SmallFittedModel();
  Sequence s = SineActions(1, 6)[0];
  const Eigen::MatrixXf before = model.Predict(s.x);
  s.x.bottomRows(5).setConstant(3.0f);
  const Eigen::MatrixXf after = model.Predict(s.x);
  const Eigen::Index kept = s.x.rows() - 5;
  EXPECT_EQ(before.topRows(kept), after.topRows(kept));
  EXPECT_NE(before.bottomRows(5), after.bottomRows(5));
}

// The batched forward pass of training and the online Step compute the same
// network: the mean of -log Predict(label) is the training loss.
TEST(LstmModelTest, TrainingLossMatchesPredict) {
  const LstmModel model = SmallFittedModel();
  const std::vector<Sequence> data = SineActions(3, 8);
  double sum = 0;
  long samples = 0;
  for (const Sequence& s : data) {
    const Eigen::MatrixXf p = model.Predict(s.x);
    for (Eigen::Index t = 0; t < p.rows(); ++t) sum -= std::log(static_cast<double>(p(t, s.label)));
    samples += s.x.rows();
  }
  const double loss = LstmCrossEntropy<float>(model.parameters(), data, nullptr);
  EXPECT_NEAR(loss, sum / samples, 1e-4 * loss);
}

// Serialize -> Deserialize gives a model that predicts identically and
// serialises to the same text.
TEST(LstmModelTest, SerializeRoundTrip) {
  const LstmModel model = SmallFittedModel();
  const std::string text = model.Serialize();
  LstmModel loaded;
  ASSERT_TRUE(loaded.Deserialize(text).ok());
  EXPECT_EQ(loaded.kind(), "lstm");
  EXPECT_EQ(loaded.classes(), 3);
  EXPECT_EQ(loaded.input_width(), 2);
  EXPECT_EQ(loaded.options().hidden, 16);
  EXPECT_EQ(loaded.Serialize(), text);
  for (const Sequence& s : SineActions(2, 9)) EXPECT_EQ(loaded.Predict(s.x), model.Predict(s.x));
}

// Malformed text is DataLoss naming the member, and leaves the model as it was.
TEST(LstmModelTest, DeserializeRejectsMalformedModels) {
  const LstmModel fitted = SmallFittedModel();
  const std::string good = fitted.Serialize();
  LstmModel model;
  ASSERT_TRUE(model.Deserialize(good).ok());
  const Sequence probe = SineActions(1, 10)[0];
  const Eigen::MatrixXf before = model.Predict(probe.x);

  auto replaced = [&good](const std::string& from, const std::string& to) {
    std::string s = good;
    const std::size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  Status status = model.Deserialize("{\"hidden\": 16,");
  EXPECT_EQ(status.code(), StatusCode::kDataLoss);
  EXPECT_NE(status.message().find("not JSON"), std::string::npos) << status;

  status = model.Deserialize("[1, 2]");
  EXPECT_EQ(status.code(), StatusCode::kDataLoss);

  status = model.Deserialize(replaced("\"w_h\"", "\"w_hx\""));
  EXPECT_EQ(status.code(), StatusCode::kDataLoss);
  EXPECT_EQ(status.message(),
            "lstm: member 'w_h' is missing or not a 64 x 16 array of rows of finite numbers");

  status = model.Deserialize(replaced("\"hidden\":16", "\"hidden\":15"));
  EXPECT_EQ(status.code(), StatusCode::kDataLoss);
  EXPECT_EQ(status.message(), "lstm: member 'w_x' is missing or not a 60 x 2 array of rows of finite numbers");

  status = model.Deserialize(replaced("\"classes\":3", "\"classes\":\"3\""));
  EXPECT_EQ(status.message(), "lstm: member 'classes' is missing or not a positive integer");

  status = model.Deserialize(replaced("\"b_z\":[", "\"b_z\":[\"x\","));
  EXPECT_EQ(status.message(), "lstm: member 'b_z' is missing or not an array of 3 finite numbers");

  status = model.Deserialize(replaced("\"gates\":\"i,o,f,g\"", "\"gates\":\"i,f,g,o\""));
  EXPECT_EQ(status.message(), "lstm: member 'gates' is missing or not \"i,o,f,g\"");

  EXPECT_EQ(model.Predict(probe.x), before);
}

// On sequences that only their temporal pattern tells apart (a memoryless
// classifier is near chance, checked here), a short fit classifies most
// samples correctly on held-out sequences.
TEST(LstmModelTest, LearnsTemporalPatterns) {
  const std::vector<Sequence> train = SineActions(60, 21), validation = SineActions(8, 22),
                              test = SineActions(10, 23);

  // The best memoryless classifier on feature 0 (binned), fitted on train:
  // near chance (1/3) on test.
  constexpr int kBins = 20;
  auto bin = [](float v) { return std::clamp(static_cast<int>((v + 1.5f) / 3.0f * kBins), 0, kBins - 1); };
  Eigen::MatrixXd counts = Eigen::MatrixXd::Zero(kBins, 3);
  for (const Sequence& s : train)
    for (Eigen::Index t = 0; t < s.x.rows(); ++t) counts(bin(s.x(t, 0)), s.label) += 1;
  long memoryless_correct = 0, total = 0;
  for (const Sequence& s : test)
    for (Eigen::Index t = 0; t < s.x.rows(); ++t) {
      Eigen::Index best = 0;
      counts.row(bin(s.x(t, 0))).maxCoeff(&best);
      memoryless_correct += best == s.label;
      ++total;
    }
  const double memoryless = static_cast<double>(memoryless_correct) / static_cast<double>(total);
  EXPECT_LT(memoryless, 0.45);

  LstmModel model(SmallOptions());
  FitOptions fit;
  fit.seed = 3;
  fit.max_epochs = 30;
  ASSERT_TRUE(model.Fit(train, validation, 3, fit).ok());
  const double accuracy = Accuracy(model, test);
  std::printf("memoryless %.3f, lstm %.3f per sample\n", memoryless, accuracy);
  EXPECT_GT(accuracy, 0.9);
}

// Fit reports every epoch in order, stops early without losing the best
// epoch's parameters, and the loss falls.
TEST(LstmModelTest, ReportsEpochsAndKeepsTheBestParameters) {
  LstmOptions options = SmallOptions();
  options.patience = 3;
  LstmModel model(options);
  const std::vector<Sequence> validation = SineActions(4, 32);
  std::vector<EpochReport> reports;
  FitOptions fit;
  fit.seed = 4;
  fit.max_epochs = 200;
  fit.on_epoch = [&reports](const EpochReport& r) { reports.push_back(r); };
  ASSERT_TRUE(model.Fit(SineActions(12, 31), validation, 3, fit).ok());
  ASSERT_FALSE(reports.empty());
  ASSERT_LT(reports.size(), 200u) << "early stopping never stopped";
  double best = 0;
  for (std::size_t k = 0; k < reports.size(); ++k) {
    EXPECT_EQ(reports[k].epoch, static_cast<int>(k) + 1);
    EXPECT_EQ(reports[k].max_epochs, 200);
    EXPECT_TRUE(std::isfinite(reports[k].loss));
    EXPECT_GE(reports[k].validation_accuracy, 0.0);
    EXPECT_LE(reports[k].validation_accuracy, 1.0);
    if (k > 0) {
      EXPECT_GE(reports[k].seconds, reports[k - 1].seconds);
    }
    best = std::max(best, reports[k].validation_accuracy);
  }
  EXPECT_LT(reports.back().loss, reports.front().loss);
  // Fit stopped because the last `patience` epochs did not improve on an
  // earlier best one.
  std::size_t first_best = 0;
  while (reports[first_best].validation_accuracy < best) ++first_best;
  EXPECT_EQ(first_best, reports.size() - 1 - 3);
  // The kept parameters are the best epoch's (Fit's batched forward and
  // Predict may round differently, so allow one sample's difference).
  long samples = 0;
  for (const Sequence& s : validation) samples += s.x.rows();
  EXPECT_NEAR(Accuracy(model, validation), best, 1.0 / samples + 1e-12);
}

// A fit depends on the seed only.
TEST(LstmModelTest, DeterministicForASeed) {
  const std::vector<Sequence> train = SineActions(5, 41), validation = SineActions(2, 42);
  auto fitted = [&](std::uint64_t seed) {
    LstmModel model(SmallOptions());
    FitOptions fit;
    fit.seed = seed;
    fit.max_epochs = 3;
    EXPECT_TRUE(model.Fit(train, validation, 3, fit).ok());
    return model.Serialize();
  };
  const std::string a = fitted(5);
  EXPECT_EQ(fitted(5), a);
  EXPECT_NE(fitted(6), a);
}

TEST(LstmModelTest, FitRejectsBadData) {
  LstmModel model(SmallOptions());
  const FitOptions fit;
  const std::vector<Sequence> good = SineActions(1, 51);

  Status status = model.Fit({}, good, 3, fit);
  EXPECT_EQ(status, InvalidArgumentError("lstm: no training sequences"));

  std::vector<Sequence> bad = good;
  bad[1].x.resize(0, 2);
  EXPECT_EQ(model.Fit(bad, good, 3, fit), InvalidArgumentError("lstm: train[1] has no samples"));

  bad = good;
  bad[2].x = Eigen::MatrixXf::Zero(4, 3);
  EXPECT_EQ(model.Fit(good, bad, 3, fit), InvalidArgumentError("lstm: validation[2] has 3 features, expected 2"));

  bad = good;
  bad[0].label = 3;
  EXPECT_EQ(model.Fit(bad, good, 3, fit), InvalidArgumentError("lstm: train[0] has label 3 outside [0, 3)"));

  bad = good;
  bad[1].x(0, 0) = std::nanf("");
  EXPECT_EQ(model.Fit(bad, good, 3, fit), InvalidArgumentError("lstm: train[1] has a value that is not finite"));

  EXPECT_FALSE(model.fitted());
  EXPECT_EQ(model.classes(), 0);
  EXPECT_EQ(model.input_width(), 0);
}

TEST(LstmModelTest, ProgrammerErrorsThrow) {
  LstmOptions bad;
  bad.hidden = 0;
  EXPECT_THROW({ LstmModel m(bad); }, ProgrammerError);

  const LstmModel unfitted;
  EXPECT_THROW(unfitted.Predict(Eigen::MatrixXf::Zero(3, 2)), ProgrammerError);
  EXPECT_THROW(unfitted.Start(), ProgrammerError);

  const LstmModel model = SmallFittedModel(1);
  EXPECT_THROW(model.Predict(Eigen::MatrixXf::Zero(3, 5)), ProgrammerError);
  std::unique_ptr<OnlineState> state = model.Start();
  EXPECT_THROW(model.Step(*state, Eigen::VectorXf::Zero(3)), ProgrammerError);
  struct OtherState : OnlineState {};
  OtherState other;
  EXPECT_THROW(model.Step(other, Eigen::VectorXf::Zero(2)), ProgrammerError);

  LstmModel fresh(SmallOptions());
  FitOptions zero_epochs;
  zero_epochs.max_epochs = 0;
  EXPECT_THROW((void)fresh.Fit(SineActions(1, 1), {}, 3, zero_epochs), ProgrammerError);
}

}  // namespace
}  // namespace anchoring::learning
