#include "anchoring/anchors/matching.h"

#include <cmath>

namespace anchoring::anchors {

double CategoryMatch(const std::string& percept_category, double percept_confidence,
                     const std::string& anchor_category, double anchor_confidence) {
  if (percept_category != anchor_category) return 0.0;
  const double product = percept_confidence * anchor_confidence;
  if (!(product > 0.0)) return 0.0;
  return 1.0 / std::exp(std::fabs(percept_confidence - anchor_confidence) / product);
}

double PositionMatch(const Eigen::Vector3f& percept_position, const Eigen::Vector3f& last_anchor_position) {
  return 1.0 / std::exp(static_cast<double>((percept_position - last_anchor_position).norm()));
}

}  // namespace anchoring::anchors
