// The HMM action model with GMM-discretised observations (paper §3.3.1,
// §4.1.3, §4.2.2), and the discrete-HMM algorithms it is made of.
//
// The model, as the paper describes it:
//  - the hidden states are the action classes (S = classes, §3.3.1, §4.1.3);
//  - each sample is turned into a discrete observation, the index of its most
//    probable component in a Gaussian mixture fitted on the training samples
//    (gmm.h); the number of components O is chosen among
//    HmmOptions::candidate_components by per-sample accuracy on the
//    validation set (§4.2.2 tried {10, 30, 50, 70, 150, 200} and kept 150);
//  - the transition matrix T (S x S) and emission matrix E (S x O) are
//    "learned using the standard MATLAB HMM implementation" (§4.1.3). With a
//    label at every sample that is MATLAB's hmmestimate: counts of labelled
//    transitions and emissions plus a pseudocount (add-one smoothing by
//    default, hmmestimate's 'Pseudotransitions'/'Pseudoemissions'), rows
//    normalised. hmmtrain (Baum-Welch) can follow (baum_welch_iterations);
//    it is off by default because it is unsupervised: it maximises
//    P(observations) and lets the states drift away from the classes they
//    must name.
//  - Unlike MATLAB, which starts every sequence in state 1 before the first
//    emission, the model has an explicit initial distribution pi, estimated
//    the same way from the first label of each sequence.
//  - The per-sample prediction is the filtered posterior P(state_t | o_1..t)
//    of the scaled forward algorithm (Rabiner 1989, "A tutorial on hidden
//    Markov models...", §III-A and §V-A; Rabiner and Juang 1986): causal,
//    so Predict's row t and the t-th Step are the same computation.
//    (MATLAB's hmmdecode gives the smoothed posterior, which looks ahead.)
//
// Thread-safety: Fit and Deserialize mutate; a fitted model's const methods
// (Predict, Start, Step, Serialize) may run on several threads, each Step on
// its own OnlineState.
#ifndef ANCHORING_LEARNING_HMM_H_
#define ANCHORING_LEARNING_HMM_H_

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "anchoring/learning/gmm.h"
#include "anchoring/learning/model.h"

namespace anchoring::learning {

/// A discrete HMM: S states, O observation symbols.
struct DiscreteHmm {
  Eigen::VectorXd initial;     // S, pi_i = P(state_1 = i)
  Eigen::MatrixXd transition;  // S x S, T_ij = P(state_t+1 = j | state_t = i); rows sum to 1
  Eigen::MatrixXd emission;    // S x O, E_ik = P(o_t = k | state_t = i); rows sum to 1

