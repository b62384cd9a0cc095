#include "anchoring/learning/hmm.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <utility>

#include "json_rows.h"

namespace anchoring::learning {

namespace {

// Probabilities read back must sum to 1 within this (they were normalised in
// double and written exactly).
constexpr double kSumTolerance = 1e-6;

void CheckShapes(const DiscreteHmm& hmm) {
  const Eigen::Index s = hmm.initial.size();
  ANCHORING_THROW_UNLESS(s > 0 && hmm.transition.rows() == s && hmm.transition.cols() == s &&
                             hmm.emission.rows() == s && hmm.emission.cols() > 0,
                         s, hmm.transition.rows(), hmm.transition.cols(), hmm.emission.rows(), hmm.emission.cols());
}

void CheckObservations(const DiscreteHmm& hmm, const std::vector<int>& observations) {
  for (int o : observations) ANCHORING_THROW_UNLESS(o >= 0 && o < hmm.symbols(), o, hmm.symbols());
}

// One scaled forward step (Rabiner 1989 §III-A, Eqs. 19-20, with §V-A's
// scaling): belief <- (T' belief) .* E(:, o), normalised. Returns the
// normaliser c_t = P(o_t | o_1..t-1), 0 when o_t is impossible (then belief
// is the prediction T' belief, normalised).
double ForwardUpdate(const DiscreteHmm& hmm, bool first, int observation, Eigen::VectorXd& belief) {
  Eigen::VectorXd predicted = first ? hmm.initial : Eigen::VectorXd(hmm.transition.transpose() * belief);
  belief = predicted.cwiseProduct(hmm.emission.col(observation));
  const double c = belief.sum();
  if (c > 0) {
    belief /= c;
    return c;
  }
  const double p = predicted.sum();
  belief = p > 0 ? Eigen::VectorXd(predicted / p) : Eigen::VectorXd::Constant(predicted.size(), 1.0 / predicted.size());
  return 0;
}

// Forward and backward passes with their scale factors: alpha-hat (T x S),
// beta-hat (T x S) and c (T). Returns false when the sequence is impossible.
bool ScaledPasses(const DiscreteHmm& hmm, const std::vector<int>& obs, Eigen::MatrixXd& alpha, Eigen::MatrixXd& beta,
                  Eigen::VectorXd& scale) {
  const Eigen::Index t_count = static_cast<Eigen::Index>(obs.size());
  const Eigen::Index s = hmm.states();
  alpha.resize(t_count, s);
  beta.resize(t_count, s);
  scale.resize(t_count);
  Eigen::VectorXd belief;
  for (Eigen::Index t = 0; t < t_count; ++t) {
    scale(t) = ForwardUpdate(hmm, t == 0, obs[static_cast<std::size_t>(t)], belief);
    if (scale(t) == 0) return false;
    alpha.row(t) = belief.transpose();
  }
  if (t_count == 0) return true;
  // beta-hat_T = 1; beta-hat_t = T (E(:, o_t+1) .* beta-hat_t+1) / c_t+1
  // (Rabiner Eqs. 24-25 scaled by the same c as alpha, §V-A).
  beta.row(t_count - 1).setOnes();
  for (Eigen::Index t = t_count - 2; t >= 0; --t) {
    const Eigen::VectorXd next =
        hmm.emission.col(obs[static_cast<std::size_t>(t + 1)]).cwiseProduct(beta.row(t + 1).transpose()) /
        scale(t + 1);
    beta.row(t) = (hmm.transition * next).transpose();
  }
  return true;
}

// Rows normalised to sum 1; a row that sums to 0 becomes uniform.
void NormaliseRows(Eigen::MatrixXd& m) {
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    const double sum = m.row(r).sum();
    if (sum > 0) {
      m.row(r) /= sum;
    } else {
      m.row(r).setConstant(1.0 / m.cols());
    }
  }
}

}  // namespace

ForwardBackwardResult ForwardBackward(const DiscreteHmm& hmm, const std::vector<int>& observations) {
  CheckShapes(hmm);
  CheckObservations(hmm, observations);
  ForwardBackwardResult out;
  Eigen::MatrixXd beta;
  Eigen::VectorXd scale;
  if (!ScaledPasses(hmm, observations, out.filtered, beta, scale)) {
    out.log_likelihood = -std::numeric_limits<double>::infinity();
    return out;
  }
  // gamma_t = alpha-hat_t .* beta-hat_t (Rabiner Eq. 27; the scale factors
  // cancel, so each row already sums to 1).
  out.posterior = out.filtered.cwiseProduct(beta);
  out.log_likelihood = scale.array().log().sum();  // log P(O) = sum_t log c_t (§V-A)
  return out;
}

