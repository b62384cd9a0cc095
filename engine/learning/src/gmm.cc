#include "anchoring/learning/gmm.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "json_rows.h"

namespace anchoring::learning {

namespace {

constexpr double kLogTwoPi = 1.8378770664093454835606594728112;  // log(2 pi)
// A component whose responsibilities sum to less than this many rows has lost
// its rows; its mean and variance are kept (see the header).
constexpr double kEmptyComponent = 1e-8;
// Rows per block in EM: bounds the K x block responsibility matrix (about
// 1.6 MB for K = 200) instead of holding N x K.
constexpr Eigen::Index kBlock = 1024;
// exp(-40) = 4e-18: a responsibility that small changes a sample's mass (>= 1)
// by less than K x 4e-18, far below anything EM or its tests can see.
constexpr double kNegligible = -40.0;

// Uniform in [0, 1) from the top 53 bits: the same numbers on every standard
// library, unlike std::uniform_real_distribution.
double Uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// k-means++ seeding (Arthur and Vassilvitskii 2007): the first seed uniform,
// each next one with probability proportional to its squared distance to the
// nearest seed so far. Also returns each column's nearest seed. x is D x N.
void KMeansPlusPlus(const Eigen::MatrixXd& x, int k, std::mt19937_64& rng, Eigen::MatrixXd& seeds,
                    Eigen::VectorXi& nearest) {
  const Eigen::Index n = x.cols();
  seeds.resize(x.rows(), k);
  nearest = Eigen::VectorXi::Zero(n);
  Eigen::VectorXd d2 = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity());
  Eigen::Index pick = std::min<Eigen::Index>(static_cast<Eigen::Index>(Uniform(rng) * n), n - 1);
  for (int c = 0; c < k; ++c) {
    if (c > 0) {
      const double total = d2.sum();
      if (total > 0) {
        // u first drops below 0 at a row with d2 > 0 (not a seed yet); when
        // rounding leaves it >= 0 to the end, the last such row is taken.
        double u = Uniform(rng) * total;
        pick = -1;
        Eigen::Index last_positive = 0;
        for (Eigen::Index i = 0; i < n; ++i) {
          if (d2(i) > 0) last_positive = i;
          u -= d2(i);
          if (u < 0) {
            pick = i;
            break;
          }
        }
        if (pick < 0) pick = last_positive;
      } else {
        // Fewer distinct rows than components: any row (seeds repeat).
        pick = std::min<Eigen::Index>(static_cast<Eigen::Index>(Uniform(rng) * n), n - 1);
      }
    }
    seeds.col(c) = x.col(pick);
    const Eigen::VectorXd d = (x.colwise() - seeds.col(c)).colwise().squaredNorm().transpose();
    for (Eigen::Index i = 0; i < n; ++i) {
      if (d(i) < d2(i)) {
        d2(i) = d(i);
        nearest(i) = c;
      }
    }
  }
}

std::string Quote(const std::string& member) { return "'" + member + "'"; }

Status Malformed(const std::string& member, const std::string& what) {
  return DataLossError("gmm: member " + Quote(member) + " " + what).WithDetail("member", member);
}

// A K x D matrix of finite numbers from an array of K arrays of D numbers.
Status ReadMatrix(const nlohmann::json& j, const std::string& member, Eigen::Index rows, Eigen::Index cols,
                  Eigen::MatrixXd& out) {
  if (!j.contains(member)) return Malformed(member, "is missing");
  const nlohmann::json& m = j.at(member);
  if (!m.is_array() || static_cast<Eigen::Index>(m.size()) != rows)
    return Malformed(member, "is not an array of " + std::to_string(rows) + " rows");
  out.resize(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r) {
    const nlohmann::json& row = m[static_cast<std::size_t>(r)];
    if (!row.is_array() || static_cast<Eigen::Index>(row.size()) != cols)
      return Malformed(member, "row " + std::to_string(r) + " is not an array of " + std::to_string(cols) + " numbers");
    for (Eigen::Index c = 0; c < cols; ++c) {
      const nlohmann::json& v = row[static_cast<std::size_t>(c)];
      if (!v.is_number() || !std::isfinite(v.get<double>()))
        return Malformed(member, "[" + std::to_string(r) + "][" + std::to_string(c) + "] is not a finite number");
      out(r, c) = v.get<double>();
    }
  }
  return OkStatus();
}


}  // namespace

