#include "anchoring/perception/builtin_classifier.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <random>

namespace anchoring::perception {
namespace {

// Three categories of boxes that differ in size and colour, with noise.
std::vector<BuiltinTrainingSample> Samples(int per_category, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  const Eigen::Vector3f sizes[] = {{0.08f, 0.08f, 0.10f}, {0.06f, 0.06f, 0.25f}, {0.30f, 0.04f, 0.02f}};
  std::vector<BuiltinTrainingSample> out;
  for (int c = 0; c < 3; ++c) {
    for (int i = 0; i < per_category; ++i) {
      Percept p;
      p.box.extents = sizes[c] + Eigen::Vector3f(noise(rng), noise(rng), noise(rng));
      std::vector<float> histogram(4, 0.0f);
      histogram[c] = 0.8f + noise(rng);
      histogram[3] = 0.2f;
      out.push_back({BuiltinFeatures(p, histogram), c});
    }
  }
  return out;
}

const std::vector<std::string> kCategories = {"coffee_mug", "beer_bottle", "wooden_spoon"};

// Well-separated categories are learned; the report says so.
TEST(BuiltinClassifierTest, LearnsSeparableCategories) {
  BuiltinTrainReport report;
  Result<BuiltinModel> model = TrainBuiltinModel(Samples(50, 1), kCategories, BuiltinTrainOptions{}, &report);
  ASSERT_TRUE(model.ok()) << model.status();
  EXPECT_EQ(report.train_samples + report.validation_samples, 150u);
  EXPECT_GT(report.validation_accuracy, 0.95);
  int right = 0;
  const auto test = Samples(30, 2);
  for (const auto& s : test) {
    Eigen::Index best;
    PredictBuiltin(*model, s.features).maxCoeff(&best);
    right += best == s.label;
  }
  EXPECT_GT(right, 0.95 * test.size());
}

// Two categories of the same size and colour that differ only in how high
// they float over the table: a skin-coloured bare forearm's fragment, 30 cm
// up, and a wooden spoon of its size lying on the table or carried low. The
// bottom's height is a feature, so they are told apart.
TEST(BuiltinClassifierTest, TellsApartByTheHeightOverTheTable) {
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  auto sample = [&](int c) {
    Percept p;
    p.box.extents = Eigen::Vector3f(0.25f, 0.05f, 0.05f) + Eigen::Vector3f(noise(rng), noise(rng), noise(rng));
    p.box.bottom = c == 0 ? std::max(0.0f, 0.04f + 3 * noise(rng)) : 0.30f + 5 * noise(rng);
    const std::vector<float> histogram = {0.7f + noise(rng), 0.3f, 0.0f, 0.0f};
    return BuiltinTrainingSample{BuiltinFeatures(p, histogram), c};
  };
  std::vector<BuiltinTrainingSample> train, test;
  for (int i = 0; i < 100; ++i) train.push_back(sample(i % 2));
  for (int i = 0; i < 40; ++i) test.push_back(sample(i % 2));
  Result<BuiltinModel> model = TrainBuiltinModel(train, {"wooden_spoon", "hand"}, BuiltinTrainOptions{});
  ASSERT_TRUE(model.ok()) << model.status();
  int right = 0;
  for (const auto& s : test) {
    Eigen::Index best;
    PredictBuiltin(*model, s.features).maxCoeff(&best);
    right += best == s.label;
  }
  EXPECT_GE(right, 38);
}

// Temperature scaling never makes the validation likelihood worse.
TEST(BuiltinClassifierTest, TemperatureScalingDoesNotHurtCalibration) {
  BuiltinTrainReport report;
  ASSERT_TRUE(TrainBuiltinModel(Samples(40, 3), kCategories, BuiltinTrainOptions{}, &report).ok());
  EXPECT_LE(report.validation_nll_after, report.validation_nll_before + 1e-9);
  EXPECT_GT(report.temperature, 0.0f);
}

// A saved and loaded model gives identical predictions.
TEST(BuiltinClassifierTest, SaveLoadRoundTrip) {
  Result<BuiltinModel> model = TrainBuiltinModel(Samples(20, 4), kCategories, BuiltinTrainOptions{});
  ASSERT_TRUE(model.ok());
  const auto path = std::filesystem::temp_directory_path() / ("builtin_" + std::to_string(::getpid()) + ".json");
  ASSERT_TRUE(SaveBuiltinModel(*model, path).ok());
  Result<BuiltinModel> loaded = LoadBuiltinModel(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  for (const auto& s : Samples(5, 5)) EXPECT_EQ(PredictBuiltin(*model, s.features), PredictBuiltin(*loaded, s.features));
  EXPECT_EQ(LoadBuiltinModel("/nonexistent.json").status().code(), StatusCode::kNotFound);
}

TEST(BuiltinClassifierTest, ClassifyNeedsGeometryAndColour) {
  Result<BuiltinModel> model = TrainBuiltinModel(Samples(20, 6), kCategories, BuiltinTrainOptions{});
  ASSERT_TRUE(model.ok());
  BuiltinClassifier classifier(*model);
  EXPECT_EQ(classifier.Classify({}).status().code(), StatusCode::kInvalidArgument);
  Percept p;
  p.box.extents = Eigen::Vector3f(0.06f, 0.06f, 0.25f);
  const std::vector<float> histogram = {0.0f, 0.8f, 0.0f, 0.2f};
  Result<std::vector<CategoryScore>> r = classifier.Classify({CropView{}, &p, &histogram});
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->front().category, "beer_bottle");
  const std::vector<float> wrong(7, 0.0f);
  EXPECT_EQ(classifier.Classify({CropView{}, &p, &wrong}).status().code(), StatusCode::kInvalidArgument);
}

TEST(BuiltinClassifierTest, BadTrainingInputIsRejected) {
  EXPECT_EQ(TrainBuiltinModel({}, kCategories, {}).status().code(), StatusCode::kInvalidArgument);
  auto samples = Samples(3, 7);
  samples[0].label = 9;
  EXPECT_EQ(TrainBuiltinModel(samples, kCategories, {}).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace anchoring::perception