bool ForwardStep(const DiscreteHmm& hmm, bool first, int observation, Eigen::VectorXd& belief) {
  ANCHORING_THROW_UNLESS(observation >= 0 && observation < hmm.symbols(), observation, hmm.symbols());
  ANCHORING_THROW_UNLESS(first || belief.size() == hmm.states(), belief.size(), hmm.states());
  return ForwardUpdate(hmm, first, observation, belief) > 0;
}

DiscreteHmm EstimateHmm(const std::vector<std::vector<int>>& observations,
                        const std::vector<std::vector<int>>& state_sequences, int states, int symbols,
                        double pseudocount) {
  ANCHORING_THROW_UNLESS(states > 0 && symbols > 0 && pseudocount >= 0, states, symbols, pseudocount);
  ANCHORING_THROW_UNLESS(observations.size() == state_sequences.size(), observations.size(), state_sequences.size());
  DiscreteHmm hmm;
  hmm.initial = Eigen::VectorXd::Constant(states, pseudocount);
  hmm.transition = Eigen::MatrixXd::Constant(states, states, pseudocount);
  hmm.emission = Eigen::MatrixXd::Constant(states, symbols, pseudocount);
  for (std::size_t n = 0; n < observations.size(); ++n) {
    const std::vector<int>& obs = observations[n];
    const std::vector<int>& st = state_sequences[n];
    ANCHORING_THROW_UNLESS(obs.size() == st.size(), n, obs.size(), st.size());
    for (std::size_t t = 0; t < obs.size(); ++t) {
      ANCHORING_THROW_UNLESS(obs[t] >= 0 && obs[t] < symbols && st[t] >= 0 && st[t] < states, n, t, obs[t], st[t]);
      if (t == 0) hmm.initial(st[t]) += 1;
      if (t > 0) hmm.transition(st[t - 1], st[t]) += 1;
      hmm.emission(st[t], obs[t]) += 1;
    }
  }
  const double start = hmm.initial.sum();
  hmm.initial = start > 0 ? Eigen::VectorXd(hmm.initial / start) : Eigen::VectorXd::Constant(states, 1.0 / states);
  NormaliseRows(hmm.transition);
  NormaliseRows(hmm.emission);
  return hmm;
}

std::vector<double> BaumWelch(DiscreteHmm& hmm, const std::vector<std::vector<int>>& observations,
                              int max_iterations, double tolerance, double pseudocount,
                              const std::function<void(int, double)>& on_iteration) {
  CheckShapes(hmm);
  ANCHORING_THROW_UNLESS(max_iterations >= 0 && tolerance >= 0 && pseudocount >= 0, max_iterations, tolerance,
                         pseudocount);
  double samples = 0;
  for (const std::vector<int>& obs : observations) {
    CheckObservations(hmm, obs);
    samples += static_cast<double>(obs.size());
  }
  const Eigen::Index s = hmm.states();
  std::vector<double> history;
  Eigen::MatrixXd alpha, beta;
  Eigen::VectorXd scale;
  for (int iteration = 0;; ++iteration) {
    // E-step: expected counts (Rabiner §III-C, Eqs. 37-38 for xi and gamma,
    // in scaled form): start, transition and emission counts.
    Eigen::VectorXd start = Eigen::VectorXd::Zero(s);
    Eigen::MatrixXd moves = Eigen::MatrixXd::Zero(s, s);
    Eigen::MatrixXd emits = Eigen::MatrixXd::Zero(s, hmm.symbols());
    double total = 0;
    for (const std::vector<int>& obs : observations) {
      if (obs.empty() || !ScaledPasses(hmm, obs, alpha, beta, scale)) continue;
      total += scale.array().log().sum();
      const Eigen::MatrixXd gamma = alpha.cwiseProduct(beta);
      start += gamma.row(0).transpose();
      for (std::size_t t = 0; t < obs.size(); ++t) {
        emits.col(obs[t]) += gamma.row(static_cast<Eigen::Index>(t)).transpose();
        if (t + 1 < obs.size()) {
          // xi_t(i, j) = alpha-hat_t(i) T_ij E_j(o_t+1) beta-hat_t+1(j) / c_t+1
          const Eigen::Index u = static_cast<Eigen::Index>(t);
          const Eigen::RowVectorXd next =
              hmm.emission.col(obs[t + 1]).transpose().cwiseProduct(beta.row(u + 1)) / scale(u + 1);
          moves += hmm.transition.cwiseProduct(alpha.row(u).transpose() * next);
        }
      }
    }
    history.push_back(total);
    if (iteration > 0) {
      if (on_iteration) on_iteration(iteration, total);
      if (history[history.size() - 1] - history[history.size() - 2] < tolerance * samples) break;
    }
    if (iteration == max_iterations) break;
    // M-step (Rabiner Eqs. 40a-c); a row without expected counts keeps its
    // old value.
    const double start_sum = start.sum() + s * pseudocount;
    if (start_sum > 0) hmm.initial = (start.array() + pseudocount).matrix() / start_sum;
    for (Eigen::Index i = 0; i < s; ++i) {
      const double move_sum = moves.row(i).sum() + s * pseudocount;
      if (move_sum > 0) hmm.transition.row(i) = (moves.row(i).array() + pseudocount).matrix() / move_sum;
      const double emit_sum = emits.row(i).sum() + hmm.symbols() * pseudocount;
      if (emit_sum > 0) hmm.emission.row(i) = (emits.row(i).array() + pseudocount).matrix() / emit_sum;
    }
  }
  return history;
}

