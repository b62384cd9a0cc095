// The conditional restricted Boltzmann machine (cRBM) of Taylor, Hinton and
// Roweis (2007), "Modeling human motion using binary latent variables", as the
// paper uses it (Persson et al. 2017, §3.3.2, Eqs. 3-5; training §4.1.3;
// model order and hidden units §4.2.2), with a softmax classifier on top.
//
// The model. Visible units v(t) are real (D features, normalised upstream, so
// unit variance); hidden units h(t) are binary (H of them). The last n samples
// v(t-1..t-n) (the model order) shift both layers' biases (paper Fig. 5A):
//   hidden  b^(t) = b + sum_k B_k v(t-k)
//   visible c^(t) = c + sum_k A_k v(t-k)
// and the energy is the Gaussian-visible form of the paper's Eq. 3 (Taylor
// 2007 §3, and his gaussiancrbm.m):
//   E(v, h | past) = 1/2 |v - c^(t)|^2 - h' W v - h' b^(t).
// Hence (Eq. 4) P(h_j = 1 | v, past) = sigmoid(b^(t)_j + W_j v), and
// (Eq. 5) v | h, past ~ Normal(c^(t) + W' h, I). The paper prints a sigmoid
// in Eq. 5, which is the binary-visible cRBM; for real-valued inputs Taylor's
// code uses this linear-Gaussian mean, and so do we.
// Free energy (h summed out):
//   F(v | past) = 1/2 |v - c^(t)|^2 - sum_j softplus(b^(t)_j + W_j v).
//
// Training (paper §4.1.3, following Taylor's gaussiancrbm.m): CD-1
// (Hinton 2002) on minibatches of 100 windows [v(t), v(t-1..t-n)]; the
// reconstruction is the visible mean given sampled binary hidden states, the
// negative phase uses hidden probabilities. The CD direction of every
// parameter is <dF/dtheta>_reconstruction - <dF/dtheta>_data, plus weight
// decay 0.002 on W, A, B, momentum 0.9 (0 for the first 5 epochs, as Taylor's
// code), and a sparsity penalty (target activation p = 0.1, cost 0.3;
// Hinton's practical guide §11: q, a running mean of each hidden unit's
// activation over the minibatches before this one, and cost * (p - q) added
// to the direction of its total input, hence of b, W and B). The learning
// rate decays geometrically per epoch from its start (the paper starts at
// 1e-4; see CrbmOptions::learning_rate for the start chosen here and why).
//
// The classifier (paper: "cRBM with a classifier on top"): multinomial
// logistic regression (softmax) on the hidden probabilities P(h | v(t),
// past), trained by cross-entropy with Adam on every CD minibatch. Chosen
// here: trained jointly (hybrid training, as Larochelle and Bengio's 2008
// discriminative RBMs): the cross-entropy's gradient, backpropagated through
// Eq. 4, is added to CD's direction for W, B and b with weight
// `discriminative_weight`. Why: on smooth normalised sequences the
// autoregressive terms A explain v(t) from its past almost entirely, so CD
// alone leaves the hidden units little to model and the classifier near
// chance (measured on synthetic sequences: crbm.cc, DesignNotes);
// `discriminative_weight = 0` gives the purely generative cRBM. Fit keeps the epoch with the lowest per-sample
// validation error and stops after `patience` (10) epochs without
// improvement (paper §4.1.3).
//
// The first n samples of a sequence have no full past: their missing past
// samples are copies of the sequence's first sample (as if the object had
// rested there before the action), in training and prediction alike, so
// every sample gets a row (the paper leaves the first n unclassified).
//
// Inputs:  sequences of T x D normalised samples with class labels.
// Outputs: T x C class probabilities; row t uses samples 0..t only.
// Thread-safety: Fit and Deserialize are not thread-safe; a fitted model's
// const methods (Predict, Start, Step, Serialize) may run on several threads,
// each Step on its own OnlineState.
#ifndef ANCHORING_LEARNING_CRBM_H_
#define ANCHORING_LEARNING_CRBM_H_

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "anchoring/core/status.h"
#include "anchoring/learning/model.h"

