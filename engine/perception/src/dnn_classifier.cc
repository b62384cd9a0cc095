// OpenCV DNN is included here only.
#include "anchoring/perception/dnn_classifier.h"

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <numeric>

namespace anchoring::perception {

namespace {

class DnnClassifier final : public Classifier {
 public:
  DnnClassifier(cv::dnn::Net net, std::vector<std::string> labels, DnnClassifierOptions options)
      : net_(std::move(net)), labels_(std::move(labels)), options_(std::move(options)) {}

  // Runs the network on a BGR image; returns its output as probabilities.
  Result<std::vector<float>> Forward(const cv::Mat& bgr) const {
    try {
      const cv::Mat blob = cv::dnn::blobFromImage(
          bgr, options_.scale, cv::Size(options_.input_width, options_.input_height),
          cv::Scalar(options_.mean[0], options_.mean[1], options_.mean[2]), options_.swap_rb, options_.center_crop);
      cv::Mat out;
      {
        std::lock_guard lock(mutex_);
        net_.setInput(blob);
        out = net_.forward().clone();
      }
      out = out.reshape(1, 1);
      std::vector<float> p(out.begin<float>(), out.end<float>());
      const float sum = std::accumulate(p.begin(), p.end(), 0.0f);
      const bool probabilities =
          std::fabs(sum - 1.0f) < 1e-3f && std::all_of(p.begin(), p.end(), [](float x) { return x >= 0 && x <= 1; });
      if (!probabilities) {  // logits: softmax them
        const float top = *std::max_element(p.begin(), p.end());
        float total = 0;
        for (float& x : p) total += (x = std::exp(x - top));
        for (float& x : p) x /= total;
      }
      return p;
    } catch (const cv::Exception& e) {
      return InternalError(std::string("OpenCV DNN failed: ") + e.what());
    }
  }

  Result<std::vector<CategoryScore>> Classify(const ClassifierInput& input) const override {
    if (input.crop.empty()) return InvalidArgumentError("the DNN classifier needs an image crop");
    // Our crops are RGB; OpenCV, and the mean and swap_rb conventions, are BGR.
    cv::Mat rgb(input.crop.height, input.crop.width, CV_8UC3, const_cast<Rgb8*>(input.crop.pixels));
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    ANCHORING_ASSIGN_OR_RETURN(std::vector<float> p, Forward(bgr));
    std::vector<int> order(p.size());
    std::iota(order.begin(), order.end(), 0);
    const int k = std::min<int>(options_.top_k, static_cast<int>(p.size()));
    std::partial_sort(order.begin(), order.begin() + k, order.end(), [&](int a, int b) { return p[a] > p[b]; });
    std::vector<CategoryScore> scores;
    for (int i = 0; i < k; ++i) scores.push_back({labels_[order[i]], p[order[i]]});
    return scores;
  }

  std::string name() const override { return "dnn:" + options_.model.filename().string(); }

  std::size_t label_count() const { return labels_.size(); }

 private:
  mutable cv::dnn::Net net_;
  std::vector<std::string> labels_;
  DnnClassifierOptions options_;
  mutable std::mutex mutex_;
};

}  // namespace

Result<std::unique_ptr<Classifier>> LoadDnnClassifier(const DnnClassifierOptions& options) {
  for (const auto& path : {options.model, options.labels}) {
    if (!std::filesystem::exists(path)) return NotFoundError("'" + path.string() + "' does not exist");
  }
  if (!options.config.empty() && !std::filesystem::exists(options.config))
    return NotFoundError("'" + options.config.string() + "' does not exist");
  if (options.input_width <= 0 || options.input_height <= 0 || options.top_k <= 0)
    return InvalidArgumentError("the DNN input size and top_k must be positive");
  ANCHORING_ASSIGN_OR_RETURN(std::vector<std::string> labels, LoadLabels(options.labels));
  cv::dnn::Net net;
  try {
    net = cv::dnn::readNet(options.model.string(), options.config.string());
  } catch (const cv::Exception& e) {
    return InvalidArgumentError("OpenCV cannot read the model '" + options.model.string() + "': " + e.what());
  }
  if (net.empty()) return InvalidArgumentError("OpenCV read an empty network from '" + options.model.string() + "'");
  auto classifier = std::make_unique<DnnClassifier>(std::move(net), labels, options);
  // One dry run checks that the network runs and that its output matches the labels.
  ANCHORING_ASSIGN_OR_RETURN(std::vector<float> p,
                             classifier->Forward(cv::Mat(options.input_height, options.input_width, CV_8UC3,
                                                         cv::Scalar(128, 128, 128))));
  if (p.size() != labels.size())
    return InvalidArgumentError("the network has " + std::to_string(p.size()) + " outputs but '" +
                                options.labels.string() + "' has " + std::to_string(labels.size()) + " labels");
  return std::unique_ptr<Classifier>(std::move(classifier));
}

}  // namespace anchoring::perception
