// LSTM action classifier: Persson et al. 2017 §3.3.3 Eqs. 8-14, trained by
// BPTT and Adam (§4.1.3). See lstm.h for the contract.
//
// Data layout of a minibatch (the reason training is fast): B sequences are
// laid side by side, time-major, so column t*B + b of every T*B-wide matrix
// is sample t of sequence b. The input projection W_x v(t) + b of all steps
// is then one matrix-matrix product before the time loop, the readout and its
// gradient are one product after it, and the time loop itself does only the
// recurrent product W_h h(t-1) (4H x H times H x B) and coefficient-wise
// gate arithmetic on preallocated blocks. Shorter sequences are padded at the
// end with zero samples whose loss weight is zero: the padding comes after
// every real sample of its sequence, so it cannot change a real sample's
// forward values, and its backward values are exactly zero (nothing flows
// into a padded step from the loss, nor from later padded steps).
//
// The default hyper-parameters (lstm.h) were chosen on the validation split
// of synthetic two-anchor actions of the paper's size (1,800 training
// sequences of 80-150 samples x 12 features, 5 classes): Adam's step 1e-2
// reached the validation plateau in fewer epochs than 3e-3 or 1e-3 and no
// worse; clipping at norm 1 (rather than 5) removed the loss spikes between
// epochs; halving the step on a plateau changed the final accuracy little
// but is the paper's "adaptive learning rate"; 32 sequences a batch balance
// the number of Adam steps per epoch against the efficiency of the B-column
// products. Validation accuracies of these choices were within 0.5% of each
// other; the errors left were in the first tenth of each action, where the
// synthetic classes look alike.
#include "anchoring/learning/lstm.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <random>
#include <utility>

#include "json_rows.h"