// ---------------------------------------------------------------------------
// HmmModel

namespace {

class HmmOnlineState : public OnlineState {
 public:
  Eigen::VectorXd belief;
  bool first = true;
};

Status ValidateSequences(const std::vector<Sequence>& sequences, const std::string& name, int classes,
                         Eigen::Index& width) {
  for (std::size_t n = 0; n < sequences.size(); ++n) {
    const Sequence& seq = sequences[n];
    const std::string where = "hmm: " + name + "[" + std::to_string(n) + "]";
    if (seq.x.rows() == 0 || seq.x.cols() == 0)
      return InvalidArgumentError(where + ".x is empty (" + std::to_string(seq.x.rows()) + " x " +
                                  std::to_string(seq.x.cols()) + ")");
    if (width < 0) width = seq.x.cols();
    if (seq.x.cols() != width)
      return InvalidArgumentError(where + ".x has " + std::to_string(seq.x.cols()) + " features, expected " +
                                  std::to_string(width) + " (as train[0])");
    if (seq.label < 0 || seq.label >= classes)
      return InvalidArgumentError(where + ".label is " + std::to_string(seq.label) + ", expected 0 to " +
                                  std::to_string(classes - 1));
    if (!seq.x.allFinite()) return InvalidArgumentError(where + ".x holds a value that is not finite");
  }
  return OkStatus();
}

std::vector<int> Observations(const GaussianMixture& gmm, const Eigen::MatrixXf& x) {
  const Eigen::VectorXi c = gmm.Components(x);
  return std::vector<int>(c.data(), c.data() + c.size());
}

Status Malformed(const std::string& member, const std::string& what) {
  return DataLossError("hmm: member '" + member + "' " + what).WithDetail("member", member);
}

Result<int> ReadPositiveInt(const nlohmann::json& j, const std::string& member) {
  if (!j.contains(member)) return Malformed(member, "is missing");
  const nlohmann::json& v = j.at(member);
  if (!v.is_number_integer() || v.get<long long>() < 1 || v.get<long long>() > std::numeric_limits<int>::max())
    return Malformed(member, "is not a positive integer");
  return v.get<int>();
}

// A rows x cols matrix of probabilities whose rows sum to 1; a vector when
// `vector` (then rows == 1 and the JSON is a flat array).
Status ReadStochastic(const nlohmann::json& j, const std::string& member, Eigen::Index rows, Eigen::Index cols,
                      bool vector, Eigen::MatrixXd& out) {
  if (!j.contains(member)) return Malformed(member, "is missing");
  const nlohmann::json& m = j.at(member);
  out.resize(rows, cols);
  if (!m.is_array() || static_cast<Eigen::Index>(m.size()) != (vector ? cols : rows))
    return Malformed(member, vector ? "is not an array of " + std::to_string(cols) + " numbers"
                                    : "is not an array of " + std::to_string(rows) + " rows");
  for (Eigen::Index r = 0; r < rows; ++r) {
    const nlohmann::json& row = vector ? m : m[static_cast<std::size_t>(r)];
    if (!row.is_array() || static_cast<Eigen::Index>(row.size()) != cols)
      return Malformed(member, "row " + std::to_string(r) + " is not an array of " + std::to_string(cols) + " numbers");
    for (Eigen::Index c = 0; c < cols; ++c) {
      const nlohmann::json& v = row[static_cast<std::size_t>(c)];
      if (!v.is_number() || !(v.get<double>() >= 0 && v.get<double>() <= 1))
        return Malformed(member, "row " + std::to_string(r) + " value " + std::to_string(c) +
                                     " is not a probability");
      out(r, c) = v.get<double>();
    }
    if (std::abs(out.row(r).sum() - 1) > kSumTolerance)
      return Malformed(member, "row " + std::to_string(r) + " does not sum to 1");
  }
  return OkStatus();
}


}  // namespace

