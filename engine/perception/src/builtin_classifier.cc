#include "anchoring/perception/builtin_classifier.h"

#include <nlohmann/json.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>

namespace anchoring::perception {

namespace {
constexpr int kShapeFeatures = 7;  // BuiltinFeatures' before the colour histogram's bins
}  // namespace

std::vector<float> BuiltinFeatures(const Percept& percept, const std::vector<float>& color_histogram) {
  const Eigen::Vector3f e = percept.box.extents.cwiseMax(1e-3f);
  const float height = e.z(), wide = std::max(e.x(), e.y()), narrow = std::min(e.x(), e.y());
  std::vector<float> f = {height, wide, narrow, std::log(e.x() * e.y() * e.z()), height / wide, narrow / wide,
                          percept.box.bottom};
  f.insert(f.end(), color_histogram.begin(), color_histogram.end());
  return f;
}

namespace {

Eigen::VectorXf Softmax(const Eigen::VectorXf& logits) {
  const Eigen::VectorXf shifted = (logits.array() - logits.maxCoeff()).exp();
  return shifted / shifted.sum();
}

// The standardised design matrix with a trailing column of ones.
Eigen::MatrixXf Design(const std::vector<BuiltinTrainingSample>& samples, const std::vector<std::size_t>& rows,
                       const Eigen::VectorXf& mean, const Eigen::VectorXf& scale) {
  const int d = static_cast<int>(mean.size());
  Eigen::MatrixXf x(rows.size(), d + 1);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& f = samples[rows[i]].features;
    for (int j = 0; j < d; ++j) x(i, j) = (f[j] - mean[j]) / scale[j];
    x(i, d) = 1.0f;
  }
  return x;
}

double MeanNll(const Eigen::MatrixXf& logits, const std::vector<int>& labels, float temperature) {
  double nll = 0;
  for (int i = 0; i < logits.rows(); ++i) {
    const Eigen::VectorXf p = Softmax(logits.row(i).transpose() / temperature);
    nll -= std::log(std::max(p[labels[i]], 1e-12f));
  }
  return logits.rows() ? nll / logits.rows() : 0.0;
}

double Accuracy(const Eigen::MatrixXf& logits, const std::vector<int>& labels) {
  int right = 0;
  for (int i = 0; i < logits.rows(); ++i) {
    Eigen::Index best;
    logits.row(i).maxCoeff(&best);
    right += best == labels[i];
  }
  return logits.rows() ? static_cast<double>(right) / logits.rows() : 0.0;
}

}  // namespace