namespace anchoring::learning {

namespace {

template <typename S>
using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <typename S>
using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
template <typename S>
using RowVec = Eigen::Matrix<S, 1, Eigen::Dynamic>;

// ---------------------------------------------------------------- batches

// Grows `m` to rows x (at least cols), never shrinks it. The buffers below
// are used through their first `columns` columns only, so a Fit allocates
// them in its first batches and reuses them after (the batches' widths vary).
template <typename M>
void Reserve(M& m, Eigen::Index rows, Eigen::Index cols) {
  if (m.rows() != rows || m.cols() < cols) m.resize(rows, cols);
}

// B sequences side by side (see the layout note at the top).
template <typename S>
struct Batch {
  int size = 0;               // B
  int steps = 0;              // T, the longest sequence's length
  Eigen::Index columns = 0;   // T*B
  int samples = 0;            // N, the real (unpadded) samples
  Mat<S> x;                   // D x T*B, zero where padded
  std::vector<int> labels;    // B
  RowVec<S> weight;           // 1 x T*B: 1/N on real samples, 0 on padding
};

template <typename S>
void MakeBatch(const std::vector<const Sequence*>& sequences, int width, Batch<S>& batch) {
  const int size = static_cast<int>(sequences.size());
  int steps = 0, samples = 0;
  for (const Sequence* s : sequences) {
    steps = std::max(steps, static_cast<int>(s->x.rows()));
    samples += static_cast<int>(s->x.rows());
  }
  batch.size = size;
  batch.steps = steps;
  batch.columns = static_cast<Eigen::Index>(steps) * size;
  batch.samples = samples;
  Reserve(batch.x, width, batch.columns);
  Reserve(batch.weight, 1, batch.columns);
  batch.x.leftCols(batch.columns).setZero();
  batch.weight.leftCols(batch.columns).setZero();
  batch.labels.resize(size);
  const S w = S(1) / static_cast<S>(samples);
  for (int b = 0; b < size; ++b) {
    const Sequence& s = *sequences[b];
    batch.labels[b] = s.label;
    for (int t = 0; t < s.x.rows(); ++t) {
      const Eigen::Index column = static_cast<Eigen::Index>(t) * size + b;
      batch.x.col(column) = s.x.row(t).transpose().template cast<S>();
      batch.weight(column) = w;
    }
  }
}

// ---------------------------------------------------------------- forward

// What the forward pass keeps for the backward pass (first columns used).
template <typename S>
struct Trace {
  Mat<S> gates;       // 4H x T*B: i, o, f (after the sigmoid) and g (after tanh)
  Mat<S> c;           // H x (T+1)*B: block 0 is c(-1) = 0, block t+1 is c(t)
  Mat<S> h;           // H x (T+1)*B: likewise h(-1) = 0, h(t)
  Mat<S> tanh_c;      // H x T*B: tanh(c(t))
  Mat<S> logits;      // C x T*B: W_z h(t) + b_z minus its column maximum
  Mat<S> p;           // C x T*B: z(t), Eq. 14'
  RowVec<S> log_sum;  // 1 x T*B: log of the column sum of exp(logits)
};

template <typename S>
void Forward(const LstmParameters<S>& params, const Batch<S>& batch, Trace<S>& trace) {
  const Eigen::Index hidden = params.hidden();
  const Eigen::Index size = batch.size;
  const Eigen::Index width = batch.columns;
  Reserve(trace.gates, 4 * hidden, width);
  Reserve(trace.c, hidden, width + size);
  Reserve(trace.h, hidden, width + size);
  Reserve(trace.tanh_c, hidden, width);
  Reserve(trace.logits, params.classes(), width);
  Reserve(trace.p, params.classes(), width);
  Reserve(trace.log_sum, 1, width);

  // Eqs. 8-11, the input part of every step at once.
  trace.gates.leftCols(width).noalias() = params.w_x * batch.x.leftCols(width);
  trace.gates.leftCols(width).colwise() += params.b;
  trace.c.leftCols(size).setZero();
  trace.h.leftCols(size).setZero();

  for (Eigen::Index t = 0; t < batch.steps; ++t) {
    auto gates = trace.gates.middleCols(t * size, size);
    if (t > 0) gates.noalias() += params.w_h * trace.h.middleCols(t * size, size);  // h(t-1)
    gates.topRows(3 * hidden).array() = gates.topRows(3 * hidden).array().logistic();  // i, o, f: Eqs. 8-10
    gates.bottomRows(hidden).array() = gates.bottomRows(hidden).array().tanh();        // g: Eq. 11
    const auto i = gates.topRows(hidden).array();
    const auto o = gates.middleRows(hidden, hidden).array();
    const auto f = gates.middleRows(2 * hidden, hidden).array();
    const auto g = gates.bottomRows(hidden).array();
    auto c = trace.c.middleCols((t + 1) * size, size);
    c.array() = f * trace.c.middleCols(t * size, size).array() + i * g;  // Eq. 12
    auto tanh_c = trace.tanh_c.middleCols(t * size, size);
    tanh_c.array() = c.array().tanh();
    trace.h.middleCols((t + 1) * size, size).array() = o * tanh_c.array();  // Eq. 13
  }

  // Eq. 14', every step at once, with a stable log-sum-exp.
  auto logits = trace.logits.leftCols(width);
  auto p = trace.p.leftCols(width);
  auto log_sum = trace.log_sum.leftCols(width);
  logits.noalias() = params.w_z * trace.h.middleCols(size, width);
  logits.colwise() += params.b_z;
  log_sum = logits.colwise().maxCoeff();  // the maximum, for now
  logits.rowwise() -= log_sum;
  p.array() = logits.array().exp();
  log_sum = p.colwise().sum();  // the sum, for now
  p.array().rowwise() /= log_sum.array();
  log_sum.array() = log_sum.array().log();
}

// Mean per-sample cross-entropy of a forward pass.
template <typename S>
S Loss(const Batch<S>& batch, const Trace<S>& trace) {
  S loss = 0;
  for (Eigen::Index column = 0; column < batch.columns; ++column) {
    if (batch.weight(column) == S(0)) continue;
    const int label = batch.labels[column % batch.size];
    loss -= batch.weight(column) * (trace.logits(label, column) - trace.log_sum(column));
  }
  return loss;
}

// Samples whose most probable class is the label.
template <typename S>
int Correct(const Batch<S>& batch, const Trace<S>& trace) {
  int correct = 0;
  for (Eigen::Index column = 0; column < batch.columns; ++column) {
    if (batch.weight(column) == S(0)) continue;
    Eigen::Index best = 0;
    trace.p.col(column).maxCoeff(&best);
    correct += best == batch.labels[column % batch.size];
  }
  return correct;
}

// --------------------------------------------------------------- backward

// Buffers of the backward pass, kept between batches (first columns used).
template <typename S>
struct Backprop {
  Mat<S> d_logits;                      // C x T*B
  Mat<S> d_h_out;                       // H x T*B: from the readout
  Mat<S> d_gates;                       // 4H x T*B: with respect to the gates' pre-activations
  Mat<S> d_h, d_h_next, d_c, d_c_next;  // H x B
};

// BPTT through Eqs. 14', 13, 12 and 8-11 (Graves and Schmidhuber 2005).
template <typename S>
void Backward(const LstmParameters<S>& params, const Batch<S>& batch, const Trace<S>& trace, Backprop<S>& work,
              LstmParameters<S>& gradient) {
  const Eigen::Index hidden = params.hidden();
  const Eigen::Index size = batch.size;
  const Eigen::Index width = batch.columns;
  Reserve(work.d_logits, params.classes(), width);
  Reserve(work.d_h_out, hidden, width);
  Reserve(work.d_gates, 4 * hidden, width);
  Reserve(work.d_h, hidden, size);
  Reserve(work.d_c, hidden, size);
  Reserve(work.d_h_next, hidden, size);
  Reserve(work.d_c_next, hidden, size);
  const auto h_prev = trace.h.leftCols(width);        // block t is h(t-1)
  const auto h_out = trace.h.middleCols(size, width);  // block t is h(t)

  // d loss / d (W_z h + b_z) = weight * (z - onehot(label)).
  auto d_logits = work.d_logits.leftCols(width);
  d_logits = trace.p.leftCols(width);
  for (Eigen::Index column = 0; column < width; ++column) d_logits(batch.labels[column % size], column) -= S(1);
  d_logits.array().rowwise() *= batch.weight.leftCols(width).array();
  gradient.w_z.noalias() = d_logits * h_out.transpose();
  gradient.b_z = d_logits.rowwise().sum();
  work.d_h_out.leftCols(width).noalias() = params.w_z.transpose() * d_logits;

  auto d_h_next = work.d_h_next.leftCols(size);  // W_h^T d_gates(t+1)
  auto d_c_next = work.d_c_next.leftCols(size);  // d c(t+1) * f(t+1)
  auto d_h = work.d_h.leftCols(size);
  auto d_c = work.d_c.leftCols(size);
  d_h_next.setZero();
  d_c_next.setZero();
  for (Eigen::Index t = batch.steps - 1; t >= 0; --t) {
    const auto gates = trace.gates.middleCols(t * size, size);
    const auto i = gates.topRows(hidden).array();
    const auto o = gates.middleRows(hidden, hidden).array();
    const auto f = gates.middleRows(2 * hidden, hidden).array();
    const auto g = gates.bottomRows(hidden).array();
    const auto tanh_c = trace.tanh_c.middleCols(t * size, size).array();
    const auto c_prev = trace.c.middleCols(t * size, size).array();
    auto d_gates = work.d_gates.middleCols(t * size, size);

    d_h = work.d_h_out.middleCols(t * size, size) + d_h_next;                           // Eqs. 13-14'
    d_c.array() = d_h.array() * o * (S(1) - tanh_c.square()) + d_c_next.array();       // Eqs. 12-13
    d_gates.topRows(hidden).array() = d_c.array() * g * i * (S(1) - i);                  // i, Eq. 8
    d_gates.middleRows(hidden, hidden).array() = d_h.array() * tanh_c * o * (S(1) - o);  // o, Eq. 9
    d_gates.middleRows(2 * hidden, hidden).array() = d_c.array() * c_prev * f * (S(1) - f);  // f, Eq. 10
    d_gates.bottomRows(hidden).array() = d_c.array() * i * (S(1) - g.square());              // g, Eq. 11
    d_c_next.array() = d_c.array() * f;
    if (t > 0) d_h_next.noalias() = params.w_h.transpose() * d_gates;
  }

  const auto d_gates = work.d_gates.leftCols(width);
  gradient.w_x.noalias() = d_gates * batch.x.leftCols(width).transpose();
  gradient.w_h.noalias() = d_gates * h_prev.transpose();  // step 0 meets h(-1) = 0
  gradient.b = d_gates.rowwise().sum();
}

template <typename S>
void CheckParameters(const LstmParameters<S>& p) {
  const Eigen::Index h = p.w_h.cols();
  ANCHORING_THROW_UNLESS(h >= 1 && p.w_h.rows() == 4 * h && p.w_x.rows() == 4 * h && p.w_x.cols() >= 1 &&
                             p.b.size() == 4 * h && p.w_z.cols() == h && p.w_z.rows() >= 1 &&
                             p.b_z.size() == p.w_z.rows(),
                         p.w_x.rows(), p.w_x.cols(), p.w_h.rows(), p.w_h.cols(), p.b.size(), p.w_z.rows(),
                         p.w_z.cols(), p.b_z.size());
}

// ------------------------------------------------------------------ Adam

// The five parameter blocks as flat vectors, for Adam and clipping.
template <typename S>
std::vector<Eigen::Map<Vec<S>>> Blocks(LstmParameters<S>& p) {
  std::vector<Eigen::Map<Vec<S>>> blocks;
  blocks.emplace_back(p.w_x.data(), p.w_x.size());
  blocks.emplace_back(p.w_h.data(), p.w_h.size());
  blocks.emplace_back(p.b.data(), p.b.size());
  blocks.emplace_back(p.w_z.data(), p.w_z.size());
  blocks.emplace_back(p.b_z.data(), p.b_z.size());
  return blocks;
}

template <typename S>
LstmParameters<S> ZerosLike(const LstmParameters<S>& p) {
  LstmParameters<S> z;
  z.w_x.setZero(p.w_x.rows(), p.w_x.cols());
  z.w_h.setZero(p.w_h.rows(), p.w_h.cols());
  z.b.setZero(p.b.size());
  z.w_z.setZero(p.w_z.rows(), p.w_z.cols());
  z.b_z.setZero(p.b_z.size());
  return z;
}

// Kingma and Ba 2014, Algorithm 1 (beta1 0.9, beta2 0.999, epsilon 1e-8).
class Adam {
 public:
  Adam(const LstmParameters<float>& like, float learning_rate)
      : m_(ZerosLike(like)), v_(ZerosLike(like)), learning_rate_(learning_rate) {}

