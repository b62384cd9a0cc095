// The conditional RBM with a softmax classifier on top (Taylor et al. 2007;
// Persson et al. 2017 §3.3.2, Eqs. 3-5, §4.1.3). See crbm.h for the model.
//
// Data layout. A data set is every sequence's samples side by side, one
// column per sample (D x N, column-major, so a sample is contiguous), with,
// for each sample, the index of its sequence's first sample. A window for
// sample i is v(i) and its stacked past [v(i-1); ...; v(i-n)], where a past
// index before the sequence's first sample is clamped to the first sample
// (padding with the first sample). Minibatches gather windows into a D x M
// and an n*D x M matrix, so that every step of CD is a matrix-matrix product.
#include "anchoring/learning/crbm.h"
#include "json_rows.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <numeric>
#include <utility>

namespace anchoring::learning {

// DesignNotes: measurements behind the choices that differ from the paper
// (throwaway program, not kept; synthetic data: 5 classes of 12-D
// sinusoids, frequency 0.02 * (class + 1) cycles per sample +-15%, random
// phase per feature and sequence, noise sd 0.3; 1,800 training sequences of
// 120 samples, 360 validation, 360 test; this file's defaults unless said).
// - Classifier trained jointly (discriminative_weight 1) rather than on CD
//   features alone: with 100 hidden units, 600 sequences and 15 epochs,
//   per-sample validation accuracy 0.35 with discriminative_weight 0 (chance
//   0.2; CD alone lowers the reconstruction error mostly through A), 0.75
//   with 1.
// - initial_weight_scale 0.1 rather than Taylor's 0.01: with 0.01 the same
//   run stays at chance (0.33 after 15 epochs); each hidden unit's
//   activation varied by ~0.02 over a sequence.
// - learning_rate 3e-3 rather than the paper's 1e-4 (order 10, 500 hidden,
//   full data, 12 epochs, validation accuracy): 1e-4 0.70 (still rising, far
//   from done), 1e-3 0.84, 3e-3 0.85, 1e-2 0.85 (faster at first; kept below
//   it, as a Gaussian-visible CD diverges at high rates).
// - Time: 3.5 s of CPU an epoch (order 10, 500 hidden, ~216k windows, one
//   core, no -march); the default run stopped after 28 epochs (best 18) in
//   98 s of CPU (170 s wall on the shared 2-core machine), test accuracy 0.87.

namespace crbm {

namespace {

template <typename S>
Matrix<S> HiddenInput(const CrbmParameters<S>& p, const Matrix<S>& visible, const Matrix<S>& past) {
  Matrix<S> x = p.weights * visible;
  x.noalias() += p.past_to_hidden * past;
  x.colwise() += p.hidden_bias;
  return x;
}

template <typename S>
Matrix<S> VisibleBias(const CrbmParameters<S>& p, const Matrix<S>& past) {
  Matrix<S> c = p.autoregressive * past;
  c.colwise() += p.visible_bias;
  return c;
}

template <typename S>
S Softplus(S x) {
  return std::max(x, S(0)) + std::log1p(std::exp(-std::abs(x)));
}

template <typename S>
void CheckShapes(const CrbmParameters<S>& p, const Matrix<S>& visible, const Matrix<S>& past) {
  ANCHORING_THROW_UNLESS(visible.rows() == p.weights.cols() && past.rows() == p.past_to_hidden.cols() &&
                             visible.cols() == past.cols(),
                         "visible", visible.rows(), "x", visible.cols(), "past", past.rows(), "x", past.cols(),
                         "for D =", p.weights.cols(), "n*D =", p.past_to_hidden.cols());
}

}  // namespace

template <typename S>
Matrix<S> HiddenProbabilities(const CrbmParameters<S>& p, const Matrix<S>& visible, const Matrix<S>& past) {
  CheckShapes(p, visible, past);
  return HiddenInput(p, visible, past).array().logistic().matrix();
}

template <typename S>
Matrix<S> VisibleMean(const CrbmParameters<S>& p, const Matrix<S>& hidden, const Matrix<S>& past) {
  ANCHORING_THROW_UNLESS(hidden.rows() == p.weights.rows() && hidden.cols() == past.cols() &&
                             past.rows() == p.autoregressive.cols(),
                         "hidden", hidden.rows(), "x", hidden.cols(), "past", past.rows(), "x", past.cols());
  Matrix<S> mean = VisibleBias(p, past);
  mean.noalias() += p.weights.transpose() * hidden;
  return mean;
}

template <typename S>
Vector<S> FreeEnergy(const CrbmParameters<S>& p, const Matrix<S>& visible, const Matrix<S>& past) {
  CheckShapes(p, visible, past);
  const Matrix<S> x = HiddenInput(p, visible, past);
  const Matrix<S> residual = visible - VisibleBias(p, past);
  Vector<S> f(visible.cols());
  for (Eigen::Index m = 0; m < visible.cols(); ++m) {
    S softplus = 0;
    for (Eigen::Index j = 0; j < x.rows(); ++j) softplus += Softplus(x(j, m));
    f(m) = S(0.5) * residual.col(m).squaredNorm() - softplus;
  }
  return f;
}

template <typename S>
CrbmParameters<S> FreeEnergyGradient(const CrbmParameters<S>& p, const Matrix<S>& visible, const Matrix<S>& past) {
  CheckShapes(p, visible, past);
  const S inv = S(1) / static_cast<S>(visible.cols());
  const Matrix<S> sigma = HiddenInput(p, visible, past).array().logistic().matrix();
  const Matrix<S> residual = visible - VisibleBias(p, past);
  CrbmParameters<S> g;
  g.weights = -inv * sigma * visible.transpose();
  g.past_to_hidden = -inv * sigma * past.transpose();
  g.hidden_bias = -sigma.rowwise().mean();
  g.autoregressive = -inv * residual * past.transpose();
  g.visible_bias = -residual.rowwise().mean();
  return g;
}

namespace {

// CD-1's two phases (Hinton 2002; Taylor's gaussiancrbm.m), into storage the
// caller keeps between minibatches (Eigen reuses a destination of the right
// size, so a training step allocates nothing large).
template <typename S>
void RunPhases(const CrbmParameters<S>& p, const Matrix<S>& visible, const Matrix<S>& past, const Matrix<S>& uniforms,
               Matrix<S>& dynamic_hidden_bias, Matrix<S>& states, Matrix<S>& positive, Matrix<S>& reconstruction,
               Matrix<S>& negative) {
  CheckShapes(p, visible, past);
  ANCHORING_THROW_UNLESS(uniforms.rows() == p.weights.rows() && uniforms.cols() == visible.cols(), "uniforms",
                         uniforms.rows(), "x", uniforms.cols());
  const Eigen::Index hidden = p.weights.rows(), width = p.weights.cols(), m = visible.cols();
  // The dynamic hidden bias (Eq. 4), shared by both phases.
  dynamic_hidden_bias.resize(hidden, m);
  dynamic_hidden_bias.noalias() = p.past_to_hidden * past;
  dynamic_hidden_bias.colwise() += p.hidden_bias;
  // Positive phase: P(h | v, past), then binary states.
  positive = dynamic_hidden_bias;
  positive.noalias() += p.weights * visible;
  positive = positive.array().logistic().matrix();
  states = (uniforms.array() < positive.array()).template cast<S>().matrix();
  // Reconstruction: the visible mean given the states (Eq. 5; Taylor's code
  // uses the mean, not a Gaussian sample), then P(h | reconstruction, past).
  reconstruction.resize(width, m);
  reconstruction.noalias() = p.autoregressive * past;
  reconstruction.colwise() += p.visible_bias;
  reconstruction.noalias() += p.weights.transpose() * states;
  negative = dynamic_hidden_bias;
  negative.noalias() += p.weights * reconstruction;
  negative = negative.array().logistic().matrix();
}

// The statistics of both phases into g, with `statistic` (H x M, already
// scaled by 1/M) standing in for P(h | v, past) / M, so that every term that
// acts on the hidden units' total input shares the products with the data.
// Overwrites `statistic` and `scratch`.
template <typename S>
void Statistics(const Matrix<S>& visible, const Matrix<S>& past, const Matrix<S>& reconstruction,
                const Matrix<S>& negative, Matrix<S>& statistic, Matrix<S>& scratch, CrbmParameters<S>& g) {
  const S inv = S(1) / static_cast<S>(visible.cols());
  g.weights.resize(negative.rows(), visible.rows());
  g.weights.noalias() = statistic * visible.transpose();
  g.weights.noalias() -= inv * negative * reconstruction.transpose();
  statistic -= inv * negative;  // now the difference of the phases
  g.past_to_hidden.resize(negative.rows(), past.rows());
  g.past_to_hidden.noalias() = statistic * past.transpose();
  g.hidden_bias = statistic.rowwise().sum();
  scratch = visible - reconstruction;
  g.autoregressive.resize(visible.rows(), past.rows());
  g.autoregressive.noalias() = inv * scratch * past.transpose();
  g.visible_bias = scratch.rowwise().mean();
}

// SoftmaxCrossEntropy with its logits in `z` (reused).
template <typename S>
S Softmax(const Matrix<S>& weights, const Vector<S>& bias, const Matrix<S>& features, const std::vector<int>& labels,
          Matrix<S>& z, Matrix<S>* weights_gradient, Vector<S>* bias_gradient, Matrix<S>* features_gradient) {
  ANCHORING_THROW_UNLESS(weights.rows() == bias.size() && weights.cols() == features.rows() &&
                             static_cast<Eigen::Index>(labels.size()) == features.cols() && features.cols() > 0,
                         "weights", weights.rows(), "x", weights.cols(), "bias", bias.size(), "features",
                         features.rows(), "x", features.cols(), "labels", labels.size());
  const Eigen::Index classes = weights.rows();
  z.resize(classes, features.cols());
  z.noalias() = weights * features;
  z.colwise() += bias;
  S loss = 0;
  for (Eigen::Index m = 0; m < z.cols(); ++m) {
    const int label = labels[static_cast<std::size_t>(m)];
    ANCHORING_THROW_UNLESS(label >= 0 && label < classes, "label", label, "classes", classes);
    const S top = z.col(m).maxCoeff();
    z.col(m) = (z.col(m).array() - top).exp().matrix();
    const S sum = z.col(m).sum();
    loss -= std::log(z(label, m) / sum);
    z.col(m) /= sum;      // probabilities
    z(label, m) -= S(1);  // d loss_m / d logits
  }
  const S inv = S(1) / static_cast<S>(z.cols());
  z *= inv;  // d mean loss / d logits
  if (weights_gradient != nullptr) {
    weights_gradient->resize(classes, features.rows());
    weights_gradient->noalias() = z * features.transpose();
  }
  if (bias_gradient != nullptr) *bias_gradient = z.rowwise().sum();
  if (features_gradient != nullptr) {
    features_gradient->resize(features.rows(), features.cols());
    features_gradient->noalias() = weights.transpose() * z;
  }
  return loss * inv;
}

}  // namespace

template <typename S>
CrbmParameters<S> ContrastiveDivergence(const CrbmParameters<S>& p, const Matrix<S>& visible, const Matrix<S>& past,
                                        const Matrix<S>& uniforms, Matrix<S>* reconstruction,
                                        Matrix<S>* positive_hidden) {
  Matrix<S> dynamic_hidden_bias, states, positive, recon, negative, scratch;
  RunPhases(p, visible, past, uniforms, dynamic_hidden_bias, states, positive, recon, negative);
  Matrix<S> statistic = positive / static_cast<S>(visible.cols());
  CrbmParameters<S> g;
  Statistics(visible, past, recon, negative, statistic, scratch, g);
  if (reconstruction != nullptr) *reconstruction = std::move(recon);
  if (positive_hidden != nullptr) *positive_hidden = std::move(positive);
  return g;
}

template <typename S>
S SoftmaxCrossEntropy(const Matrix<S>& weights, const Vector<S>& bias, const Matrix<S>& features,
                      const std::vector<int>& labels, Matrix<S>* weights_gradient, Vector<S>* bias_gradient,
                      Matrix<S>* features_gradient) {
  Matrix<S> z;
  return Softmax<S>(weights, bias, features, labels, z, weights_gradient, bias_gradient, features_gradient);
}

template <typename S>
S ClassifierCrossEntropy(const CrbmParameters<S>& p, const Matrix<S>& weights, const Vector<S>& bias,
                         const Matrix<S>& visible, const Matrix<S>& past, const std::vector<int>& labels,
                         ClassifierGradient<S>* gradient) {
  const Matrix<S> hidden = HiddenProbabilities(p, visible, past);
  if (gradient == nullptr) return SoftmaxCrossEntropy<S>(weights, bias, hidden, labels);
  Matrix<S> input_gradient;
  const S loss =
      SoftmaxCrossEntropy<S>(weights, bias, hidden, labels, &gradient->weights, &gradient->bias, &input_gradient);
  // Through the sigmoid of Eq. 4: d/dx = d/dP * P (1 - P).
  input_gradient.array() *= hidden.array() * (S(1) - hidden.array());
  gradient->crbm.weights.noalias() = input_gradient * visible.transpose();
  gradient->crbm.past_to_hidden.noalias() = input_gradient * past.transpose();
  gradient->crbm.hidden_bias = input_gradient.rowwise().sum();
  gradient->crbm.autoregressive = Matrix<S>::Zero(p.autoregressive.rows(), p.autoregressive.cols());
  gradient->crbm.visible_bias = Vector<S>::Zero(p.visible_bias.size());
  return loss;
}

template <typename S>
void Train(const CrbmParameters<S>& p, const Matrix<S>& classifier_weights, const Vector<S>& classifier_bias,
           const Matrix<S>& visible, const Matrix<S>& past, const std::vector<int>& labels, const Matrix<S>& uniforms,
           S discriminative_weight, const Vector<S>& sparsity, TrainingStep<S>& out) {
  ANCHORING_THROW_UNLESS(sparsity.size() == p.weights.rows() && discriminative_weight >= 0, "sparsity",
                         sparsity.size(), "discriminative_weight", discriminative_weight);
  typename TrainingStep<S>::Scratch& w = out.scratch;
  RunPhases(p, visible, past, uniforms, w.dynamic_hidden_bias, w.states, out.positive_hidden, out.reconstruction,
            w.negative);
  out.cross_entropy = Softmax<S>(classifier_weights, classifier_bias, out.positive_hidden, labels, w.logits,
                                 &out.classifier_weights, &out.classifier_bias, &w.features_gradient);
  // Every term on the hidden units' total input, merged before the products
  // with v and the past: CD's positive phase, sparsity, and minus the
  // cross-entropy's gradient through the sigmoid of Eq. 4.
  const S inv = S(1) / static_cast<S>(visible.cols());
  w.statistic = out.positive_hidden;
  w.statistic.colwise() += sparsity;
  w.statistic.array() = inv * w.statistic.array() - discriminative_weight * w.features_gradient.array() *
                                                         out.positive_hidden.array() *
                                                         (S(1) - out.positive_hidden.array());
  Statistics(visible, past, out.reconstruction, w.negative, w.statistic, w.states, out.crbm);
}

#define ANCHORING_CRBM_INSTANTIATE(S)                                                                               \
  template Matrix<S> HiddenProbabilities<S>(const CrbmParameters<S>&, const Matrix<S>&, const Matrix<S>&);          \
  template Matrix<S> VisibleMean<S>(const CrbmParameters<S>&, const Matrix<S>&, const Matrix<S>&);                  \
  template Vector<S> FreeEnergy<S>(const CrbmParameters<S>&, const Matrix<S>&, const Matrix<S>&);                   \
  template CrbmParameters<S> FreeEnergyGradient<S>(const CrbmParameters<S>&, const Matrix<S>&, const Matrix<S>&);   \
  template CrbmParameters<S> ContrastiveDivergence<S>(const CrbmParameters<S>&, const Matrix<S>&, const Matrix<S>&, \
                                                      const Matrix<S>&, Matrix<S>*, Matrix<S>*);                    \
  template S SoftmaxCrossEntropy<S>(const Matrix<S>&, const Vector<S>&, const Matrix<S>&, const std::vector<int>&,  \
                                    Matrix<S>*, Vector<S>*, Matrix<S>*);                                            \
  template S ClassifierCrossEntropy<S>(const CrbmParameters<S>&, const Matrix<S>&, const Vector<S>&,                \
                                       const Matrix<S>&, const Matrix<S>&, const std::vector<int>&,                 \
                                       ClassifierGradient<S>*);                                                     \
  template void Train<S>(const CrbmParameters<S>&, const Matrix<S>&, const Vector<S>&, const Matrix<S>&,            \
                         const Matrix<S>&, const std::vector<int>&, const Matrix<S>&, S, const Vector<S>&,          \
                         TrainingStep<S>&);
ANCHORING_CRBM_INSTANTIATE(float)
ANCHORING_CRBM_INSTANTIATE(double)
#undef ANCHORING_CRBM_INSTANTIATE

}  // namespace crbm

namespace {

using Clock = std::chrono::steady_clock;

// SplitMix64 (Steele, Lea and Flood 2014): small, fast, and the same on every
// platform, unlike the standard distributions.
class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(seed) {}
  std::uint64_t Next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // [0, 1) with 24 random bits.
  float Uniform() { return static_cast<float>(Next() >> 40) * 0x1.0p-24f; }
  // Box-Muller; the first uniform is in (0, 1] so that its log is finite.
  float Normal() {
    const double u = (static_cast<double>(Next() >> 11) + 1.0) * 0x1.0p-53;
    const double w = static_cast<double>(Next() >> 11) * 0x1.0p-53;
    return static_cast<float>(std::sqrt(-2.0 * std::log(u)) * std::cos(6.283185307179586 * w));
  }
  void Shuffle(std::vector<int>& v) {
    for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[Next() % i]);
  }
  void FillUniform(Eigen::MatrixXf& m) {
    float* data = m.data();
    const Eigen::Index n = m.size();
    Eigen::Index i = 0;
    for (; i + 1 < n; i += 2) {  // two 24-bit uniforms from each draw
      const std::uint64_t r = Next();
      data[i] = static_cast<float>(r >> 40) * 0x1.0p-24f;
      data[i + 1] = static_cast<float>((r >> 8) & 0xFFFFFFu) * 0x1.0p-24f;
    }
    if (i < n) data[i] = Uniform();
  }

