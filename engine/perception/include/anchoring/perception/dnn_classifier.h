// DnnClassifier: an ImageNet-style network run by OpenCV DNN on a percept's
// image crop (paper §3.1, which ran Krizhevsky et al.'s 1K ILSVRC-2012 model
// in Caffe). Reads Caffe (prototxt + caffemodel) and ONNX models. Neither a
// model nor a label list ships with anchord: the user supplies both.
//
// Pre-processing follows cv::dnn::blobFromImage: optional centre crop to the
// input's aspect ratio, resize to input_width x input_height, subtract `mean`
// (in the blob's channel order), multiply by `scale`, and swap R and B when
// the network expects RGB. Outputs that are not probabilities (they do not sum
// to 1) are passed through a softmax.
// Thread-safe: forward passes are serialised by a mutex.
#ifndef ANCHORING_PERCEPTION_DNN_CLASSIFIER_H_
#define ANCHORING_PERCEPTION_DNN_CLASSIFIER_H_

#include <array>
#include <filesystem>
#include <memory>
#include <string>

#include "anchoring/perception/classifier.h"

namespace anchoring::perception {

struct DnnClassifierOptions {
  std::filesystem::path model;    // .onnx, or .caffemodel with `config`
  std::filesystem::path config;   // .prototxt for Caffe; empty for ONNX
  std::filesystem::path labels;   // one class per line (see LoadLabels)
  int input_width = 224;
  int input_height = 224;
  std::array<double, 3> mean = {104.0, 117.0, 123.0};  // CaffeNet's BGR means
  double scale = 1.0;
  bool swap_rb = false;           // true for networks trained on RGB (most ONNX models)
  bool center_crop = false;
  int top_k = 5;
};

/// Loads the network and its labels. kNotFound when a file is missing,
/// kInvalidArgument when OpenCV cannot read the model or the label count does
/// not match the network's output size (checked with one dry run).
Result<std::unique_ptr<Classifier>> LoadDnnClassifier(const DnnClassifierOptions& options);

}  // namespace anchoring::perception

#endif  // ANCHORING_PERCEPTION_DNN_CLASSIFIER_H_