  void Decay(float factor) { learning_rate_ *= factor; }

  void Update(LstmParameters<float>& params, LstmParameters<float>& gradient) {
    ++steps_;
    const float correction1 = 1.0f - static_cast<float>(std::pow(kBeta1, steps_));
    const float correction2 = 1.0f - static_cast<float>(std::pow(kBeta2, steps_));
    const float step = learning_rate_ * std::sqrt(correction2) / correction1;
    const float epsilon = kEpsilon * std::sqrt(correction2);  // so that epsilon is added to sqrt(corrected v)
    auto p = Blocks(params);
    auto g = Blocks(gradient);
    auto m = Blocks(m_);
    auto v = Blocks(v_);
    for (std::size_t k = 0; k < p.size(); ++k) {
      m[k] = kBeta1 * m[k] + (1.0f - kBeta1) * g[k];
      v[k].array() = kBeta2 * v[k].array() + (1.0f - kBeta2) * g[k].array().square();
      p[k].array() -= step * m[k].array() / (v[k].array().sqrt() + epsilon);
    }
  }

 private:
  static constexpr float kBeta1 = 0.9f, kBeta2 = 0.999f, kEpsilon = 1e-8f;
  LstmParameters<float> m_, v_;
  float learning_rate_;
  int steps_ = 0;
};

// Scales the gradient so that its global L2 norm is at most `limit`.
void ClipGlobalNorm(LstmParameters<float>& gradient, float limit) {
  double squared = 0;
  for (const auto& block : Blocks(gradient)) squared += static_cast<double>(block.squaredNorm());
  const double norm = std::sqrt(squared);
  if (!(norm > limit)) return;
  const float scale = static_cast<float>(limit / norm);
  for (auto& block : Blocks(gradient)) block *= scale;
}

// ---------------------------------------------------------- random numbers

// std::mt19937_64's sequence is fixed by the standard, but the standard
// distributions are not, so the few we need are written here: a fit is
// then the same on every standard library.
class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}
  // Uniform in [-limit, limit).
  float Symmetric(float limit) {
    const double unit = static_cast<double>(engine_() >> 11) * 0x1.0p-53;  // [0, 1)
    return static_cast<float>((2.0 * unit - 1.0) * limit);
  }
  // Uniform in [0, n), n >= 1 (the modulo bias is below 2^-40 for our n).
  std::size_t Below(std::size_t n) { return static_cast<std::size_t>(engine_() % n); }
  template <typename T>
  void Shuffle(std::vector<T>& v) {
    for (std::size_t k = v.size(); k > 1; --k) std::swap(v[k - 1], v[Below(k)]);
  }

