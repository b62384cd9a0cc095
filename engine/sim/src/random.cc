#include "random.h"

#include <cmath>

namespace anchoring::sim {

namespace {

// The standard normal quantile by bisection on erfc: slow, exact to float
// precision, and run only 2^12 times, once.
double NormalQuantile(double p) {
  double lo = -10.0, hi = 10.0;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double cdf = 0.5 * std::erfc(-mid / std::sqrt(2.0));
    (cdf < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

const GaussianTable& GaussianTable::Get() {
  static const GaussianTable table;
  return table;
}

GaussianTable::GaussianTable() {
  double sum_sq = 0.0;
  std::array<double, kSize> q{};
  for (int i = 0; i < kSize; ++i) {
    q[i] = NormalQuantile((i + 0.5) / kSize);
    sum_sq += q[i] * q[i];
  }
  // The midpoint quantiles are symmetric (mean 0) but their variance falls a
  // little short of 1 because the tails are cut; rescale to exactly 1.
  const double scale = 1.0 / std::sqrt(sum_sq / kSize);
  for (int i = 0; i < kSize; ++i) values_[i] = static_cast<float>(q[i] * scale);
}

}  // namespace anchoring::sim