HmmModel::HmmModel(HmmOptions options) : options_(std::move(options)) {}

Status HmmModel::Fit(const std::vector<Sequence>& train, const std::vector<Sequence>& validation, int classes,
                     const FitOptions& fit) {
  const auto started = std::chrono::steady_clock::now();
  if (classes < 1) return InvalidArgumentError("hmm: classes is " + std::to_string(classes) + ", expected >= 1");
  if (train.empty()) return InvalidArgumentError("hmm: train is empty");
  if (fit.max_epochs < 1)
    return InvalidArgumentError("hmm: max_epochs is " + std::to_string(fit.max_epochs) + ", expected >= 1");
  if (options_.gmm_iterations < 0 || options_.baum_welch_iterations < 0)
    return InvalidArgumentError("hmm: gmm_iterations and baum_welch_iterations must be >= 0 (" +
                                std::to_string(options_.gmm_iterations) + ", " +
                                std::to_string(options_.baum_welch_iterations) + ")");
  if (!(options_.pseudocount >= 0) || !(options_.baum_welch_pseudocount >= 0))
    return InvalidArgumentError("hmm: pseudocount and baum_welch_pseudocount must be >= 0");
  Eigen::Index width = -1;
  ANCHORING_RETURN_IF_ERROR(ValidateSequences(train, "train", classes, width));
  ANCHORING_RETURN_IF_ERROR(ValidateSequences(validation, "validation", classes, width));

  // Every training sample, for the GMM (§3.3.1: one discrete observation per
  // sample), or a seeded subset of max_gmm_samples of them.
  Eigen::Index total = 0;
  for (const Sequence& seq : train) total += seq.x.rows();
  Eigen::MatrixXf rows(total, width);
  {
    Eigen::Index at = 0;
    for (const Sequence& seq : train) {
      rows.middleRows(at, seq.x.rows()) = seq.x;
      at += seq.x.rows();
    }
  }
  if (options_.max_gmm_samples > 0 && total > options_.max_gmm_samples) {
    // Partial Fisher-Yates shuffle of the row indices.
    std::mt19937_64 rng(fit.seed);
    std::vector<Eigen::Index> index(static_cast<std::size_t>(total));
    for (Eigen::Index i = 0; i < total; ++i) index[static_cast<std::size_t>(i)] = i;
    Eigen::MatrixXf subset(options_.max_gmm_samples, width);
    for (Eigen::Index i = 0; i < options_.max_gmm_samples; ++i) {
      const Eigen::Index j = i + static_cast<Eigen::Index>(rng() % static_cast<std::uint64_t>(total - i));
      std::swap(index[static_cast<std::size_t>(i)], index[static_cast<std::size_t>(j)]);
      subset.row(i) = rows.row(index[static_cast<std::size_t>(i)]);
    }
    rows = std::move(subset);
  }

  std::vector<int> candidates;
  for (std::size_t i = 0; i < options_.candidate_components.size(); ++i) {
    const int k = options_.candidate_components[i];
    if (k < 1)
      return InvalidArgumentError("hmm: candidate_components[" + std::to_string(i) + "] is " + std::to_string(k) +
                                  ", expected >= 1");
    if (k <= rows.rows()) candidates.push_back(k);
  }
  if (candidates.empty())
    return InvalidArgumentError("hmm: no candidate_components fits " + std::to_string(rows.rows()) +
                                " training samples");
  if (validation.empty() && candidates.size() > 1)
    return InvalidArgumentError("hmm: validation is empty, but it must choose among " +
                                std::to_string(candidates.size()) + " candidate_components");

  const int gmm_cap = std::min(options_.gmm_iterations, fit.max_epochs);
  const int bw_cap = std::min(options_.baum_welch_iterations, fit.max_epochs);
  const int block = gmm_cap + bw_cap + 1;
  const int max_epochs = static_cast<int>(candidates.size()) * block;
  double best_accuracy = -1;
  auto report = [&](int epoch, double loss, double accuracy) {
    if (!fit.on_epoch) return;
    EpochReport r;
    r.epoch = epoch;
    r.max_epochs = max_epochs;
    r.loss = loss;
    r.validation_accuracy = accuracy;
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    fit.on_epoch(r);
  };

  double train_samples = 0;
  std::vector<std::vector<int>> states;
  for (const Sequence& seq : train) {
    states.emplace_back(static_cast<std::size_t>(seq.x.rows()), seq.label);  // the label at every sample
    train_samples += static_cast<double>(seq.x.rows());
  }

  GaussianMixture best_gmm;
  DiscreteHmm best_hmm;
  std::vector<HmmCandidate> scored;
  for (std::size_t ci = 0; ci < candidates.size(); ++ci) {
    if (fit.stop.stop_requested()) return CancelledError("hmm: fitting stopped");
    const int k = candidates[ci];
    const int base = static_cast<int>(ci) * block;
    const double shown = std::max(best_accuracy, 0.0);
    GaussianMixture gmm;
    ANCHORING_RETURN_IF_ERROR(gmm.Fit(rows, k, fit.seed, gmm_cap, options_.gmm_tolerance, options_.variance_floor,
                                      [&](int it, double ll) { report(base + it, -ll, shown); }));
    std::vector<std::vector<int>> observations;
    observations.reserve(train.size());
    for (const Sequence& seq : train) observations.push_back(Observations(gmm, seq.x));
    DiscreteHmm hmm = EstimateHmm(observations, states, classes, k, options_.pseudocount);
    if (bw_cap > 0)
      BaumWelch(hmm, observations, bw_cap, options_.baum_welch_tolerance, options_.baum_welch_pseudocount,
                [&](int it, double ll) { report(base + gmm_cap + it, -ll / train_samples, shown); });

    HmmCandidate candidate;
    candidate.components = k;
    double log_likelihood = 0;
    for (const std::vector<int>& obs : observations) {
      Eigen::VectorXd belief;
      for (std::size_t t = 0; t < obs.size(); ++t) {
        const double c = ForwardUpdate(hmm, t == 0, obs[t], belief);
        log_likelihood += c > 0 ? std::log(c) : -std::numeric_limits<double>::infinity();
      }
    }
    candidate.train_log_likelihood = log_likelihood / train_samples;
    // Per-sample validation accuracy of the filtered posterior, exactly as
    // Predict computes it (§4.2.2 chooses the component count on it).
    double correct = 0, samples = 0;
    for (const Sequence& seq : validation) {
      const std::vector<int> obs = Observations(gmm, seq.x);
      Eigen::VectorXd belief;
      for (std::size_t t = 0; t < obs.size(); ++t) {
        ForwardUpdate(hmm, t == 0, obs[t], belief);
        Eigen::Index predicted = 0;
        belief.maxCoeff(&predicted);
        correct += predicted == seq.label ? 1 : 0;
        samples += 1;
      }
    }
    candidate.validation_accuracy = samples > 0 ? correct / samples : 0;
    scored.push_back(candidate);
    if (candidate.validation_accuracy > best_accuracy) {
      best_accuracy = candidate.validation_accuracy;
      best_gmm = std::move(gmm);
      best_hmm = std::move(hmm);
    }
    report(base + block, -candidate.train_log_likelihood, candidate.validation_accuracy);
  }
  gmm_ = std::move(best_gmm);
  hmm_ = std::move(best_hmm);
  candidates_ = std::move(scored);
  return OkStatus();
}