 private:
  std::uint64_t state_;
};

// Every sequence of a set, side by side (see the file comment).
struct Windows {
  Eigen::MatrixXf samples;  // D x N
  std::vector<int> first;   // N: the index of the sample's sequence's first sample
  std::vector<int> labels;  // N
  int size() const { return static_cast<int>(labels.size()); }
};

Windows Concatenate(const std::vector<Sequence>& sequences, int width) {
  Windows w;
  Eigen::Index total = 0;
  for (const Sequence& s : sequences) total += s.x.rows();
  w.samples.resize(width, total);
  w.first.reserve(static_cast<std::size_t>(total));
  w.labels.reserve(static_cast<std::size_t>(total));
  Eigen::Index at = 0;
  for (const Sequence& s : sequences) {
    w.samples.middleCols(at, s.x.rows()) = s.x.transpose();
    for (Eigen::Index t = 0; t < s.x.rows(); ++t) {
      w.first.push_back(static_cast<int>(at));
      w.labels.push_back(s.label);
    }
    at += s.x.rows();
  }
  return w;
}

// The windows of samples indices[0..count) into visible (D x count) and past
// (n*D x count), and their labels.
void Gather(const Windows& w, const int* indices, int count, int order, Eigen::MatrixXf& visible,
            Eigen::MatrixXf& past, std::vector<int>& labels) {
  const Eigen::Index d = w.samples.rows();
  visible.resize(d, count);
  past.resize(d * order, count);
  labels.resize(static_cast<std::size_t>(count));
  for (int m = 0; m < count; ++m) {
    const int i = indices[m];
    visible.col(m) = w.samples.col(i);
    for (int k = 1; k <= order; ++k)
      past.block((k - 1) * d, m, d, 1) = w.samples.col(std::max(i - k, w.first[static_cast<std::size_t>(i)]));
    labels[static_cast<std::size_t>(m)] = w.labels[static_cast<std::size_t>(i)];
  }
}

