// Classifier: one interface for the category attribute of a percept (paper
// §3.1: a category p_obj with its probability phi_obj), with two backends:
//   - DnnClassifier (dnn_classifier.h): an ImageNet network that the user
//     supplies, run with OpenCV DNN on the object's image crop, as the paper
//     ran CaffeNet;
//   - the built-in classifier (builtin_classifier.h): features of the cloud
//     and the crop, trained on the simulated kitchen; the default, since it
//     needs no download.
#ifndef ANCHORING_PERCEPTION_CLASSIFIER_H_
#define ANCHORING_PERCEPTION_CLASSIFIER_H_

#include <filesystem>
#include <string>
#include <vector>

#include "anchoring/core/frame.h"
#include "anchoring/core/percept.h"
#include "anchoring/core/status.h"

namespace anchoring::perception {

/// A read-only view of an RGB image (row-major, no padding).
struct CropView {
  int width = 0;
  int height = 0;
  const Rgb8* pixels = nullptr;
  bool empty() const { return width <= 0 || height <= 0 || pixels == nullptr; }
};

/// What a classifier may look at. Backends use what they need: a DNN only the
/// crop, the built-in one the geometry and the colour histogram too.
struct ClassifierInput {
  CropView crop;
  const Percept* percept = nullptr;                 // geometry; may be null for image-only backends
  const std::vector<float>* color_histogram = nullptr;
};

class Classifier {
 public:
  virtual ~Classifier() = default;
  /// Categories, most probable first (at most the backend's top_k), with
  /// probabilities in [0, 1] summing to at most 1. kInvalidArgument when the
  /// input lacks what the backend needs (e.g. an empty crop). Thread-safe.
  virtual Result<std::vector<CategoryScore>> Classify(const ClassifierInput& input) const = 0;
  /// "dnn:squeezenet.onnx", "builtin", ...
  virtual std::string name() const = 0;
};

/// Reads a label file as OpenCV's samples take one: one class per line, either
/// "n01440764 tench, Tinca tinca" (synset_words.txt: the WordNet id is dropped)
/// or a plain name. The category is the first name of the line, with spaces
/// turned into '_' ("coffee mug" -> "coffee_mug"), the spelling anchord uses.
/// Trailing empty lines are ignored. kNotFound when the file cannot be opened,
/// kInvalidArgument when it has no label or an empty line among labels.
Result<std::vector<std::string>> LoadLabels(const std::filesystem::path& path);

}  // namespace anchoring::perception

#endif  // ANCHORING_PERCEPTION_CLASSIFIER_H_
