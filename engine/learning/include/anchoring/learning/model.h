// The action models of the paper's §3.3, behind one interface: a model is
// fitted on labelled sequences of preprocessed samples (preprocess.h), gives
// per-sample class probabilities, for a whole sequence or one sample at a
// time online, and is saved to and loaded from one JSON file that carries
// its kind, a format version and the preprocessing it expects.
//
// Inputs:  Sequence (T samples x D features, 10 Hz, normalised) with a class.
// Outputs: T x C probabilities (rows sum to 1), C = classes.size().
// Models are deterministic for a given FitOptions::seed. Fit is not
// thread-safe; a fitted model's const methods may run on several threads.
#ifndef ANCHORING_LEARNING_MODEL_H_
#define ANCHORING_LEARNING_MODEL_H_

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <stop_token>
#include <string>
#include <utility>
#include <vector>

#include "anchoring/core/status.h"
#include "anchoring/learning/preprocess.h"

namespace anchoring::learning {

/// One labelled action: its samples, in time order, and its class index.
struct Sequence {
  Eigen::MatrixXf x;  // T x D
  int label = -1;     // index into the class list; every sample has it
};

/// What Fit reports after each epoch (or EM iteration), for a progress bar.
struct EpochReport {
  int epoch = 0;                  // from 1
  int max_epochs = 0;
  double loss = 0;                // the model's training objective (lower is better)
  double validation_accuracy = 0; // per sample, in [0, 1]
  double seconds = 0;             // since Fit started
};

struct FitOptions {
  std::uint64_t seed = 1;
  int max_epochs = 100;                                // an upper bound; early stopping may end sooner
  std::function<void(const EpochReport&)> on_epoch;   // may be empty
  /// Checked at each epoch (or GMM candidate): Fit then returns Cancelled and
  /// leaves the model as it was.
  std::stop_token stop;
};

/// Per-sequence online state (an LSTM's cell, an HMM's forward message, a
/// cRBM's window of past samples).
class OnlineState {
 public:
  virtual ~OnlineState() = default;
};

class ActionModel {
 public:
  virtual ~ActionModel() = default;

  /// "hmm", "crbm" or "lstm".
  virtual std::string kind() const = 0;

  /// Fits on `train`, choosing what the model chooses (early stopping,
  /// components) on `validation`. InvalidArgument when the sequences are
  /// empty, have different widths, or labels outside [0, classes).
  virtual Status Fit(const std::vector<Sequence>& train, const std::vector<Sequence>& validation, int classes,
                     const FitOptions& options) = 0;

  /// T x classes probabilities for a whole sequence, each row computed from
  /// that sample and the ones before it only (causal, as online).
  virtual Eigen::MatrixXf Predict(const Eigen::MatrixXf& x) const = 0;

  /// Online: a fresh state, then one sample at a time; Step returns that
  /// sample's class probabilities, equal to the matching row of Predict.
  virtual std::unique_ptr<OnlineState> Start() const = 0;
  virtual Eigen::VectorXf Step(OnlineState& state, const Eigen::VectorXf& sample) const = 0;

  virtual int classes() const = 0;
  virtual int input_width() const = 0;

  /// The fitted parameters as JSON text (the "model" member of the saved
  /// file), and back. Deserialize returns DataLoss naming the first missing
  /// or malformed member; a model deserialized from Serialize's text predicts
  /// exactly as the original.
  virtual std::string Serialize() const = 0;
  virtual Status Deserialize(const std::string& json) = 0;
};

/// The size of a model (the paper's Figure 7 varies it); 0 keeps the kind's
/// default. hmm: GMM components (else the candidates 10..200 are tried on
/// validation); crbm: hidden units and order; lstm: hidden units.
struct ModelSize {
  int components = 0;  // hmm
  int hidden = 0;      // crbm, lstm
  int order = 0;       // crbm
};

/// An unfitted model of a kind: "hmm", "crbm" or "lstm" (InvalidArgument
/// otherwise, or for a size the kind does not have, or a negative one), with
/// that kind's default hyper-parameters but for `size`.
Result<std::unique_ptr<ActionModel>> MakeModel(const std::string& kind, const ModelSize& size = {});

/// What the training episodes showed taking part in each action: per class
/// name, per pair of object categories (in name order), the share of that
/// class's episodes whose two objects were of those categories (in [0, 1]).
/// Experience, beside commonsense, of which objects afford an action and
/// with which partner (affordance/feedback.h).
using CategoryPair = std::pair<std::string, std::string>;
using Participants = std::map<std::string, std::map<CategoryPair, double>>;
/// The share of `action`'s episodes whose two objects were of categories a and b.
double TookPartWith(const Participants& participants, const std::string& action, const std::string& a,
                    const std::string& b);
/// Per-sample class probabilities weighed by experience of the pair's
/// categories (Bayes with the categories as evidence): class k's weight is
/// TookPartWith(k, a, b) + kExperienceFloor, then they are normalised. A pair
/// that took part in no action in training (or a model without
/// participants) leaves them as they are.
Eigen::VectorXf WithExperience(const Participants& participants, const std::vector<std::string>& classes,
                               const std::string& a, const std::string& b, const Eigen::VectorXf& probabilities);
inline constexpr double kExperienceFloor = 0.1;

/// Saves a fitted model with its class names and preprocessing (one JSON
/// file: {"format": "anchord-action-model", "version": 1, "kind", "classes",
/// "preprocessing", "model"}, and "participants" when there are any; a file
/// without them loads with none). Loading gives identical predictions.
Status SaveModel(const ActionModel& model, const std::vector<std::string>& classes, const Preprocessing& preprocessing,
                 const std::filesystem::path& path, const Participants& participants = {});

struct LoadedModel {
  std::unique_ptr<ActionModel> model;
  std::vector<std::string> classes;
  Preprocessing preprocessing;
  Participants participants;  // empty when the training episodes named no categories
};
/// NotFound for a missing file, DataLoss for a malformed one or a wrong
/// format or version (the message names what is wrong).
Result<LoadedModel> LoadModel(const std::filesystem::path& path);

}  // namespace anchoring::learning

#endif  // ANCHORING_LEARNING_MODEL_H_