// Adam (Kingma and Ba 2014) for the classifier's weights and bias.
class Adam {
 public:
  Adam(Eigen::Index rows, Eigen::Index cols, float rate)
      : rate_(rate), mw_(Eigen::MatrixXf::Zero(rows, cols)), vw_(mw_), mb_(Eigen::VectorXf::Zero(rows)), vb_(mb_) {}
  void Step(Eigen::MatrixXf& w, Eigen::VectorXf& b, const Eigen::MatrixXf& gw, const Eigen::VectorXf& gb) {
    ++t_;
    const float c1 = 1.0f - std::pow(kBeta1, static_cast<float>(t_));
    const float c2 = 1.0f - std::pow(kBeta2, static_cast<float>(t_));
    const float step = rate_ * std::sqrt(c2) / c1;
    mw_ = kBeta1 * mw_ + (1 - kBeta1) * gw;
    vw_ = kBeta2 * vw_ + (1 - kBeta2) * gw.cwiseAbs2();
    w.array() -= step * mw_.array() / (vw_.array().sqrt() + kEpsilon);
    mb_ = kBeta1 * mb_ + (1 - kBeta1) * gb;
    vb_ = kBeta2 * vb_ + (1 - kBeta2) * gb.cwiseAbs2();
    b.array() -= step * mb_.array() / (vb_.array().sqrt() + kEpsilon);
  }