 private:
  std::mt19937_64 engine_;
};

// Xavier/Glorot uniform weights, zero biases but b_f = forget_bias.
LstmParameters<float> Initialise(int inputs, int hidden, int classes, float forget_bias, Random& random) {
  LstmParameters<float> p;
  auto fill = [&random](Mat<float>& m, Eigen::Index rows, Eigen::Index cols, double fan_in, double fan_out) {
    const float limit = static_cast<float>(std::sqrt(6.0 / (fan_in + fan_out)));
    m.resize(rows, cols);
    for (Eigen::Index c = 0; c < cols; ++c)
      for (Eigen::Index r = 0; r < rows; ++r) m(r, c) = random.Symmetric(limit);
  };
  fill(p.w_x, 4 * hidden, inputs, inputs, hidden);  // each gate is an inputs -> hidden layer
  fill(p.w_h, 4 * hidden, hidden, hidden, hidden);
  fill(p.w_z, classes, hidden, hidden, classes);
  p.b.setZero(4 * hidden);
  p.b.segment(2 * hidden, hidden).setConstant(forget_bias);
  p.b_z.setZero(classes);
  return p;
}

// ------------------------------------------------------------- validation

Status CheckSequences(const std::vector<Sequence>& sequences, const char* name, int width, int classes) {
  for (std::size_t k = 0; k < sequences.size(); ++k) {
    const Sequence& s = sequences[k];
    const std::string where = std::string("lstm: ") + name + "[" + std::to_string(k) + "]";
    if (s.x.rows() == 0) return InvalidArgumentError(where + " has no samples");
    if (s.x.cols() != width)
      return InvalidArgumentError(where + " has " + std::to_string(s.x.cols()) + " features, expected " +
                                  std::to_string(width));
    if (s.label < 0 || s.label >= classes)
      return InvalidArgumentError(where + " has label " + std::to_string(s.label) + " outside [0, " +
                                  std::to_string(classes) + ")");
    if (!s.x.allFinite()) return InvalidArgumentError(where + " has a value that is not finite");
  }
  return OkStatus();
}