Result<BuiltinModel> TrainBuiltinModel(const std::vector<BuiltinTrainingSample>& samples,
                                       const std::vector<std::string>& categories, const BuiltinTrainOptions& options,
                                       BuiltinTrainReport* report) {
  if (samples.empty() || categories.empty()) return InvalidArgumentError("no training samples or no categories");
  const std::size_t d = samples[0].features.size();
  const int k = static_cast<int>(categories.size());
  for (const auto& s : samples) {
    if (s.features.size() != d) return InvalidArgumentError("training samples have features of different lengths");
    if (s.label < 0 || s.label >= k) return InvalidArgumentError("a training label is out of range");
  }
  // Deterministic shuffled split.
  std::vector<std::size_t> order(samples.size());
  std::iota(order.begin(), order.end(), 0);
  std::uint64_t state = options.seed;
  for (std::size_t i = order.size(); i > 1; --i) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    std::swap(order[i - 1], order[(state >> 33) % i]);
  }
  const std::size_t n_val = samples.size() >= 10 ? static_cast<std::size_t>(options.validation_fraction * samples.size()) : 0;
  const std::vector<std::size_t> val(order.begin(), order.begin() + n_val), train(order.begin() + n_val, order.end());

  BuiltinModel model;
  model.categories = categories;
  model.mean = Eigen::VectorXf::Zero(d);
  model.scale = Eigen::VectorXf::Ones(d);
  for (std::size_t i : train)
    model.mean += Eigen::Map<const Eigen::VectorXf>(samples[i].features.data(), d);
  model.mean /= static_cast<float>(train.size());
  Eigen::VectorXf var = Eigen::VectorXf::Zero(d);
  for (std::size_t i : train)
    var += (Eigen::Map<const Eigen::VectorXf>(samples[i].features.data(), d) - model.mean).cwiseAbs2();
  model.scale = (var / static_cast<float>(train.size())).cwiseSqrt().cwiseMax(1e-4f);

  const Eigen::MatrixXf x = Design(samples, train, model.mean, model.scale);
  Eigen::MatrixXf y = Eigen::MatrixXf::Zero(train.size(), k);
  std::vector<int> train_labels, val_labels;
  for (std::size_t i = 0; i < train.size(); ++i) {
    y(i, samples[train[i]].label) = 1.0f;
    train_labels.push_back(samples[train[i]].label);
  }
  for (std::size_t i : val) val_labels.push_back(samples[i].label);

  // Full-batch Adam on the mean cross-entropy plus L2 on the weights.
  Eigen::MatrixXf w = Eigen::MatrixXf::Zero(k, d + 1), m = w, v = w;
  const float beta1 = 0.9f, beta2 = 0.999f, eps = 1e-8f;
  for (int it = 1; it <= options.iterations; ++it) {
    Eigen::MatrixXf logits = x * w.transpose();
    for (int i = 0; i < logits.rows(); ++i) logits.row(i) = Softmax(logits.row(i).transpose()).transpose();
    Eigen::MatrixXf grad = (logits - y).transpose() * x / static_cast<float>(train.size());
    grad.leftCols(d) += options.l2 * w.leftCols(d);
    m = beta1 * m + (1 - beta1) * grad;
    v = beta2 * v + (1 - beta2) * grad.cwiseAbs2();
    const float c1 = 1 - std::pow(beta1, static_cast<float>(it)), c2 = 1 - std::pow(beta2, static_cast<float>(it));
    w.array() -= options.learning_rate * (m.array() / c1) / ((v.array() / c2).sqrt() + eps);
  }
  model.weights = w;

  // Temperature scaling on the validation split (golden-section search on the NLL).
  BuiltinTrainReport r;
  r.train_samples = train.size();
  r.validation_samples = val.size();
  r.train_accuracy = Accuracy(x * w.transpose(), train_labels);
  if (!val.empty()) {
    const Eigen::MatrixXf val_logits = Design(samples, val, model.mean, model.scale) * w.transpose();
    r.validation_accuracy = Accuracy(val_logits, val_labels);
    r.validation_nll_before = MeanNll(val_logits, val_labels, 1.0f);
    double lo = 0.05, hi = 20.0;
    const double g = 0.6180339887;
    for (int i = 0; i < 60; ++i) {
      const double a = hi - g * (hi - lo), b = lo + g * (hi - lo);
      if (MeanNll(val_logits, val_labels, static_cast<float>(a)) < MeanNll(val_logits, val_labels, static_cast<float>(b)))
        hi = b;
      else
        lo = a;
    }
    model.temperature = static_cast<float>(0.5 * (lo + hi));
    r.validation_nll_after = MeanNll(val_logits, val_labels, model.temperature);
  }
  r.temperature = model.temperature;
  if (report) *report = r;
  return model;
}

Eigen::VectorXf PredictBuiltin(const BuiltinModel& model, const std::vector<float>& features) {
  const int d = static_cast<int>(model.mean.size());
  Eigen::VectorXf x(d + 1);
  for (int j = 0; j < d; ++j) x[j] = (features[j] - model.mean[j]) / model.scale[j];
  x[d] = 1.0f;
  return Softmax(model.weights * x / model.temperature);
}