 private:
  static constexpr float kBeta1 = 0.9f, kBeta2 = 0.999f, kEpsilon = 1e-8f;
  float rate_;
  int t_ = 0;
  Eigen::MatrixXf mw_, vw_;
  Eigen::VectorXf mb_, vb_;
};

// Per-sample classification error of the classifier on the cRBM's features
// over a whole set, in chunks (batched; used only to choose, never to predict).
double ErrorRate(const CrbmParameters<float>& p, const Eigen::MatrixXf& u, const Eigen::VectorXf& d,
                 const Windows& w, int order) {
  constexpr int kChunk = 2048;
  std::vector<int> indices(static_cast<std::size_t>(w.size()));
  std::iota(indices.begin(), indices.end(), 0);
  Eigen::MatrixXf visible, past;
  std::vector<int> labels;
  long wrong = 0;
  for (int at = 0; at < w.size(); at += kChunk) {
    const int count = std::min(kChunk, w.size() - at);
    Gather(w, indices.data() + at, count, order, visible, past, labels);
    Eigen::MatrixXf z = u * crbm::HiddenProbabilities<float>(p, visible, past);
    z.colwise() += d;
    for (int m = 0; m < count; ++m) {
      Eigen::Index best = 0;
      z.col(m).maxCoeff(&best);
      if (best != labels[static_cast<std::size_t>(m)]) ++wrong;
    }
  }
  return w.size() > 0 ? static_cast<double>(wrong) / w.size() : 0.0;
}