// Per-sample accuracy of `params` on `sequences`, in batches.
double Accuracy(const LstmParameters<float>& params, const std::vector<Sequence>& sequences, std::size_t batch_size) {
  Batch<float> batch;
  Trace<float> trace;
  std::vector<const Sequence*> members;
  long correct = 0, samples = 0;
  for (std::size_t begin = 0; begin < sequences.size(); begin += batch_size) {
    members.clear();
    for (std::size_t k = begin; k < std::min(sequences.size(), begin + batch_size); ++k)
      members.push_back(&sequences[k]);
    MakeBatch(members, params.input_width(), batch);
    Forward(params, batch, trace);
    correct += Correct(batch, trace);
    samples += batch.samples;
  }
  return samples == 0 ? 0.0 : static_cast<double>(correct) / static_cast<double>(samples);
}

// ------------------------------------------------------------------- JSON


nlohmann::json VectorJson(const Vec<float>& v) { return std::vector<float>(v.data(), v.data() + v.size()); }

bool FiniteNumber(const nlohmann::json& j) { return j.is_number() && std::isfinite(j.get<double>()); }

// A rows x cols member written as an array of rows; false if it is not one.
bool ReadMatrix(const nlohmann::json& j, Eigen::Index rows, Eigen::Index cols, Mat<float>& out) {
  if (!j.is_array() || static_cast<Eigen::Index>(j.size()) != rows) return false;
  if (!j[0].is_array() || static_cast<Eigen::Index>(j[0].size()) != cols) return false;  // before allocating
  out.resize(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r) {
    const nlohmann::json& row = j[r];
    if (!row.is_array() || static_cast<Eigen::Index>(row.size()) != cols) return false;
    for (Eigen::Index c = 0; c < cols; ++c) {
      if (!FiniteNumber(row[c])) return false;
      out(r, c) = row[c].get<float>();
    }
  }
  return true;
}

