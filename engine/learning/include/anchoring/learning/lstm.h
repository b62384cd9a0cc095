// The LSTM action classifier of Persson et al. 2017, "Learning Actions to
// Improve the Perceptual Anchoring of Objects", §3.3.3 (Eqs. 8-14), trained
// as §4.1.3 says (backpropagation through time, Adam) with the hidden size
// of §4.2.2 (10..100 units, 50 chosen).
//
// One recurrent layer, for each sample v(t) of a sequence (Eqs. 8-13):
//   i(t) = sigmoid(W_ih h(t-1) + W_ix v(t) + b_i)      input gate   (8)
//   o(t) = sigmoid(W_oh h(t-1) + W_ox v(t) + b_o)      output gate  (9)
//   f(t) = sigmoid(W_fh h(t-1) + W_fx v(t) + b_f)      forget gate  (10)
//   g(t) = tanh   (W_gh h(t-1) + W_gx v(t) + b_g)      cell input   (11)
//   c(t) = f(t) * c(t-1) + i(t) * g(t)                 cell         (12)
//   h(t) = o(t) * tanh(c(t))                           hidden       (13)
// with h(-1) = c(-1) = 0. Eq. 14 writes z(t) = softmax(h(t)); since h has H
// units and there are C classes, we read out through a linear layer, as
// LightNet (the paper's implementation) and every LSTM classifier does:
//   z(t) = softmax(W_zh h(t) + b_z)                                 (14')
// so every sample gets class probabilities from itself and the samples
// before it only (causal; online Step gives exactly Predict's rows).
//
// Training (Fit) minimises the mean per-sample cross-entropy, every sample
// carrying its sequence's label, over minibatches of whole sequences (full
// BPTT, no truncation; sequences of a batch are padded at the end and the
// padding carries no loss, which leaves the real samples' gradient exact).
// Adam (Kingma and Ba 2014) with the global gradient norm clipped
// (Pascanu et al. 2013), Xavier-uniform weights, forget-gate bias 1, and
// early stopping on the validation per-sample accuracy: Fit keeps the
// parameters of the best validation epoch, halves the Adam step after every
// `plateau` epochs without improvement (the paper's "adaptive learning
// rate"), and stops after `patience` such epochs (or max_epochs). All arithmetic is float (Eigen,
// single-threaded); a fit is deterministic for a FitOptions::seed.
//
// Thread-safety: Fit and Deserialize are not thread-safe; a fitted model's
// const methods (Predict, Start, Step, Serialize) may run on several threads
// at once, each Step on its own OnlineState.
#ifndef ANCHORING_LEARNING_LSTM_H_
#define ANCHORING_LEARNING_LSTM_H_

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "anchoring/learning/model.h"

namespace anchoring::learning {

/// Hyper-parameters; the defaults are the ones chosen on validation data
/// (see lstm.cc for how).
struct LstmOptions {
  int hidden = 50;               // H, hidden units; the paper's §4.2.2 picks 50 from 10..100
  float learning_rate = 1e-2f;   // Adam step size
  int batch_size = 32;           // sequences per minibatch (one Adam step each)
  float clip_norm = 1.0f;        // the gradient's global L2 norm is clipped to this
  int patience = 10;             // epochs without a better validation accuracy before stopping
  int plateau = 4;               // ... and before the Adam step is multiplied by `decay`, and again
  float decay = 0.5f;            // every `plateau` epochs after that (1 keeps the step fixed)
  float forget_bias = 1.0f;      // initial b_f, so that the cell remembers from the start
};

/// The parameters of Eqs. 8-14'. The four gates are stacked by rows in the
/// order i, o, f, g (Eqs. 8, 9, 10, 11): rows [k*H, (k+1)*H) of w_x, w_h and
/// b belong to gate k.
template <typename Scalar>
struct LstmParameters {
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  Matrix w_x;  // 4H x D: W_ix, W_ox, W_fx, W_gx
  Matrix w_h;  // 4H x H: W_ih, W_oh, W_fh, W_gh
  Vector b;    // 4H:     b_i, b_o, b_f, b_g
  Matrix w_z;  // C x H:  readout W_zh
  Vector b_z;  // C