Status CheckSet(const std::vector<Sequence>& set, const char* name, int width, int classes) {
  for (std::size_t i = 0; i < set.size(); ++i) {
    const Sequence& s = set[i];
    const std::string where = std::string("crbm: ") + name + " sequence " + std::to_string(i);
    if (s.x.rows() == 0) return InvalidArgumentError(where + " has no samples");
    if (s.x.cols() != width)
      return InvalidArgumentError(where + " has " + std::to_string(s.x.cols()) + " features, expected " +
                                  std::to_string(width));
    if (!s.x.allFinite()) return InvalidArgumentError(where + " has a value that is not finite");
    if (s.label < 0 || s.label >= classes)
      return InvalidArgumentError(where + " has label " + std::to_string(s.label) + ", outside [0, " +
                                  std::to_string(classes) + ")");
  }
  return OkStatus();
}

// Momentum update of one parameter (Taylor's gaussiancrbm.m):
// increment = momentum * increment + rate * (gradient - decay * value).
template <typename M>
void Update(M& value, M& increment, const M& gradient, float momentum, float rate, float decay) {
  if (decay > 0) {
    increment = momentum * increment + rate * (gradient - decay * value);
  } else {
    increment = momentum * increment + rate * gradient;
  }
  value += increment;
}

CrbmParameters<float> Zeros(int hidden, int width, int order) {
  CrbmParameters<float> z;
  z.weights = Eigen::MatrixXf::Zero(hidden, width);
  z.autoregressive = Eigen::MatrixXf::Zero(width, width * order);
  z.past_to_hidden = Eigen::MatrixXf::Zero(hidden, width * order);
  z.hidden_bias = Eigen::VectorXf::Zero(hidden);
  z.visible_bias = Eigen::VectorXf::Zero(width);
  return z;
}

// JSON: matrices are flat row-major arrays of numbers.
template <typename Derived>
nlohmann::json MatrixJson(const Eigen::MatrixBase<Derived>& m) {
  std::vector<float> flat(static_cast<std::size_t>(m.size()));
  std::size_t at = 0;
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) flat[at++] = m(r, c);
  return flat;
}