bool ReadVector(const nlohmann::json& j, Eigen::Index size, Vec<float>& out) {
  if (!j.is_array() || static_cast<Eigen::Index>(j.size()) != size) return false;
  out.resize(size);
  for (Eigen::Index k = 0; k < size; ++k) {
    if (!FiniteNumber(j[k])) return false;
    out(k) = j[k].get<float>();
  }
  return true;
}

constexpr const char* kGateOrder = "i,o,f,g";

// The online state: the cell and hidden vectors of Eqs. 12-13.
struct LstmState : OnlineState {
  Eigen::VectorXf h, c;
};

}  // namespace

// ---------------------------------------------------------- public functions

template <typename Scalar>
Scalar LstmCrossEntropy(const LstmParameters<Scalar>& parameters, const std::vector<Sequence>& batch,
                        LstmParameters<Scalar>* gradient) {
  CheckParameters(parameters);
  ANCHORING_THROW_UNLESS(!batch.empty(), batch.size());
  std::vector<const Sequence*> members;
  for (const Sequence& s : batch) {
    ANCHORING_THROW_UNLESS(s.x.rows() >= 1 && s.x.cols() == parameters.input_width() && s.label >= 0 &&
                               s.label < parameters.classes(),
                           s.x.rows(), s.x.cols(), s.label);
    members.push_back(&s);
  }
  Batch<Scalar> b;
  Trace<Scalar> trace;
  MakeBatch(members, parameters.input_width(), b);
  Forward(parameters, b, trace);
  if (gradient != nullptr) {
    Backprop<Scalar> work;
    Backward(parameters, b, trace, work, *gradient);
  }
  return Loss(b, trace);
}

template float LstmCrossEntropy<float>(const LstmParameters<float>&, const std::vector<Sequence>&,
                                       LstmParameters<float>*);
template double LstmCrossEntropy<double>(const LstmParameters<double>&, const std::vector<Sequence>&,
                                         LstmParameters<double>*);

LstmModel::LstmModel(LstmOptions options) : options_(options) {
  ANCHORING_THROW_UNLESS(options.hidden >= 1 && options.learning_rate > 0 && options.batch_size >= 1 &&
                             options.clip_norm > 0 && options.patience >= 1 && options.plateau >= 1 &&
                             options.decay > 0 && options.decay <= 1,
                         options.hidden, options.learning_rate, options.batch_size, options.clip_norm,
                         options.patience, options.plateau, options.decay);
}