Status GaussianMixture::Fit(const Eigen::MatrixXf& rows, int components, std::uint64_t seed, int max_iterations,
                            double tolerance, double variance_floor, const IterationCallback& on_iteration) {
  const Eigen::Index n = rows.rows();
  const Eigen::Index dim = rows.cols();
  if (n == 0 || dim == 0)
    return InvalidArgumentError("gmm: rows is empty (" + std::to_string(n) + " x " + std::to_string(dim) + ")");
  if (components < 1 || components > n)
    return InvalidArgumentError("gmm: components is " + std::to_string(components) + ", expected 1 to " +
                                std::to_string(n) + " (the number of rows)");
  if (max_iterations < 0)
    return InvalidArgumentError("gmm: max_iterations is " + std::to_string(max_iterations) + ", expected >= 0");
  if (!(tolerance >= 0)) return InvalidArgumentError("gmm: tolerance is " + std::to_string(tolerance) + ", expected >= 0");
  if (!(variance_floor > 0) || !std::isfinite(variance_floor))
    return InvalidArgumentError("gmm: variance_floor is " + std::to_string(variance_floor) + ", expected > 0");
  for (Eigen::Index c = 0; c < dim; ++c)
    for (Eigen::Index r = 0; r < n; ++r)
      if (!std::isfinite(rows(r, c)))
        return InvalidArgumentError("gmm: rows(" + std::to_string(r) + ", " + std::to_string(c) + ") is not finite");

  const int k = components;
  // Samples as columns: x (D x N), and z = [x^2; x] (2D x N) so that one
  // matrix product gives every log-density (see the E-step).
  const Eigen::MatrixXd x = rows.cast<double>().transpose();
  Eigen::MatrixXd z(2 * dim, n);
  z.topRows(dim) = x.array().square().matrix();
  z.bottomRows(dim) = x;
  const Eigen::VectorXd data_mean = x.rowwise().mean();
  const Eigen::VectorXd data_var = (x.colwise() - data_mean).array().square().rowwise().mean().matrix();
  // Constant features (variance 0) get the floor of a unit-variance feature.
  const Eigen::RowVectorXd floor =
      (variance_floor * data_var.unaryExpr([](double v) { return v > 0 ? v : 1.0; })).transpose();

  // Initialisation: k-means++ seeds, rows to the nearest seed, components at
  // their rows' share, mean and (floored) variance.
  std::mt19937_64 rng(seed);
  Eigen::MatrixXd seeds;
  Eigen::VectorXi nearest;
  KMeansPlusPlus(x, k, rng, seeds, nearest);
  Eigen::VectorXd count = Eigen::VectorXd::Zero(k);
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(k, dim), sum2 = Eigen::MatrixXd::Zero(k, dim);
  for (Eigen::Index i = 0; i < n; ++i) {
    count(nearest(i)) += 1;
    sum.row(nearest(i)) += x.col(i).transpose();
    sum2.row(nearest(i)) += x.col(i).array().square().matrix().transpose();
  }
  weights_.resize(k);
  means_.resize(k, dim);
  variances_.resize(k, dim);
  for (int c = 0; c < k; ++c) {
    // A repeated seed can own no row: it starts at the seed with the data's variance.
    weights_(c) = std::max(count(c), 1.0);
    if (count(c) >= 1) {
      means_.row(c) = sum.row(c) / count(c);
    } else {
      means_.row(c) = seeds.col(c).transpose();
    }
    if (count(c) >= 2) {
      variances_.row(c) = (sum2.row(c) / count(c) - means_.row(c).array().square().matrix()).cwiseMax(floor);
    } else {
      variances_.row(c) = data_var.transpose().cwiseMax(floor);
    }
  }
  weights_ /= weights_.sum();
  Prepare();

  history_.clear();
  iterations_ = 0;
  converged_ = false;
  Eigen::VectorXd resp_sum(k);
  Eigen::MatrixXd stats(k, 2 * dim);  // [sum_n r_nk x_n^2, sum_n r_nk x_n]
  Eigen::MatrixXd a(k, 2 * dim);
  Eigen::VectorXd c0(k);
  Eigen::MatrixXd logp;
  for (;;) {
    // E-step (Bishop Eq. 9.23). log(w_k N(x | mu_k, Sigma_k)) = log_norm_k
    // - 1/2 sum_d (x_d^2 p_kd - 2 x_d mu_kd p_kd + mu_kd^2 p_kd), p = 1/var:
    // the row [-p/2, mu p] of `a` times [x^2; x], plus c0.
    a.leftCols(dim) = -0.5 * precisions_;
    a.rightCols(dim) = means_.cwiseProduct(precisions_);
    c0 = log_norm_ - 0.5 * (means_.array().square() * precisions_.array()).rowwise().sum().matrix();
    resp_sum.setZero();
    stats.setZero();
    double total = 0;
    for (Eigen::Index start = 0; start < n; start += kBlock) {
      const Eigen::Index len = std::min(kBlock, n - start);
      logp.noalias() = a * z.middleCols(start, len);
      logp.colwise() += c0;
      // Log-sum-exp per sample (one contiguous column): subtract the maximum
      // before exp. Terms below exp(kNegligible) of the largest are set to 0
      // without calling exp (scalar here, it was a third of the E-step).
      for (Eigen::Index j = 0; j < len; ++j) {
        double* col = logp.col(j).data();
        double top = col[0];
        for (int c = 1; c < k; ++c) top = std::max(top, col[c]);
        double mass = 0;
        for (int c = 0; c < k; ++c) {
          const double v = col[c] - top;
          col[c] = v < kNegligible ? 0.0 : std::exp(v);
          mass += col[c];
        }
        total += top + std::log(mass);
        const double inverse = 1.0 / mass;
        for (int c = 0; c < k; ++c) col[c] *= inverse;  // responsibilities, K x len
      }
      resp_sum += logp.rowwise().sum();
      stats.noalias() += logp * z.middleCols(start, len).transpose();
    }
    // Bishop Eq. 9.28, per row; it is that of the current parameters.
    const double mean_ll = total / static_cast<double>(n);
    history_.push_back(mean_ll);
    if (iterations_ > 0) {
      if (on_iteration) on_iteration(iterations_, mean_ll);
      if (history_[history_.size() - 1] - history_[history_.size() - 2] < tolerance) {
        converged_ = true;
        break;
      }
    }
    if (iterations_ == max_iterations) break;
    // M-step (Bishop Eqs. 9.24-9.27, diagonal): the variance as E[x^2] - mu^2,
    // which in double loses nothing that matters next to the floor.
    for (int c = 0; c < k; ++c) {
      const double nk = resp_sum(c);
      if (nk < kEmptyComponent) continue;
      means_.row(c) = stats.row(c).tail(dim) / nk;
      variances_.row(c) = (stats.row(c).head(dim) / nk - means_.row(c).array().square().matrix()).cwiseMax(floor);
    }
    weights_ = resp_sum / resp_sum.sum();
    Prepare();
    ++iterations_;
  }
  return OkStatus();
}