Status ReadMatrix(const nlohmann::json& j, const char* name, Eigen::Index rows, Eigen::Index cols,
                  Eigen::MatrixXf& out) {
  const std::string expected = "expected " + std::to_string(rows) + " x " + std::to_string(cols) + " numbers";
  auto bad = [&](const std::string& why) {
    return DataLossError(std::string("crbm: member '") + name + "' " + why + " (" + expected + ")");
  };
  if (!j.contains(name)) return bad("is missing");
  const nlohmann::json& a = j.at(name);
  if (!a.is_array()) return bad("is not an array");
  if (static_cast<Eigen::Index>(a.size()) != rows * cols) return bad("has " + std::to_string(a.size()) + " numbers");
  out.resize(rows, cols);
  std::size_t at = 0;
  for (Eigen::Index r = 0; r < rows; ++r) {
    for (Eigen::Index c = 0; c < cols; ++c) {
      const nlohmann::json& e = a[at++];
      if (!e.is_number()) return bad("has a value that is not a number");
      out(r, c) = e.get<float>();
      if (!std::isfinite(out(r, c))) return bad("has a value that is not finite");
    }
  }
  return OkStatus();
}

Status ReadInt(const nlohmann::json& j, const char* name, int min, int& out) {
  if (!j.contains(name) || !j.at(name).is_number_integer() || j.at(name).get<long long>() < min ||
      j.at(name).get<long long>() > std::numeric_limits<int>::max())
    return DataLossError(std::string("crbm: member '") + name + "' is missing or not an integer >= " +
                         std::to_string(min));
  out = j.at(name).get<int>();
  return OkStatus();
}

// Online state: the stacked past [v(t-1); ...; v(t-n)] of one sequence.
class CrbmState : public OnlineState {
 public:
  Eigen::VectorXf past;
  bool started = false;
};

}  // namespace

CrbmModel::CrbmModel(CrbmOptions o) : options_(o) {
  ANCHORING_THROW_UNLESS(o.order >= 1 && o.hidden_units >= 1 && o.minibatch >= 1, "order", o.order, "hidden_units",
                         o.hidden_units, "minibatch", o.minibatch);
  ANCHORING_THROW_UNLESS(o.learning_rate > 0 && o.learning_rate_decay > 0 && o.learning_rate_decay <= 1,
                         "learning_rate", o.learning_rate, "learning_rate_decay", o.learning_rate_decay);
  ANCHORING_THROW_UNLESS(o.momentum >= 0 && o.momentum < 1 && o.momentum_delay_epochs >= 0, "momentum", o.momentum,
                         "momentum_delay_epochs", o.momentum_delay_epochs);
  ANCHORING_THROW_UNLESS(o.weight_decay >= 0 && o.sparsity_cost >= 0 && o.sparsity_target > 0 &&
                             o.sparsity_target < 1 && o.initial_weight_scale >= 0,
                         "weight_decay", o.weight_decay, "sparsity_cost", o.sparsity_cost, "sparsity_target",
                         o.sparsity_target, "initial_weight_scale", o.initial_weight_scale);
  ANCHORING_THROW_UNLESS(o.patience >= 1 && o.classifier_learning_rate > 0 && o.discriminative_weight >= 0,
                         "patience", o.patience, "classifier_learning_rate", o.classifier_learning_rate,
                         "discriminative_weight", o.discriminative_weight);
}

