// The built-in classifier: the default category attribute, which needs no
// download. A multinomial logistic regression (softmax) over features of the
// percept's cloud and colour, trained on clusters that the real segmentation
// chain cut out of simulated kitchen frames, with a temperature fitted on
// held-out clusters so that its probabilities are calibrated (Guo et al. 2017,
// "On calibration of modern neural networks", temperature scaling).
//
// Features (BuiltinFeatures): the oriented box's height, its larger and
// smaller horizontal extents, log volume, height / larger extent, smaller /
// larger extent, the height of its bottom above the table (0 when it rests on
// it; a white sleeve's fragment 30-45 cm up was read as a white soup bowl
// without it), and the colour histogram's bins as they are.
// Training is pure (no I/O); saving and loading are the model file's
// (JSON, with a version). Classify() is const and thread-safe.
#ifndef ANCHORING_PERCEPTION_BUILTIN_CLASSIFIER_H_
#define ANCHORING_PERCEPTION_BUILTIN_CLASSIFIER_H_

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "anchoring/perception/classifier.h"

namespace anchoring::perception {

/// The feature vector of one percept (see the file comment).
std::vector<float> BuiltinFeatures(const Percept& percept, const std::vector<float>& color_histogram);

struct BuiltinModel {
  static constexpr int kVersion = 2;  // 2: the box bottom's height above the table
  std::vector<std::string> categories;
  Eigen::VectorXf mean, scale;  // feature standardisation, fitted on the training set
  Eigen::MatrixXf weights;      // categories x (features + 1); the last column is the bias
  float temperature = 1.0f;     // logits are divided by it
};

struct BuiltinTrainingSample {
  std::vector<float> features;
  int label = 0;  // index into the categories
};

struct BuiltinTrainOptions {
  int iterations = 600;        // full-batch Adam steps
  float learning_rate = 0.05f;
  float l2 = 1e-3f;            // weight decay on the weights (not the bias)
  std::uint64_t seed = 1;      // for the train/validation split
  float validation_fraction = 0.2f;
};

struct BuiltinTrainReport {
  std::size_t train_samples = 0, validation_samples = 0;
  double train_accuracy = 0, validation_accuracy = 0;
  double validation_nll_before = 0, validation_nll_after = 0;  // per sample, before and after temperature scaling
  float temperature = 1.0f;
};

/// Fits the model. kInvalidArgument when there are no samples, a label is out
/// of range, or feature lengths differ.
Result<BuiltinModel> TrainBuiltinModel(const std::vector<BuiltinTrainingSample>& samples,
                                       const std::vector<std::string>& categories, const BuiltinTrainOptions& options,
                                       BuiltinTrainReport* report = nullptr);

/// Class probabilities for one feature vector (length checked by the caller).
Eigen::VectorXf PredictBuiltin(const BuiltinModel& model, const std::vector<float>& features);

Status SaveBuiltinModel(const BuiltinModel& model, const std::filesystem::path& path);
/// kNotFound for a missing file; kInvalidArgument for another version or a malformed file.
Result<BuiltinModel> LoadBuiltinModel(const std::filesystem::path& path);

class BuiltinClassifier final : public Classifier {
 public:
  explicit BuiltinClassifier(BuiltinModel model, int top_k = 3);
  /// Needs input.percept and input.color_histogram; kInvalidArgument otherwise.
  Result<std::vector<CategoryScore>> Classify(const ClassifierInput& input) const override;
  std::string name() const override { return "builtin"; }
  const BuiltinModel& model() const { return model_; }

 private:
  BuiltinModel model_;
  int top_k_;
};

}  // namespace anchoring::perception

#endif  // ANCHORING_PERCEPTION_BUILTIN_CLASSIFIER_H_