namespace anchoring::learning {

/// Hyper-parameters. The defaults are the paper's (§4.1.3, §4.2.2) except the
/// learning rate and the initial weight scale (documented below); the paper
/// gives none for the classifier. The constructor throws ProgrammerError for
/// values outside the stated ranges.
struct CrbmOptions {
  int order = 10;            // n, past samples (paper evaluates 5, 10, 15, 20; chose 10); >= 1
  int hidden_units = 500;    // H (paper evaluates 50..1000; chose 500); >= 1
  int minibatch = 100;       // windows per CD step; >= 1
  // Start of the decaying learning rate of W, A, B, b, c. Not the paper's
  // 1e-4: within the 5-minute budget here (its MATLAB run took 40 minutes)
  // 1e-4 leaves the model near its start, so the start was chosen on
  // validation data with the schedule's form kept (crbm.cc, DesignNotes).
  float learning_rate = 3e-3f;
  float learning_rate_decay = 0.95f;  // lr(epoch) = learning_rate * decay^(epoch - 1); in (0, 1]
  float momentum = 0.9f;              // in [0, 1)
  int momentum_delay_epochs = 5;      // momentum is 0 for the first epochs (Taylor's code); >= 0
  float weight_decay = 0.002f;        // on W, A, B; >= 0
  float sparsity_target = 0.1f;       // desired mean hidden activation; in (0, 1)
  float sparsity_cost = 0.3f;         // >= 0 (0 disables the penalty)
  int patience = 10;                  // epochs without validation improvement before stopping; >= 1
  // W, A, B start ~ Normal(0, scale^2); >= 0. Taylor's 0.01 keeps every
  // hidden unit in the sigmoid's linear part, where the classes' mean
  // features coincide and the joint gradient starts at a saddle (DesignNotes).
  float initial_weight_scale = 0.1f;
  float classifier_learning_rate = 1e-2f;  // Adam step of the softmax classifier; > 0
  // Weight of the classifier's cross-entropy gradient in the cRBM's update
  // (hybrid training); 0 gives a purely generative cRBM with the classifier
  // trained on its features. >= 0
  float discriminative_weight = 1.0f;
};

/// The cRBM's parameters, in the paper's names (Eqs. 3-5). The n matrices A_k
/// and B_k are stored side by side, so that one product with the stacked past
/// p = [v(t-1); v(t-2); ...; v(t-n)] (n*D rows) gives the dynamic biases.
template <typename Scalar>
struct CrbmParameters {
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  Matrix weights;         // W, H x D: visible v(t) <-> hidden h(t)
  Matrix autoregressive;  // A = [A_1 ... A_n], D x n*D: past -> visible bias
  Matrix past_to_hidden;  // B = [B_1 ... B_n], H x n*D: past -> hidden bias
  Vector hidden_bias;     // b, H
  Vector visible_bias;    // c, D
};

/// The cRBM's equations on batches (one column per window), exposed so that
/// tests check them against the energy (Eq. 3) and finite differences. Each
/// is defined for float (training) and double (tests). `visible` is D x M,
/// `past` is n*D x M (stacked as above), `hidden` H x M.
namespace crbm {
template <typename Scalar>
using Matrix = typename CrbmParameters<Scalar>::Matrix;
template <typename Scalar>
using Vector = typename CrbmParameters<Scalar>::Vector;

/// P(h = 1 | v, past) (Eq. 4): H x M.
template <typename Scalar>
Matrix<Scalar> HiddenProbabilities(const CrbmParameters<Scalar>& p, const Matrix<Scalar>& visible,
                                   const Matrix<Scalar>& past);

/// E[v | h, past] = c + A past + W' h (Taylor's linear-Gaussian Eq. 5): D x M.
template <typename Scalar>
Matrix<Scalar> VisibleMean(const CrbmParameters<Scalar>& p, const Matrix<Scalar>& hidden,
                           const Matrix<Scalar>& past);

/// F(v | past) per column (see the file comment): M.
template <typename Scalar>
Vector<Scalar> FreeEnergy(const CrbmParameters<Scalar>& p, const Matrix<Scalar>& visible,
                          const Matrix<Scalar>& past);

/// The mean over columns of dF/dtheta for every parameter.
template <typename Scalar>
CrbmParameters<Scalar> FreeEnergyGradient(const CrbmParameters<Scalar>& p, const Matrix<Scalar>& visible,
                                          const Matrix<Scalar>& past);

/// One CD-1 step's statistics, without decay, sparsity or momentum: binary
/// hidden states h = [uniforms < P(h | v, past)], reconstruction r =
/// VisibleMean(h, past), and the ascent direction
/// FreeEnergyGradient(r) - FreeEnergyGradient(v) (computed fused, as Fit
/// does). `uniforms` is H x M in [0, 1). Optional outputs: the reconstruction
/// and the positive-phase hidden probabilities.
template <typename Scalar>
CrbmParameters<Scalar> ContrastiveDivergence(const CrbmParameters<Scalar>& p, const Matrix<Scalar>& visible,
                                             const Matrix<Scalar>& past, const Matrix<Scalar>& uniforms,
                                             Matrix<Scalar>* reconstruction = nullptr,
                                             Matrix<Scalar>* positive_hidden = nullptr);

/// Mean cross-entropy of softmax(weights * features + bias) (C x H weights,
/// H x M features) against labels in [0, C); optional gradients of that mean
/// with respect to the weights, the bias and the features.
template <typename Scalar>
Scalar SoftmaxCrossEntropy(const Matrix<Scalar>& weights, const Vector<Scalar>& bias, const Matrix<Scalar>& features,
                           const std::vector<int>& labels, Matrix<Scalar>* weights_gradient = nullptr,
                           Vector<Scalar>* bias_gradient = nullptr, Matrix<Scalar>* features_gradient = nullptr);

/// Gradients of the classifier's mean cross-entropy.
template <typename Scalar>
struct ClassifierGradient {
  Matrix<Scalar> weights;        // d/d classifier weights, C x H
  Vector<Scalar> bias;           // d/d classifier bias, C
  CrbmParameters<Scalar> crbm;   // d/d (W, B, b) through P(h | v, past); A and c get zeros
};

/// The classifier on top: mean cross-entropy of softmax(weights * P(h | v,
/// past) + bias) against labels, and optionally its gradient (backpropagated
/// through Eq. 4).
template <typename Scalar>
Scalar ClassifierCrossEntropy(const CrbmParameters<Scalar>& p, const Matrix<Scalar>& weights,
                              const Vector<Scalar>& bias, const Matrix<Scalar>& visible, const Matrix<Scalar>& past,
                              const std::vector<int>& labels, ClassifierGradient<Scalar>* gradient = nullptr);

/// One minibatch of Fit (hybrid training), computed fused: CD-1 as
/// ContrastiveDivergence (same uniforms), plus `sparsity` (H, an ascent term
/// on each hidden unit's total input, broadcast over the minibatch), minus
/// discriminative_weight times the classifier's gradient with respect to
/// W, B, b (ClassifierCrossEntropy at the positive phase's probabilities).
/// Train writes into `step`, reusing its storage from the previous call.
template <typename Scalar>
struct TrainingStep {
  CrbmParameters<Scalar> crbm;        // ascent direction for the cRBM
  Matrix<Scalar> classifier_weights;  // gradient of the mean cross-entropy (descent)
  Vector<Scalar> classifier_bias;
  Matrix<Scalar> reconstruction;      // D x M
  Matrix<Scalar> positive_hidden;     // P(h | v, past), H x M
  Scalar cross_entropy = 0;           // mean, before the step
  struct Scratch {                    // working storage, no meaning between calls
    Matrix<Scalar> dynamic_hidden_bias, states, negative, statistic, logits, features_gradient;
  } scratch;
};
template <typename Scalar>
void Train(const CrbmParameters<Scalar>& p, const Matrix<Scalar>& classifier_weights,
           const Vector<Scalar>& classifier_bias, const Matrix<Scalar>& visible, const Matrix<Scalar>& past,
           const std::vector<int>& labels, const Matrix<Scalar>& uniforms, Scalar discriminative_weight,
           const Vector<Scalar>& sparsity, TrainingStep<Scalar>& step);
}  // namespace crbm

/// What the last Fit did, per epoch (not saved; empty after Deserialize).
struct CrbmTrainingLog {
  std::vector<double> reconstruction_error;  // CD-1 mean squared error per feature
  std::vector<double> cross_entropy;         // the classifier's mean training cross-entropy
  std::vector<double> validation_error;      // per-sample classification error (the stopping criterion)
  int epochs = 0;                            // run
  int best_epoch = 0;                        // kept (from 1)
  double seconds = 0;
};

/// The cRBM action model (kind "crbm"). Unfitted: classes() and
/// input_width() are 0, and Predict/Start/Step throw ProgrammerError.
class CrbmModel : public ActionModel {
 public:
  explicit CrbmModel(CrbmOptions options = {});