Status LstmModel::Fit(const std::vector<Sequence>& train, const std::vector<Sequence>& validation, int classes,
                      const FitOptions& options) {
  ANCHORING_THROW_UNLESS(options.max_epochs >= 1, options.max_epochs);
  const auto start = std::chrono::steady_clock::now();
  if (train.empty()) return InvalidArgumentError("lstm: no training sequences");
  if (classes < 1) return InvalidArgumentError("lstm: classes is " + std::to_string(classes) + ", expected >= 1");
  const int width = static_cast<int>(train.front().x.cols());
  if (width < 1) return InvalidArgumentError("lstm: train[0] has no features");
  ANCHORING_RETURN_IF_ERROR(CheckSequences(train, "train", width, classes));
  ANCHORING_RETURN_IF_ERROR(CheckSequences(validation, "validation", width, classes));
  const std::vector<Sequence>& held_out = validation.empty() ? train : validation;

  Random random(options.seed);
  LstmParameters<float> params = Initialise(width, options_.hidden, classes, options_.forget_bias, random);
  LstmParameters<float> gradient = ZerosLike(params);
  LstmParameters<float> best = params;
  double best_accuracy = -1;
  Adam adam(params, options_.learning_rate);

  // Each epoch: shuffle, sort windows of 8 batches by length (so that a
  // batch pads little), cut into batches, shuffle the batches.
  const std::size_t batch_size = static_cast<std::size_t>(options_.batch_size);
  const std::size_t window = 8 * batch_size;
  std::vector<const Sequence*> order;
  for (const Sequence& s : train) order.push_back(&s);
  std::vector<std::vector<const Sequence*>> batches;
  Batch<float> batch;
  Trace<float> trace;
  Backprop<float> work;

  int since_best = 0;
  for (int epoch = 1; epoch <= options.max_epochs; ++epoch) {
    if (options.stop.stop_requested()) return CancelledError("lstm: fitting stopped");
    random.Shuffle(order);
    for (std::size_t begin = 0; begin < order.size(); begin += window) {
      const auto end = order.begin() + static_cast<std::ptrdiff_t>(std::min(order.size(), begin + window));
      std::stable_sort(order.begin() + static_cast<std::ptrdiff_t>(begin), end,
                       [](const Sequence* a, const Sequence* b) { return a->x.rows() < b->x.rows(); });
    }
    batches.clear();
    for (std::size_t begin = 0; begin < order.size(); begin += batch_size)
      batches.emplace_back(order.begin() + static_cast<std::ptrdiff_t>(begin),
                           order.begin() + static_cast<std::ptrdiff_t>(std::min(order.size(), begin + batch_size)));
    random.Shuffle(batches);

    double loss_sum = 0;
    long samples = 0;
    for (const auto& members : batches) {
      MakeBatch(members, width, batch);
      Forward(params, batch, trace);
      loss_sum += static_cast<double>(Loss(batch, trace)) * batch.samples;
      samples += batch.samples;
      Backward(params, batch, trace, work, gradient);
      ClipGlobalNorm(gradient, options_.clip_norm);
      adam.Update(params, gradient);
    }

    const double accuracy = Accuracy(params, held_out, batch_size);
    if (accuracy > best_accuracy) {
      best_accuracy = accuracy;
      best = params;
      since_best = 0;
    } else {
      ++since_best;
      if (since_best % options_.plateau == 0) adam.Decay(options_.decay);
    }
    if (options.on_epoch) {
      EpochReport report;
      report.epoch = epoch;
      report.max_epochs = options.max_epochs;
      report.loss = loss_sum / static_cast<double>(samples);
      report.validation_accuracy = accuracy;
      report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      options.on_epoch(report);
    }
    if (since_best >= options_.patience) break;
  }
  parameters_ = std::move(best);
  return OkStatus();
}

Eigen::MatrixXf LstmModel::Predict(const Eigen::MatrixXf& x) const {
  ANCHORING_THROW_UNLESS(fitted(), "lstm: Predict before Fit or Deserialize");
  ANCHORING_THROW_UNLESS(x.cols() == input_width(), x.cols(), input_width());
  // Literally the online path, so that Predict's rows equal Step's outputs
  // bit for bit; a 50-unit step costs microseconds.
  Eigen::MatrixXf out(x.rows(), classes());
  std::unique_ptr<OnlineState> state = Start();
  Eigen::VectorXf sample(x.cols());
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    sample = x.row(t).transpose();
    out.row(t) = Step(*state, sample).transpose();
  }
  return out;
}

std::unique_ptr<OnlineState> LstmModel::Start() const {
  ANCHORING_THROW_UNLESS(fitted(), "lstm: Start before Fit or Deserialize");
  auto state = std::make_unique<LstmState>();
  state->h.setZero(parameters_.hidden());
  state->c.setZero(parameters_.hidden());
  return state;
}