  int states() const { return static_cast<int>(initial.size()); }
  int symbols() const { return static_cast<int>(emission.cols()); }
};

/// The scaled forward-backward pass over one observation sequence (Rabiner
/// 1989 §III-A, scaling §V-A): alpha-hat_t = alpha_t / P(o_1..t), the
/// filtered posterior, and gamma_t = P(state_t | o_1..T). log_likelihood =
/// log P(o_1..T) = sum_t log c_t; -infinity when the sequence is impossible
/// (then filtered and posterior are unspecified).
struct ForwardBackwardResult {
  Eigen::MatrixXd filtered;   // T x S, row t = P(state_t | o_1..t)
  Eigen::MatrixXd posterior;  // T x S, row t = P(state_t | o_1..T)
  double log_likelihood = 0;
};
/// ProgrammerError when an observation is outside [0, symbols()) or the
/// shapes of `hmm` disagree.
ForwardBackwardResult ForwardBackward(const DiscreteHmm& hmm, const std::vector<int>& observations);

/// One step of the scaled forward recursion, the online filter: `belief` is
/// P(state_t-1 | o_1..t-1) (ignored when `first`), and becomes P(state_t |
/// o_1..t). When o_t is impossible in every state the observation is ignored
/// (belief = the predicted distribution) and false is returned, so that a
/// stream never ends in a division by zero.
bool ForwardStep(const DiscreteHmm& hmm, bool first, int observation, Eigen::VectorXd& belief);

/// MATLAB's hmmestimate: maximum-likelihood T, E and pi from sequences whose
/// state is known at every step, with `pseudocount` added to every count
/// (1 = add-one smoothing). A row with no counts at all (pseudocount 0) is
/// uniform. ProgrammerError when a sequence's observations and states differ
/// in length or hold values outside [0, symbols) / [0, states).
DiscreteHmm EstimateHmm(const std::vector<std::vector<int>>& observations,
                        const std::vector<std::vector<int>>& state_sequences, int states, int symbols,
                        double pseudocount);

/// Baum-Welch re-estimation of `hmm` (MATLAB's hmmtrain; Rabiner 1989 §III-C,
/// with the scaled alpha and beta of §V-A). Returns the total log-likelihood
/// of the sequences before the first update and after each update; it never
/// decreases when pseudocount is 0 (EM). Stops after max_iterations updates
/// or when an update gains less than tolerance x the number of observations.
/// pseudocount > 0 is added to the expected counts (MAP smoothing, as
/// hmmtrain's pseudocounts; the likelihood may then dip slightly). Impossible
/// sequences are left out of the counts. ProgrammerError as ForwardBackward.
std::vector<double> BaumWelch(DiscreteHmm& hmm, const std::vector<std::vector<int>>& observations,
                              int max_iterations, double tolerance, double pseudocount,
                              const std::function<void(int iteration, double log_likelihood)>& on_iteration = {});

struct HmmOptions {
  /// The GMM sizes tried (§4.2.2); the best per-sample validation accuracy
  /// wins, the earliest candidate on ties. Candidates larger than the number
  /// of training samples are skipped.
  std::vector<int> candidate_components = {10, 30, 50, 70, 150, 200};
  /// EM updates of each GMM at most (also capped by FitOptions::max_epochs),
  /// and its stopping tolerance on the mean log-likelihood per sample.
  int gmm_iterations = 100;
  double gmm_tolerance = 1e-3;
  double variance_floor = GaussianMixture::kDefaultVarianceFloor;
  /// Fit the GMM on at most this many training samples, drawn without
  /// replacement with FitOptions::seed (0 = all). The HMM counts always use
  /// every sample.
  int max_gmm_samples = 0;
  /// hmmestimate's pseudocount for transitions, emissions and pi.
  double pseudocount = 1.0;
  /// Baum-Welch updates after hmmestimate (0 = none, the default; see above),
  /// its tolerance per observation and its pseudocount.
  int baum_welch_iterations = 0;
  double baum_welch_tolerance = 1e-6;
  double baum_welch_pseudocount = 1.0;
};

/// What Fit measured for one candidate component count.
struct HmmCandidate {
  int components = 0;
  double validation_accuracy = 0;     // per sample, filtered posterior's argmax
  double train_log_likelihood = 0;    // log P(o) per training sample under the HMM
};

class HmmModel : public ActionModel {
 public:
  explicit HmmModel(HmmOptions options = {});

  std::string kind() const override { return "hmm"; }

  /// InvalidArgument (naming the field) when train is empty, a sequence has
  /// no samples or a non-finite value, widths differ, a label is outside
  /// [0, classes), classes < 1, max_epochs < 1, a candidate is < 1, no
  /// candidate fits the training samples, or validation is empty while
  /// there is more than one candidate to choose from. on_epoch is called
  /// after each GMM EM update (loss = minus its mean log-likelihood per
  /// sample) and once per candidate after it is scored (loss = minus the
  /// HMM's training log-likelihood per sample, validation_accuracy = the
  /// candidate's); each candidate takes a block of gmm_iterations +
  /// baum_welch_iterations + 1 epochs of the reported max_epochs (both
  /// iteration counts capped by FitOptions::max_epochs), so epochs jump when
  /// EM stops early. Between those, validation_accuracy is the best so far.
  /// Deterministic for FitOptions::seed (the GMM's k-means++ and subset).
  Status Fit(const std::vector<Sequence>& train, const std::vector<Sequence>& validation, int classes,
             const FitOptions& options) override;

  /// T x classes filtered posteriors. ProgrammerError when unfitted or the
  /// width is not input_width() or a value is not finite.
  Eigen::MatrixXf Predict(const Eigen::MatrixXf& x) const override;
  std::unique_ptr<OnlineState> Start() const override;
  /// ProgrammerError as Predict, or when `state` is not from this kind's Start.
  Eigen::VectorXf Step(OnlineState& state, const Eigen::VectorXf& sample) const override;

  int classes() const override { return hmm_.states(); }
  int input_width() const override { return gmm_.dimension(); }
  /// The chosen number of GMM components (0 when unfitted).
  int components() const { return gmm_.components(); }
  const GaussianMixture& gmm() const { return gmm_; }
  const DiscreteHmm& hmm() const { return hmm_; }
  /// Every candidate Fit scored, in the order tried (saved with the model).
  const std::vector<HmmCandidate>& candidates() const { return candidates_; }

  /// {"classes", "input_width", "components", "gmm": {...}, "initial",
  /// "transition", "emission", "candidates"}. ProgrammerError when unfitted.
  std::string Serialize() const override;
  Status Deserialize(const std::string& json) override;

 private:
  HmmOptions options_;
  GaussianMixture gmm_;
  DiscreteHmm hmm_;
  std::vector<HmmCandidate> candidates_;
};

}  // namespace anchoring::learning

#endif  // ANCHORING_LEARNING_HMM_H_
