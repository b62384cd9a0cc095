// A GaussianMixture is a mixture of Gaussians with diagonal covariances,
// fitted by expectation-maximisation; it is the HMM's discretiser (paper
// §3.3.1: "we use a Gaussian Mixture Model (GMM) to transform the input
// vector of raw sensor data from each time sample to a discrete value for the
// observation"). The discrete observation of a sample is its most probable
// component, as MATLAB's cluster(gmdistribution, X) gives it (§4.1.3).
//
// Fitting (Bishop 2006, PRML §9.2.2, Eqs. 9.23-9.28, restricted to diagonal
// covariances; Dempster, Laird and Rubin 1977):
//  - initialisation: k-means++ seeding (Arthur and Vassilvitskii 2007) from a
//    seeded RNG, then each row is given to its nearest seed and every
//    component starts at the mean, variance and share of its rows (MATLAB's
//    fitgmdist 'Start','plus' seeds the same way);
//  - E-step: responsibilities by log-sum-exp, so that no density underflows;
//  - M-step: Eqs. 9.24-9.26 with each variance floored at variance_floor x
//    the data's variance of that feature (scale-free; MATLAB's
//    RegularizationValue and scikit-learn's reg_covar add an absolute amount
//    instead). Clamping a variance at the floor is the constrained maximiser
//    of the M-step, so EM stays monotone. A component that has lost all its
//    rows keeps its mean and variance (generalised EM, still monotone);
//  - stop when the mean log-likelihood per row improves by less than
//    `tolerance` (default 1e-3, scikit-learn's), or after max_iterations
//    updates.
// All arithmetic is in double; inputs are float as everywhere in learning/.
//
// Thread-safety: Fit and Deserialize mutate; the const methods of a fitted
// mixture may run concurrently on several threads.
#ifndef ANCHORING_LEARNING_GMM_H_
#define ANCHORING_LEARNING_GMM_H_

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "anchoring/core/status.h"

namespace anchoring::learning {

class GaussianMixture {
 public:
  /// Relative variance floor: a component's variance of feature d is at least
  /// kDefaultVarianceFloor x the variance of feature d over the fitted rows.
  static constexpr double kDefaultVarianceFloor = 1e-3;

  /// Called after each EM update with its number (from 1) and the mean
  /// log-likelihood per row of the updated parameters.
  using IterationCallback = std::function<void(int iteration, double mean_log_likelihood)>;

  /// An unfitted mixture (components() == 0).
  GaussianMixture() = default;

  /// Fits `components` Gaussians to the rows (N samples x D features) by EM.
  /// Deterministic for a given seed. Non-convergence within max_iterations is
  /// not an error (see converged()). Returns InvalidArgument when rows is
  /// empty or holds a non-finite value (naming row and column), when
  /// components < 1 or > N, max_iterations < 0, tolerance < 0 or NaN, or
  /// variance_floor <= 0; the mixture is left unchanged then.
  Status Fit(const Eigen::MatrixXf& rows, int components, std::uint64_t seed, int max_iterations = 100,
             double tolerance = 1e-3, double variance_floor = kDefaultVarianceFloor,
             const IterationCallback& on_iteration = {});

  int components() const { return static_cast<int>(weights_.size()); }
  int dimension() const { return static_cast<int>(means_.cols()); }
  const Eigen::VectorXd& weights() const { return weights_; }      // K, sums to 1
  const Eigen::MatrixXd& means() const { return means_; }          // K x D
  const Eigen::MatrixXd& variances() const { return variances_; }  // K x D, diagonal covariances

  /// The mean log-likelihood per row after each EM update of the last Fit:
  /// entry 0 is that of the initialisation, entry i that after update i
  /// (iterations() + 1 entries). Empty for a deserialised mixture.
  const std::vector<double>& log_likelihood_history() const { return history_; }
  int iterations() const { return iterations_; }
  /// Whether the last Fit stopped on `tolerance` rather than max_iterations.
  bool converged() const { return converged_; }

  /// sum over rows of log p(row). ProgrammerError when unfitted or the width
  /// is not dimension().
  double LogLikelihood(const Eigen::MatrixXf& rows) const;

  /// The most probable component of one sample: argmax_k w_k N(row | mu_k,
  /// Sigma_k), the first on ties. ProgrammerError when unfitted, the size is
  /// not dimension() or a value is not finite.
  int Component(const Eigen::VectorXf& row) const;
  /// Component() of every row (the same computation, row by row).
  Eigen::VectorXi Components(const Eigen::MatrixXf& rows) const;

  /// The parameters as JSON text: {"weights": [K], "means": [K][D],
  /// "variances": [K][D]}, doubles written so that they read back exactly.
  /// ProgrammerError when unfitted.
  std::string Serialize() const;
  /// Reads Serialize's text; DataLoss naming the first missing or malformed
  /// member (the mixture is left unchanged then). A deserialised mixture
  /// gives exactly the components and likelihoods of the original.
  Status Deserialize(const std::string& json);

 private:
  // Derives the per-component constants below from weights_, means_ and
  // variances_; Fit and Deserialize both end here so that both predict alike.
  void Prepare();
  // log(w_k) + log N(x | mu_k, Sigma_k) for every k, into `out` (size K).
  void LogJoint(const Eigen::VectorXd& x, Eigen::VectorXd& out) const;

  Eigen::VectorXd weights_;
  Eigen::MatrixXd means_, variances_;
  Eigen::MatrixXd precisions_;  // K x D, 1 / variances_
  Eigen::VectorXd log_norm_;    // K, log w_k - sum_d log(sigma_kd) - D/2 log(2 pi)
  std::vector<double> history_;
  int iterations_ = 0;
  bool converged_ = false;
};

}  // namespace anchoring::learning

#endif  // ANCHORING_LEARNING_GMM_H_