Status CrbmModel::Fit(const std::vector<Sequence>& train, const std::vector<Sequence>& validation, int classes,
                      const FitOptions& fit) {
  const Clock::time_point started = Clock::now();
  if (train.empty()) return InvalidArgumentError("crbm: no training sequences");
  if (classes < 1) return InvalidArgumentError("crbm: " + std::to_string(classes) + " classes, at least 1 needed");
  const int width = static_cast<int>(train[0].x.cols());
  if (width < 1) return InvalidArgumentError("crbm: train sequence 0 has no features");
  ANCHORING_RETURN_IF_ERROR(CheckSet(train, "train", width, classes));
  ANCHORING_RETURN_IF_ERROR(CheckSet(validation, "validation", width, classes));

  const CrbmOptions& o = options_;
  const int order = o.order;
  const int hidden = o.hidden_units;
  const Windows data = Concatenate(train, width);
  const Windows held_out = Concatenate(validation, width);
  const bool use_validation = held_out.size() > 0;

  // Initialisation (Taylor): small Gaussian W, A, B; zero biases; the
  // classifier starts at zero (uniform probabilities).
  Random random(fit.seed);
  CrbmParameters<float> p = Zeros(hidden, width, order);
  auto randomise = [&](Eigen::MatrixXf& m) {
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = o.initial_weight_scale * random.Normal();
  };
  randomise(p.weights);
  randomise(p.autoregressive);
  randomise(p.past_to_hidden);
  Eigen::MatrixXf u = Eigen::MatrixXf::Zero(classes, hidden);
  Eigen::VectorXf d = Eigen::VectorXf::Zero(classes);
  Adam adam(classes, hidden, o.classifier_learning_rate);

  CrbmParameters<float> increment = Zeros(hidden, width, order);
  const Eigen::VectorXf target = Eigen::VectorXf::Constant(hidden, o.sparsity_target);
  Eigen::VectorXf activation = target;  // q: running mean of each hidden unit's activation

  std::vector<int> shuffled(static_cast<std::size_t>(data.size()));
  std::iota(shuffled.begin(), shuffled.end(), 0);
  Eigen::MatrixXf visible, past, uniforms, z;
  std::vector<int> labels;
  crbm::TrainingStep<float> step;  // reused by every minibatch

  const int max_epochs = std::max(0, fit.max_epochs);
  log_ = CrbmTrainingLog{};
  double best_error = std::numeric_limits<double>::infinity();
  CrbmParameters<float> best_p = p;
  Eigen::MatrixXf best_u = u;
  Eigen::VectorXf best_d = d;
  for (int epoch = 1; epoch <= max_epochs; ++epoch) {
    if (fit.stop.stop_requested()) return CancelledError("crbm: fitting stopped");
    const float rate = o.learning_rate * std::pow(o.learning_rate_decay, static_cast<float>(epoch - 1));
    const float momentum = epoch > o.momentum_delay_epochs ? o.momentum : 0.0f;
    random.Shuffle(shuffled);
    double squared_error = 0, cross_entropy = 0;
    long wrong = 0;
    for (int at = 0; at < data.size(); at += o.minibatch) {
      const int count = std::min(o.minibatch, data.size() - at);
      Gather(data, shuffled.data() + at, count, order, visible, past, labels);
      uniforms.resize(hidden, count);
      random.FillUniform(uniforms);
      // Sparsity (Hinton's guide §11): cost * (p - q) on each unit's total
      // input, q the running mean activation of the minibatches before this one.
      const Eigen::VectorXf sparsity = o.sparsity_cost * (target - activation);
      crbm::Train<float>(p, u, d, visible, past, labels, uniforms, o.discriminative_weight, sparsity, step);
      {  // training error of the classifier as it stands (before this step)
        z.resize(classes, count);
        z.noalias() = u * step.positive_hidden;
        z.colwise() += d;
        for (int m = 0; m < count; ++m) {
          Eigen::Index best = 0;
          z.col(m).maxCoeff(&best);
          if (best != labels[static_cast<std::size_t>(m)]) ++wrong;
        }
      }
      activation = 0.9f * activation + 0.1f * step.positive_hidden.rowwise().mean();
      squared_error += (visible - step.reconstruction).squaredNorm();
      cross_entropy += count * static_cast<double>(step.cross_entropy);
      const CrbmParameters<float>& g = step.crbm;
      Update(p.weights, increment.weights, g.weights, momentum, rate, o.weight_decay);
      Update(p.autoregressive, increment.autoregressive, g.autoregressive, momentum, rate, o.weight_decay);
      Update(p.past_to_hidden, increment.past_to_hidden, g.past_to_hidden, momentum, rate, o.weight_decay);
      Update(p.hidden_bias, increment.hidden_bias, g.hidden_bias, momentum, rate, 0.0f);
      Update(p.visible_bias, increment.visible_bias, g.visible_bias, momentum, rate, 0.0f);
      adam.Step(u, d, step.classifier_weights, step.classifier_bias);
    }
    if (!p.weights.allFinite() || !p.past_to_hidden.allFinite() || !p.autoregressive.allFinite() ||
        !u.allFinite())
      return InternalError("crbm: training diverged in epoch " + std::to_string(epoch) + " (learning rate " +
                           std::to_string(o.learning_rate) + ")");
    const double error = use_validation ? ErrorRate(p, u, d, held_out, order)
                                        : static_cast<double>(wrong) / data.size();
    log_.reconstruction_error.push_back(squared_error / (static_cast<double>(data.size()) * width));
    log_.validation_error.push_back(error);
    log_.cross_entropy.push_back(cross_entropy / data.size());
    log_.epochs = epoch;
    if (fit.on_epoch) {
      EpochReport r;
      r.epoch = epoch;
      r.max_epochs = max_epochs;
      r.loss = cross_entropy / data.size();
      r.validation_accuracy = 1.0 - error;
      r.seconds = std::chrono::duration<double>(Clock::now() - started).count();
      fit.on_epoch(r);
    }
    if (error < best_error) {
      best_error = error;
      best_p = p;
      best_u = u;
      best_d = d;
      log_.best_epoch = epoch;
    } else if (epoch - log_.best_epoch >= o.patience) {
      break;
    }
  }
  parameters_ = std::move(best_p);
  classifier_weights_ = std::move(best_u);
  classifier_bias_ = std::move(best_d);
  log_.seconds = std::chrono::duration<double>(Clock::now() - started).count();
  return OkStatus();
}

