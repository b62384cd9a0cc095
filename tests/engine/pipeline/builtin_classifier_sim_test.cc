// The built-in classifier on simulated clusters it has never seen (other
// scenario seeds than its training data): top-1 accuracy per category and the
// confusion matrix, printed; overall >= 90% (issue 4).
#include <gtest/gtest.h>

#include <iomanip>
#include <iostream>

#include "anchoring/pipeline/classifier_training.h"

namespace anchoring::pipeline {
namespace {

constexpr double kMinAccuracy = 0.90;

TEST(BuiltinClassifierSimTest, ClassifiesUnseenSimulatedClusters) {
  ClassifierDataOptions train_options;
  train_options.scenarios = 40;
  train_options.frames_per_scenario = 5;
  Result<ClassifierData> train = SimulatedClassifierData(train_options);
  ASSERT_TRUE(train.ok()) << train.status();
  ClassifierDataOptions test_options = train_options;
  test_options.scenarios = 20;
  test_options.first_seed = 5000;  // scenes the model never saw
  Result<ClassifierData> test = SimulatedClassifierData(test_options);
  ASSERT_TRUE(test.ok()) << test.status();

  perception::BuiltinTrainReport report;
  Result<perception::BuiltinModel> model =
      perception::TrainBuiltinModel(train->samples, train->categories, {}, &report);
  ASSERT_TRUE(model.ok()) << model.status();
  std::cout << "trained on " << train->samples.size() << " clusters; validation accuracy "
            << report.validation_accuracy << ", temperature " << report.temperature << "\n";

  const std::size_t k = train->categories.size();
  std::vector<std::vector<int>> confusion(k, std::vector<int>(k, 0));
  int right = 0;
  double confidence_sum = 0;
  for (const auto& s : test->samples) {
    const Eigen::VectorXf p = perception::PredictBuiltin(*model, s.features);
    Eigen::Index best;
    confidence_sum += p.maxCoeff(&best);
    ++confusion[s.label][best];
    right += best == s.label;
  }
  const double accuracy = static_cast<double>(right) / test->samples.size();
  std::cout << "test clusters " << test->samples.size() << ", top-1 accuracy " << accuracy
            << ", mean top-1 probability " << confidence_sum / test->samples.size() << "\n"
            << "confusion (rows: truth, columns: predicted):\n";
  for (std::size_t i = 0; i < k; ++i) {
    int n = 0;
    for (int c : confusion[i]) n += c;
    std::cout << std::setw(14) << train->categories[i] << " ";
    for (int c : confusion[i]) std::cout << std::setw(4) << c;
    std::cout << "   " << (n ? 100.0 * confusion[i][i] / n : 0.0) << "% of " << n << "\n";
  }
  EXPECT_GE(accuracy, kMinAccuracy);
}

}  // namespace
}  // namespace anchoring::pipeline
