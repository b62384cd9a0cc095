// The paper's matching functions (Persson et al. 2017, §3.2).
#ifndef ANCHORING_ANCHORS_MATCHING_H_
#define ANCHORING_ANCHORS_MATCHING_H_

#include <Eigen/Core>
#include <string>

namespace anchoring::anchors {

/// Eq. 1: the category match of a percept (symbol p_i, confidence phi_i)
/// against an anchor (p_x, phi_x):
///   d_obj = 1 / exp(|phi_i - phi_x| / (phi_i * phi_x))  if p_i == p_x, else 0.
/// 0 also when either confidence is not positive (Eq. 1 divides by their product).
double CategoryMatch(const std::string& percept_category, double percept_confidence,
                     const std::string& anchor_category, double anchor_confidence);

/// Eq. 2: the position match of a percept's position against the anchor's
/// last observed position: d_pos = 1 / exp(L2), L2 in metres. So d_pos > 0.9
/// means closer than ln(1/0.9) = 10.5 cm.
double PositionMatch(const Eigen::Vector3f& percept_position, const Eigen::Vector3f& last_anchor_position);

}  // namespace anchoring::anchors

#endif  // ANCHORING_ANCHORS_MATCHING_H_