Status SaveBuiltinModel(const BuiltinModel& model, const std::filesystem::path& path) {
  nlohmann::json j;
  j["format"] = "anchord-builtin-classifier";
  j["version"] = BuiltinModel::kVersion;
  j["categories"] = model.categories;
  j["mean"] = std::vector<float>(model.mean.data(), model.mean.data() + model.mean.size());
  j["scale"] = std::vector<float>(model.scale.data(), model.scale.data() + model.scale.size());
  std::vector<std::vector<float>> rows;
  for (int i = 0; i < model.weights.rows(); ++i) {
    const Eigen::VectorXf row = model.weights.row(i).transpose();
    rows.emplace_back(row.data(), row.data() + row.size());
  }
  j["weights"] = rows;
  j["temperature"] = model.temperature;
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << j.dump();
    if (!out) return UnavailableError("cannot write '" + tmp.string() + "'");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);  // atomic: a reader sees the old file or the new one
  if (ec) return UnavailableError("cannot write '" + path.string() + "': " + ec.message());
  return OkStatus();
}

Result<BuiltinModel> LoadBuiltinModel(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return NotFoundError("no classifier model at '" + path.string() + "'");
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  auto bad = [&](const std::string& why) { return InvalidArgumentError("'" + path.string() + "': " + why); };
  if (j.is_discarded() || !j.is_object() || j.value("format", "") != "anchord-builtin-classifier")
    return bad("not an anchord built-in classifier model");
  if (j.value("version", 0) != BuiltinModel::kVersion)
    return bad("model version " + std::to_string(j.value("version", 0)) + ", this anchord reads version " +
               std::to_string(BuiltinModel::kVersion));
  try {
    BuiltinModel m;
    m.categories = j.at("categories").get<std::vector<std::string>>();
    const auto mean = j.at("mean").get<std::vector<float>>(), scale = j.at("scale").get<std::vector<float>>();
    const auto rows = j.at("weights").get<std::vector<std::vector<float>>>();
    if (mean.size() != scale.size() || rows.size() != m.categories.size()) return bad("inconsistent sizes");
    m.mean = Eigen::Map<const Eigen::VectorXf>(mean.data(), mean.size());
    m.scale = Eigen::Map<const Eigen::VectorXf>(scale.data(), scale.size());
    m.weights.resize(rows.size(), mean.size() + 1);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (rows[i].size() != mean.size() + 1) return bad("inconsistent sizes");
      m.weights.row(i) = Eigen::Map<const Eigen::RowVectorXf>(rows[i].data(), rows[i].size());
    }
    m.temperature = j.at("temperature").get<float>();
    return m;
  } catch (const nlohmann::json::exception& e) {
    return bad(std::string("malformed: ") + e.what());
  }
}

BuiltinClassifier::BuiltinClassifier(BuiltinModel model, int top_k) : model_(std::move(model)), top_k_(top_k) {
  ANCHORING_THROW_UNLESS(top_k_ > 0 && !model_.categories.empty(), top_k_, model_.categories.size());
}

Result<std::vector<CategoryScore>> BuiltinClassifier::Classify(const ClassifierInput& input) const {
  if (input.percept == nullptr || input.color_histogram == nullptr)
    return InvalidArgumentError("the built-in classifier needs the percept's geometry and colour histogram");
  const std::vector<float> f = BuiltinFeatures(*input.percept, *input.color_histogram);
  if (static_cast<Eigen::Index>(f.size()) != model_.mean.size())
    return InvalidArgumentError("the colour histogram has " + std::to_string(input.color_histogram->size()) +
                                " bins; the model was trained with " + std::to_string(model_.mean.size() - kShapeFeatures));
  const Eigen::VectorXf p = PredictBuiltin(model_, f);
  std::vector<int> order(p.size());
  std::iota(order.begin(), order.end(), 0);
  const int k = std::min<int>(top_k_, static_cast<int>(p.size()));
  std::partial_sort(order.begin(), order.begin() + k, order.end(), [&](int a, int b) { return p[a] > p[b]; });
  std::vector<CategoryScore> scores;
  for (int i = 0; i < k; ++i) scores.push_back({model_.categories[order[i]], p[order[i]]});
  return scores;
}

}  // namespace anchoring::perception