Eigen::VectorXf LstmModel::Step(OnlineState& state, const Eigen::VectorXf& sample) const {
  ANCHORING_THROW_UNLESS(fitted(), "lstm: Step before Fit or Deserialize");
  auto* s = dynamic_cast<LstmState*>(&state);
  const Eigen::Index hidden = parameters_.hidden();
  ANCHORING_THROW_UNLESS(s != nullptr && s->h.size() == hidden && s->c.size() == hidden,
                         "lstm: state is not from this model's Start()");
  ANCHORING_THROW_UNLESS(sample.size() == input_width(), sample.size(), input_width());
  const LstmParameters<float>& p = parameters_;
  Eigen::VectorXf gates = p.b;
  gates.noalias() += p.w_x * sample;
  gates.noalias() += p.w_h * s->h;
  gates.head(3 * hidden).array() = gates.head(3 * hidden).array().logistic();  // i, o, f: Eqs. 8-10
  gates.tail(hidden).array() = gates.tail(hidden).array().tanh();            // g: Eq. 11
  s->c = gates.segment(2 * hidden, hidden).cwiseProduct(s->c) + gates.head(hidden).cwiseProduct(gates.tail(hidden));
  s->h = gates.segment(hidden, hidden).cwiseProduct(s->c.array().tanh().matrix());  // Eq. 13
  Eigen::VectorXf z = p.b_z;
  z.noalias() += p.w_z * s->h;
  z.array() = (z.array() - z.maxCoeff()).exp();  // Eq. 14'
  return z / z.sum();
}

std::string LstmModel::Serialize() const {
  ANCHORING_THROW_UNLESS(fitted(), "lstm: Serialize before Fit or Deserialize");
  nlohmann::json j;
  j["hidden"] = parameters_.hidden();
  j["input_width"] = parameters_.input_width();
  j["classes"] = parameters_.classes();
  j["gates"] = kGateOrder;
  j["w_x"] = RowsJson(parameters_.w_x);
  j["w_h"] = RowsJson(parameters_.w_h);
  j["b"] = VectorJson(parameters_.b);
  j["w_z"] = RowsJson(parameters_.w_z);
  j["b_z"] = VectorJson(parameters_.b_z);
  return j.dump();
}

Status LstmModel::Deserialize(const std::string& json) {
  ANCHORING_ASSIGN_OR_RETURN(const nlohmann::json j, ParseObject(json, "lstm: model is "));
  auto positive = [&j](const char* name, int& out) {
    if (!j.contains(name) || !j[name].is_number_integer() || j[name].get<long long>() < 1 ||
        j[name].get<long long>() > 1'000'000)
      return false;
    out = j[name].get<int>();
    return true;
  };
  auto bad = [](const std::string& name, const std::string& what) {
    return DataLossError("lstm: member '" + name + "' is missing or not " + what);
  };
  int hidden = 0, width = 0, classes = 0;
  if (!positive("hidden", hidden)) return bad("hidden", "a positive integer");
  if (!positive("input_width", width)) return bad("input_width", "a positive integer");
  if (!positive("classes", classes)) return bad("classes", "a positive integer");
  if (!j.contains("gates") || j["gates"] != kGateOrder) return bad("gates", std::string("\"") + kGateOrder + "\"");
  auto shape = [](Eigen::Index rows, Eigen::Index cols) {
    return "a " + std::to_string(rows) + " x " + std::to_string(cols) + " array of rows of finite numbers";
  };
  auto length = [](Eigen::Index size) { return "an array of " + std::to_string(size) + " finite numbers"; };
  LstmParameters<float> p;
  const Eigen::Index h4 = 4 * static_cast<Eigen::Index>(hidden);
  if (!j.contains("w_x") || !ReadMatrix(j["w_x"], h4, width, p.w_x)) return bad("w_x", shape(h4, width));
  if (!j.contains("w_h") || !ReadMatrix(j["w_h"], h4, hidden, p.w_h)) return bad("w_h", shape(h4, hidden));
  if (!j.contains("b") || !ReadVector(j["b"], h4, p.b)) return bad("b", length(h4));
  if (!j.contains("w_z") || !ReadMatrix(j["w_z"], classes, hidden, p.w_z)) return bad("w_z", shape(classes, hidden));
  if (!j.contains("b_z") || !ReadVector(j["b_z"], classes, p.b_z)) return bad("b_z", length(classes));
  parameters_ = std::move(p);
  options_.hidden = hidden;
  return OkStatus();
}

}  // namespace anchoring::learning
