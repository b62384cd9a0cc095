#include "anchoring/learning/preprocess.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace anchoring::learning {

const char* SignalsName(Signals s) {
  switch (s) {
    case Signals::kPos: return "pos";
    case Signals::kVel: return "vel";
    case Signals::kAcc: return "acc";
    case Signals::kPosVel: return "pos+vel";
    case Signals::kPosVelAcc: return "pos+vel+acc";
  }
  return "?";
}

Result<Signals> ParseSignals(const std::string& name) {
  for (Signals s : {Signals::kPos, Signals::kVel, Signals::kAcc, Signals::kPosVel, Signals::kPosVelAcc})
    if (name == SignalsName(s)) return s;
  return InvalidArgumentError("signals: '" + name + "' is none of pos, vel, acc, pos+vel, pos+vel+acc");
}

int SignalsWidth(Signals s) {
  switch (s) {
    case Signals::kPos:
    case Signals::kVel:
    case Signals::kAcc: return 6;
    case Signals::kPosVel: return 12;
    case Signals::kPosVelAcc: return 18;
  }
  return 0;
}

Result<Eigen::MatrixXf> Features(const Trajectory& tr, const Preprocessing& p, double yaw, bool swap_anchors) {
  const std::size_t n = tr.t.size();
  if (n < 2) return InvalidArgumentError("trajectory: " + std::to_string(n) + " samples, at least 2 needed");
  if (tr.a.size() != n || tr.b.size() != n)
    return InvalidArgumentError("trajectory: " + std::to_string(n) + " stamps but " + std::to_string(tr.a.size()) +
                                " and " + std::to_string(tr.b.size()) + " positions");
  for (std::size_t i = 1; i < n; ++i)
    if (!(tr.t[i] > tr.t[i - 1])) return InvalidArgumentError("trajectory: stamps do not increase at " + std::to_string(i));
  if (!(p.rate_hz > 0)) return InvalidArgumentError("preprocessing: rate_hz must be positive");
  // Resample both anchors to rate_hz by linear interpolation (§4.1.2).
  const double step = 1.0 / p.rate_hz;
  const int samples = static_cast<int>(std::floor((tr.t.back() - tr.t.front()) / step + 1e-9)) + 1;
  const std::vector<Eigen::Vector3f>& first = swap_anchors ? tr.b : tr.a;
  const std::vector<Eigen::Vector3f>& second = swap_anchors ? tr.a : tr.b;
  Eigen::MatrixXf pos(samples, 6);
  std::size_t j = 0;
  for (int k = 0; k < samples; ++k) {
    const double t = tr.t.front() + k * step;
    while (j + 2 < n && tr.t[j + 1] < t) ++j;
    const double span = tr.t[j + 1] - tr.t[j];
    const float w = static_cast<float>(std::clamp((t - tr.t[j]) / span, 0.0, 1.0));
    pos.block<1, 3>(k, 0) = ((1 - w) * first[j] + w * first[j + 1]).transpose();
    pos.block<1, 3>(k, 3) = ((1 - w) * second[j] + w * second[j + 1]).transpose();
  }
  // Start at the origin: both anchors move by the first anchor's start (the
  // pair keeps its relative placement), then turn about the vertical axis.
  const Eigen::Vector3f origin = pos.block<1, 3>(0, 0).transpose();
  const Eigen::Matrix3f turn = Eigen::AngleAxisf(static_cast<float>(yaw), Eigen::Vector3f::UnitZ()).toRotationMatrix();
  for (int k = 0; k < samples; ++k)
    for (int a = 0; a < 2; ++a)
      pos.block<1, 3>(k, 3 * a) = (turn * (pos.block<1, 3>(k, 3 * a).transpose() - origin)).transpose();
  // Velocity: the per-sample difference (0 at the first sample), clamped;
  // acceleration: the same of the velocity.
  auto derivative = [&](const Eigen::MatrixXf& x) {
    Eigen::MatrixXf d = Eigen::MatrixXf::Zero(x.rows(), x.cols());
    for (int k = 1; k < x.rows(); ++k) d.row(k) = x.row(k) - x.row(k - 1);
    return d.cwiseMax(-p.velocity_limit).cwiseMin(p.velocity_limit).eval();
  };
  const Eigen::MatrixXf vel = derivative(pos);
  Eigen::MatrixXf out(samples, SignalsWidth(p.signals));
  switch (p.signals) {
    case Signals::kPos: out = pos; break;
    case Signals::kVel: out = vel; break;
    case Signals::kAcc: out = derivative(vel); break;
    case Signals::kPosVel: out << pos, vel; break;
    case Signals::kPosVelAcc: out << pos, vel, derivative(vel); break;
  }
  return out;
}

void FitNormalisation(const std::vector<Eigen::MatrixXf>& training, Preprocessing& p) {
  ANCHORING_THROW_UNLESS(!training.empty(), "no training data to fit the normalisation on");
  const Eigen::Index d = training.front().cols();
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(d), sq = Eigen::VectorXd::Zero(d);
  double rows = 0;
  for (const Eigen::MatrixXf& x : training) {
    ANCHORING_THROW_UNLESS(x.cols() == d, x.cols(), d);
    sum += x.cast<double>().colwise().sum().transpose();
    sq += x.cast<double>().array().square().colwise().sum().matrix().transpose();
    rows += x.rows();
  }
  ANCHORING_THROW_UNLESS(rows > 0, "training data without rows");
  const Eigen::VectorXd mean = sum / rows;
  const Eigen::VectorXd var = (sq / rows - mean.array().square().matrix()).cwiseMax(0.0);
  p.mean = mean.cast<float>();
  p.stddev = var.cwiseSqrt().cwiseMax(1e-6).cast<float>();
}

Eigen::MatrixXf Normalise(const Eigen::MatrixXf& x, const Preprocessing& p) {
  ANCHORING_THROW_UNLESS(p.mean.size() == x.cols() && p.stddev.size() == x.cols(), "normalisation not fitted",
                         p.mean.size(), x.cols());
  return ((x.rowwise() - p.mean.transpose()).array().rowwise() / p.stddev.transpose().array()).matrix();
}

}  // namespace anchoring::learning