Eigen::VectorXf CrbmModel::Classify(const Eigen::VectorXf& sample, const Eigen::VectorXf& past) const {
  const CrbmParameters<float>& p = parameters_;
  Eigen::VectorXf x = p.hidden_bias;
  x.noalias() += p.weights * sample;
  x.noalias() += p.past_to_hidden * past;
  const Eigen::VectorXf h = x.array().logistic().matrix();
  Eigen::VectorXf z = classifier_bias_;
  z.noalias() += classifier_weights_ * h;
  z = (z.array() - z.maxCoeff()).exp().matrix();
  return z / z.sum();
}

std::unique_ptr<OnlineState> CrbmModel::Start() const {
  ANCHORING_THROW_UNLESS(fitted(), "crbm: Start on an unfitted model");
  auto state = std::make_unique<CrbmState>();
  state->past.resize(static_cast<Eigen::Index>(options_.order) * input_width());
  return state;
}

Eigen::VectorXf CrbmModel::Step(OnlineState& state, const Eigen::VectorXf& sample) const {
  ANCHORING_THROW_UNLESS(fitted(), "crbm: Step on an unfitted model");
  auto* s = dynamic_cast<CrbmState*>(&state);
  ANCHORING_THROW_UNLESS(s != nullptr, "crbm: Step with a state that Start of a cRBM did not make");
  const Eigen::Index d = input_width();
  ANCHORING_THROW_UNLESS(sample.size() == d && s->past.size() == d * options_.order, "sample width", sample.size(),
                         "expected", d);
  const int order = options_.order;
  if (!s->started) {  // no past yet: pad with the first sample
    for (int k = 0; k < order; ++k) s->past.segment(k * d, d) = sample;
    s->started = true;
  }
  Eigen::VectorXf out = Classify(sample, s->past);
  for (int k = order - 1; k >= 1; --k) s->past.segment(k * d, d) = s->past.segment((k - 1) * d, d);
  s->past.head(d) = sample;
  return out;
}

Eigen::MatrixXf CrbmModel::Predict(const Eigen::MatrixXf& x) const {
  ANCHORING_THROW_UNLESS(fitted(), "crbm: Predict on an unfitted model");
  ANCHORING_THROW_UNLESS(x.cols() == input_width(), "features", x.cols(), "expected", input_width());
  Eigen::MatrixXf out(x.rows(), classes());
  std::unique_ptr<OnlineState> state = Start();
  for (Eigen::Index t = 0; t < x.rows(); ++t) out.row(t) = Step(*state, x.row(t).transpose()).transpose();
  return out;
}

std::string CrbmModel::Serialize() const {
  const CrbmParameters<float>& p = parameters_;
  nlohmann::json j;
  j["order"] = options_.order;
  j["hidden_units"] = options_.hidden_units;
  j["input_width"] = input_width();
  j["classes"] = classes();
  j["W"] = MatrixJson(p.weights);
  j["A"] = MatrixJson(p.autoregressive);
  j["B"] = MatrixJson(p.past_to_hidden);
  j["b"] = MatrixJson(p.hidden_bias);
  j["c"] = MatrixJson(p.visible_bias);
  j["classifier_weights"] = MatrixJson(classifier_weights_);
  j["classifier_bias"] = MatrixJson(classifier_bias_);
  return j.dump();
}

Status CrbmModel::Deserialize(const std::string& text) {
  ANCHORING_ASSIGN_OR_RETURN(const nlohmann::json j, ParseObject(text, "crbm: model is "));
  int order = 0, hidden = 0, width = 0, classes = 0;
  ANCHORING_RETURN_IF_ERROR(ReadInt(j, "order", 1, order));
  ANCHORING_RETURN_IF_ERROR(ReadInt(j, "hidden_units", 1, hidden));
  ANCHORING_RETURN_IF_ERROR(ReadInt(j, "input_width", 1, width));
  ANCHORING_RETURN_IF_ERROR(ReadInt(j, "classes", 1, classes));
  CrbmParameters<float> p;
  Eigen::MatrixXf b, c, u, d;
  ANCHORING_RETURN_IF_ERROR(ReadMatrix(j, "W", hidden, width, p.weights));
  ANCHORING_RETURN_IF_ERROR(ReadMatrix(j, "A", width, static_cast<Eigen::Index>(width) * order, p.autoregressive));
  ANCHORING_RETURN_IF_ERROR(ReadMatrix(j, "B", hidden, static_cast<Eigen::Index>(width) * order, p.past_to_hidden));
  ANCHORING_RETURN_IF_ERROR(ReadMatrix(j, "b", hidden, 1, b));
  ANCHORING_RETURN_IF_ERROR(ReadMatrix(j, "c", width, 1, c));
  ANCHORING_RETURN_IF_ERROR(ReadMatrix(j, "classifier_weights", classes, hidden, u));
  ANCHORING_RETURN_IF_ERROR(ReadMatrix(j, "classifier_bias", classes, 1, d));
  p.hidden_bias = b.col(0);
  p.visible_bias = c.col(0);
  options_.order = order;
  options_.hidden_units = hidden;
  parameters_ = std::move(p);
  classifier_weights_ = std::move(u);
  classifier_bias_ = d.col(0);
  log_ = CrbmTrainingLog{};
  return OkStatus();
}

}  // namespace anchoring::learning