  int hidden() const { return static_cast<int>(w_h.cols()); }
  int input_width() const { return static_cast<int>(w_x.cols()); }
  int classes() const { return static_cast<int>(w_z.rows()); }
};

/// The mean per-sample cross-entropy -log z_label(t) over every sample of
/// every sequence in `batch`, and, when `gradient` is not null, its exact
/// gradient with respect to every parameter by backpropagation through time
/// (written into *gradient, resized to the parameters' shapes). This is the
/// function Fit descends; it is public so that tests can check it against
/// finite differences (in double). ProgrammerError when the batch is empty,
/// a sequence is empty or of another width, a label is out of range, or the
/// parameter shapes disagree.
template <typename Scalar>
Scalar LstmCrossEntropy(const LstmParameters<Scalar>& parameters, const std::vector<Sequence>& batch,
                        LstmParameters<Scalar>* gradient);

extern template float LstmCrossEntropy<float>(const LstmParameters<float>&, const std::vector<Sequence>&,
                                              LstmParameters<float>*);
extern template double LstmCrossEntropy<double>(const LstmParameters<double>&, const std::vector<Sequence>&,
                                                LstmParameters<double>*);

class LstmModel : public ActionModel {
 public:
  /// ProgrammerError unless hidden >= 1, learning_rate > 0, batch_size >= 1,
  /// clip_norm > 0, patience >= 1, plateau >= 1 and 0 < decay <= 1.
  explicit LstmModel(LstmOptions options = {});

  std::string kind() const override { return "lstm"; }

  /// Fits from a fresh seeded initialisation (any earlier fit is replaced).
  /// InvalidArgument when `train` is empty, a sequence has no samples, the
  /// widths differ, a value is not finite, classes < 1 or a label is outside
  /// [0, classes). With an empty `validation`, early stopping and the
  /// reported accuracy use the training set instead. ProgrammerError when
  /// options.max_epochs < 1. On error the model is left as it was.
  Status Fit(const std::vector<Sequence>& train, const std::vector<Sequence>& validation, int classes,
             const FitOptions& options) override;

  /// T x classes; ProgrammerError when not fitted or x.cols() != input_width().
  Eigen::MatrixXf Predict(const Eigen::MatrixXf& x) const override;
  /// h = c = 0. ProgrammerError when not fitted.
  std::unique_ptr<OnlineState> Start() const override;
  /// Advances (h, c) by one sample (Eqs. 8-13) and returns z (Eq. 14').
  /// ProgrammerError when `state` is not from this model's Start() or the
  /// sample's size is not input_width().
  Eigen::VectorXf Step(OnlineState& state, const Eigen::VectorXf& sample) const override;

  int classes() const override { return fitted() ? parameters_.classes() : 0; }
  int input_width() const override { return fitted() ? parameters_.input_width() : 0; }
  bool fitted() const { return parameters_.w_x.size() > 0; }
  const LstmOptions& options() const { return options_; }
  /// The fitted parameters (empty before Fit or Deserialize).
  const LstmParameters<float>& parameters() const { return parameters_; }

  /// {"hidden", "input_width", "classes", "gates": "i,o,f,g", "w_x", "w_h",
  /// "b", "w_z", "b_z"}; matrices as arrays of rows. Floats round-trip exactly.
  /// ProgrammerError when not fitted.
  std::string Serialize() const override;
  /// DataLoss naming the first missing or malformed member (wrong type,
  /// shape or a non-finite value); the model is unchanged on error.
  Status Deserialize(const std::string& json) override;

 private:
  LstmOptions options_;
  LstmParameters<float> parameters_;
};

}  // namespace anchoring::learning

#endif  // ANCHORING_LEARNING_LSTM_H_