  std::string kind() const override { return "crbm"; }

  /// InvalidArgument (naming the set and sequence) when `train` is empty, a
  /// sequence has no samples, widths differ, a value is not finite, classes
  /// < 1 or a label is outside [0, classes). InternalError if CD diverges
  /// (a learning rate too high). An empty `validation` makes the
  /// training accuracy the stopping criterion. Deterministic for options.seed.
  Status Fit(const std::vector<Sequence>& train, const std::vector<Sequence>& validation, int classes,
             const FitOptions& options) override;

  /// T x C; ProgrammerError when unfitted or x has other than input_width() columns.
  Eigen::MatrixXf Predict(const Eigen::MatrixXf& x) const override;
  std::unique_ptr<OnlineState> Start() const override;
  /// ProgrammerError for a state not from this kind of model or a wrong width.
  Eigen::VectorXf Step(OnlineState& state, const Eigen::VectorXf& sample) const override;

  int classes() const override { return static_cast<int>(classifier_bias_.size()); }
  int input_width() const override { return static_cast<int>(parameters_.visible_bias.size()); }

  /// {"order", "hidden_units", "input_width", "classes", "W", "A", "B", "b",
  /// "c", "classifier_weights", "classifier_bias"}; matrices row-major, flat.
  std::string Serialize() const override;
  /// DataLoss naming the member that is missing, malformed or of the wrong
  /// size; the model is unchanged then.
  Status Deserialize(const std::string& json) override;

  const CrbmOptions& options() const { return options_; }
  const CrbmParameters<float>& parameters() const { return parameters_; }
  const Eigen::MatrixXf& classifier_weights() const { return classifier_weights_; }  // C x H
  const Eigen::VectorXf& classifier_bias() const { return classifier_bias_; }        // C
  const CrbmTrainingLog& training_log() const { return log_; }

 private:
  // One sample's class probabilities from its stacked past; shared by Predict
  // and Step so that they agree bit for bit.
  Eigen::VectorXf Classify(const Eigen::VectorXf& sample, const Eigen::VectorXf& past) const;
  bool fitted() const { return classifier_bias_.size() > 0; }

  CrbmOptions options_;
  CrbmParameters<float> parameters_;
  Eigen::MatrixXf classifier_weights_;  // C x H
  Eigen::VectorXf classifier_bias_;     // C
  CrbmTrainingLog log_;
};

}  // namespace anchoring::learning

#endif  // ANCHORING_LEARNING_CRBM_H_