Eigen::MatrixXf HmmModel::Predict(const Eigen::MatrixXf& x) const {
  ANCHORING_THROW_UNLESS(classes() > 0 && x.cols() == input_width(), classes(), x.cols(), input_width());
  Eigen::MatrixXf out(x.rows(), classes());
  HmmOnlineState state;
  // Row by row through Step, so that Predict and Step cannot differ.
  for (Eigen::Index t = 0; t < x.rows(); ++t) out.row(t) = Step(state, x.row(t).transpose()).transpose();
  return out;
}

std::unique_ptr<OnlineState> HmmModel::Start() const { return std::make_unique<HmmOnlineState>(); }

Eigen::VectorXf HmmModel::Step(OnlineState& state, const Eigen::VectorXf& sample) const {
  HmmOnlineState* s = dynamic_cast<HmmOnlineState*>(&state);
  ANCHORING_THROW_UNLESS(s != nullptr, "state is not an HMM's OnlineState");
  ANCHORING_THROW_UNLESS(classes() > 0 && sample.size() == input_width(), classes(), sample.size(), input_width());
  ANCHORING_THROW_UNLESS(s->first || s->belief.size() == classes(), s->belief.size(), classes());
  const int observation = gmm_.Component(sample);  // throws on a non-finite value
  ForwardUpdate(hmm_, s->first, observation, s->belief);
  s->first = false;
  return s->belief.cast<float>();
}