void GaussianMixture::Prepare() {
  precisions_ = variances_.cwiseInverse();
  log_norm_.resize(weights_.size());
  for (Eigen::Index c = 0; c < weights_.size(); ++c) {
    // An emptied component's weight may underflow to 0: keep the log finite.
    const double w = std::max(weights_(c), std::numeric_limits<double>::min());
    log_norm_(c) = std::log(w) - 0.5 * variances_.row(c).array().log().sum() - 0.5 * means_.cols() * kLogTwoPi;
  }
}

void GaussianMixture::LogJoint(const Eigen::VectorXd& x, Eigen::VectorXd& out) const {
  // The direct form sum_d (x_d - mu_kd)^2 / var_kd, accumulated feature by
  // feature over all components at once.
  out = log_norm_;
  for (Eigen::Index d = 0; d < means_.cols(); ++d)
    out.array() -= 0.5 * (means_.col(d).array() - x(d)).square() * precisions_.col(d).array();
}

double GaussianMixture::LogLikelihood(const Eigen::MatrixXf& rows) const {
  ANCHORING_THROW_UNLESS(components() > 0 && rows.cols() == dimension(), components(), rows.cols(), dimension());
  Eigen::VectorXd joint;
  double total = 0;
  for (Eigen::Index r = 0; r < rows.rows(); ++r) {
    LogJoint(rows.row(r).transpose().cast<double>(), joint);
    const double top = joint.maxCoeff();
    total += top + std::log((joint.array() - top).exp().sum());
  }
  return total;
}

