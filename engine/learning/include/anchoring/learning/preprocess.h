// Preprocessing of anchor trajectories into model inputs, as the paper's
// §4.1.2 does: the positions of an episode's two anchors, resampled to 10 Hz
// by linear interpolation, moved so that the action starts at the origin,
// velocity (the per-sample difference, saturated at +-0.1) and acceleration
// (the difference of the velocity) appended as the input variant asks,
// rotated about the vertical axis for augmentation, and normalised by a mean
// and standard deviation fitted on training data only.
//
// Positions are in a frame whose z axis is up (the table frame), metres.
#ifndef ANCHORING_LEARNING_PREPROCESS_H_
#define ANCHORING_LEARNING_PREPROCESS_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "anchoring/core/status.h"

namespace anchoring::learning {

/// The input variants of the paper's Table 1.
enum class Signals { kPos, kVel, kAcc, kPosVel, kPosVelAcc };
const char* SignalsName(Signals s);               // "pos", "vel", "acc", "pos+vel", "pos+vel+acc"
Result<Signals> ParseSignals(const std::string& name);
int SignalsWidth(Signals s);                      // features per sample for two anchors: 6, 6, 6, 12, 18

/// One episode: the two anchors' positions over time (same stamps).
struct Trajectory {
  std::vector<double> t;             // seconds, increasing
  std::vector<Eigen::Vector3f> a, b; // table frame, metres
};

struct Preprocessing {
  Signals signals = Signals::kPosVel;
  double rate_hz = 10.0;
  float velocity_limit = 0.1f;  // per-sample velocity and acceleration are clamped to +-this
  Eigen::VectorXf mean, stddev; // per feature; empty until fitted
};

/// Resampled, moved to the origin and rotated by `yaw` radians about z, then
/// the signals: T x SignalsWidth rows, not yet normalised. InvalidArgument for
/// fewer than 2 samples, mismatched sizes or stamps that do not increase.
Result<Eigen::MatrixXf> Features(const Trajectory& trajectory, const Preprocessing& p, double yaw = 0.0,
                                 bool swap_anchors = false);

/// Fits mean and standard deviation (floored at 1e-6) over every row.
void FitNormalisation(const std::vector<Eigen::MatrixXf>& training, Preprocessing& p);
/// (x - mean) / stddev, row by row. ProgrammerError if not fitted or widths differ.
Eigen::MatrixXf Normalise(const Eigen::MatrixXf& x, const Preprocessing& p);

}  // namespace anchoring::learning

#endif  // ANCHORING_LEARNING_PREPROCESS_H_
