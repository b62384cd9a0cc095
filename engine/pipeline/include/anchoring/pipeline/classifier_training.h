// Training data and the default model for the built-in classifier, from the
// simulated kitchen through the real segmentation chain: each cluster that
// perception cuts out of a simulated frame is labelled with the category of
// the ground-truth object most of its pixels belong to (the hand and arm are
// category "hand"), and its features are what the classifier will see live.
// This is here, in pipeline, because it joins sim and perception.
#ifndef ANCHORING_PIPELINE_CLASSIFIER_TRAINING_H_
#define ANCHORING_PIPELINE_CLASSIFIER_TRAINING_H_

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "anchoring/perception/builtin_classifier.h"
#include "anchoring/perception/segmenter.h"

namespace anchoring::pipeline {

struct ClassifierDataOptions {
  int scenarios = 40;           // scenarios, cycling through the five actions, seeds first_seed, first_seed + 1, ...
  std::uint64_t first_seed = 1000;
  int frames_per_scenario = 5;  // spread over each scenario
  float min_purity = 0.8f;      // a cluster is a sample when this share of its pixels is one object
  perception::SegmenterOptions segmenter;
};

struct ClassifierData {
  std::vector<std::string> categories;  // sim::Categories() and "hand"
  std::vector<perception::BuiltinTrainingSample> samples;
};

/// Renders, segments and labels. Pure but for the time it takes (about 20 ms a frame).
Result<ClassifierData> SimulatedClassifierData(const ClassifierDataOptions& options);

/// The default built-in classifier: loaded from `path` when it holds a model
/// of this version, else trained on SimulatedClassifierData() and saved there
/// (about half a minute on the reference machine; logged).
Result<std::shared_ptr<const perception::BuiltinClassifier>> LoadOrTrainBuiltinClassifier(
    const std::filesystem::path& path, const perception::SegmenterOptions& segmenter);

}  // namespace anchoring::pipeline

#endif  // ANCHORING_PIPELINE_CLASSIFIER_TRAINING_H_