int GaussianMixture::Component(const Eigen::VectorXf& row) const {
  ANCHORING_THROW_UNLESS(components() > 0 && row.size() == dimension(), components(), row.size(), dimension());
  ANCHORING_THROW_UNLESS(row.allFinite(), row.transpose());
  Eigen::VectorXd joint;
  LogJoint(row.cast<double>(), joint);
  Eigen::Index best = 0;
  joint.maxCoeff(&best);
  return static_cast<int>(best);
}

Eigen::VectorXi GaussianMixture::Components(const Eigen::MatrixXf& rows) const {
  ANCHORING_THROW_UNLESS(components() > 0 && rows.cols() == dimension(), components(), rows.cols(), dimension());
  Eigen::VectorXi out(rows.rows());
  for (Eigen::Index r = 0; r < rows.rows(); ++r) out(r) = Component(rows.row(r).transpose());
  return out;
}

std::string GaussianMixture::Serialize() const {
  ANCHORING_THROW_UNLESS(components() > 0, components());
  nlohmann::json j;
  j["weights"] = std::vector<double>(weights_.data(), weights_.data() + weights_.size());
  j["means"] = RowsJson(means_);
  j["variances"] = RowsJson(variances_);
  return j.dump();
}

Status GaussianMixture::Deserialize(const std::string& json) {
  ANCHORING_ASSIGN_OR_RETURN(const nlohmann::json j, ParseObject(json, "gmm: "));
  if (!j.contains("weights")) return Malformed("weights", "is missing");
  const nlohmann::json& w = j.at("weights");
  if (!w.is_array() || w.empty()) return Malformed("weights", "is not a non-empty array");
  const Eigen::Index k = static_cast<Eigen::Index>(w.size());
  Eigen::VectorXd weights(k);
  for (Eigen::Index c = 0; c < k; ++c) {
    const nlohmann::json& v = w[static_cast<std::size_t>(c)];
    if (!v.is_number() || !(v.get<double>() >= 0) || !std::isfinite(v.get<double>()))
      return Malformed("weights", "[" + std::to_string(c) + "] is not a finite number >= 0");
    weights(c) = v.get<double>();
  }
  if (std::abs(weights.sum() - 1) > 1e-6) return Malformed("weights", "does not sum to 1");
  if (!j.contains("means")) return Malformed("means", "is missing");
  const nlohmann::json& m = j.at("means");
  if (!m.is_array() || m.empty() || !m[0].is_array() || m[0].empty())
    return Malformed("means", "is not an array of non-empty arrays");
  const Eigen::Index dim = static_cast<Eigen::Index>(m[0].size());
  Eigen::MatrixXd means, variances;
  ANCHORING_RETURN_IF_ERROR(ReadMatrix(j, "means", k, dim, means));
  ANCHORING_RETURN_IF_ERROR(ReadMatrix(j, "variances", k, dim, variances));
  if (!(variances.array() > 0).all()) return Malformed("variances", "holds a value <= 0");
  weights_ = std::move(weights);
  means_ = std::move(means);
  variances_ = std::move(variances);
  history_.clear();
  iterations_ = 0;
  converged_ = false;
  Prepare();
  return OkStatus();
}

}  // namespace anchoring::learning