std::string HmmModel::Serialize() const {
  ANCHORING_THROW_UNLESS(classes() > 0, "hmm: Serialize of an unfitted model");
  nlohmann::json j;
  j["classes"] = classes();
  j["input_width"] = input_width();
  j["components"] = components();
  j["gmm"] = nlohmann::json::parse(gmm_.Serialize());
  j["initial"] = std::vector<double>(hmm_.initial.data(), hmm_.initial.data() + hmm_.initial.size());
  j["transition"] = RowsJson(hmm_.transition);
  j["emission"] = RowsJson(hmm_.emission);
  nlohmann::json scored = nlohmann::json::array();
  for (const HmmCandidate& c : candidates_)
    scored.push_back({{"components", c.components},
                      {"validation_accuracy", c.validation_accuracy},
                      {"train_log_likelihood", c.train_log_likelihood}});
  j["candidates"] = std::move(scored);
  return j.dump();
}

Status HmmModel::Deserialize(const std::string& json) {
  ANCHORING_ASSIGN_OR_RETURN(const nlohmann::json j, ParseObject(json, "hmm: "));
  ANCHORING_ASSIGN_OR_RETURN(const int classes, ReadPositiveInt(j, "classes"));
  ANCHORING_ASSIGN_OR_RETURN(const int width, ReadPositiveInt(j, "input_width"));
  ANCHORING_ASSIGN_OR_RETURN(const int components, ReadPositiveInt(j, "components"));
  if (!j.contains("gmm")) return Malformed("gmm", "is missing");
  GaussianMixture gmm;
  if (Status s = gmm.Deserialize(j.at("gmm").dump()); !s.ok()) {
    const auto inner = s.details().find("member");
    return DataLossError("hmm: member 'gmm': " + s.message())
        .WithDetail("member", inner == s.details().end() ? "gmm" : "gmm." + inner->second);
  }
  if (gmm.components() != components || gmm.dimension() != width)
    return Malformed("gmm", "has " + std::to_string(gmm.components()) + " components of width " +
                                std::to_string(gmm.dimension()) + ", expected " + std::to_string(components) +
                                " of width " + std::to_string(width));
  DiscreteHmm hmm;
  Eigen::MatrixXd initial;
  ANCHORING_RETURN_IF_ERROR(ReadStochastic(j, "initial", 1, classes, /*vector=*/true, initial));
  hmm.initial = initial.row(0).transpose();
  ANCHORING_RETURN_IF_ERROR(ReadStochastic(j, "transition", classes, classes, /*vector=*/false, hmm.transition));
  ANCHORING_RETURN_IF_ERROR(ReadStochastic(j, "emission", classes, components, /*vector=*/false, hmm.emission));
  if (!j.contains("candidates")) return Malformed("candidates", "is missing");
  const nlohmann::json& cj = j.at("candidates");
  if (!cj.is_array()) return Malformed("candidates", "is not an array");
  std::vector<HmmCandidate> scored;
  for (std::size_t i = 0; i < cj.size(); ++i) {
    const nlohmann::json& c = cj[i];
    const std::string at = "candidates[" + std::to_string(i) + "]";
    if (!c.is_object() || !c.contains("components") || !c["components"].is_number_integer() ||
        !c.contains("validation_accuracy") || !c["validation_accuracy"].is_number() ||
        !c.contains("train_log_likelihood") ||
        !(c["train_log_likelihood"].is_number() || c["train_log_likelihood"].is_null()))
      return Malformed(at, "is not {components, validation_accuracy, train_log_likelihood}");
    // JSON has no infinity: an impossible training sequence's -inf is written as null.
    const double ll = c["train_log_likelihood"].is_null() ? -std::numeric_limits<double>::infinity()
                                                          : c["train_log_likelihood"].get<double>();
    scored.push_back({c["components"].get<int>(), c["validation_accuracy"].get<double>(), ll});
  }
  gmm_ = std::move(gmm);
  hmm_ = std::move(hmm);
  candidates_ = std::move(scored);
  return OkStatus();
}

}  // namespace anchoring::learning
