// How things move in the scenarios: time-parameterised pose tracks made of
// minimum-jerk point-to-point moves and scripted segments, a physiological
// tremor, and a two-link arm that reaches for the hand's grip point.
//
// Human point-to-point reaching follows the minimum-jerk profile
// s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 (Flash and Hogan, "The coordination
// of arm movements", J. Neuroscience 1985, eq. 2), so every MoveTo uses it:
// the motion starts and stops with zero velocity and acceleration.
// Value types; a built PoseTrack is immutable and safe to read from any thread.
#ifndef ANCHORING_SIM_SRC_MOTION_H_
#define ANCHORING_SIM_SRC_MOTION_H_

#include <Eigen/Core>
#include <functional>
#include <vector>

#include "anchoring/sim/scene.h"
#include "random.h"

namespace anchoring::sim {

/// Flash and Hogan's minimum-jerk position profile on tau in [0, 1] (clamped).
double MinJerk(double tau);

/// A pose as a function of time: a start pose, then segments back to back.
/// Before time 0 it is the start pose; after the last segment, the last pose.
class PoseTrack {
 public:
  explicit PoseTrack(Pose start = {});

  /// Minimum-jerk move from the current end pose to `to` over `duration` s
  /// (positions interpolated linearly, orientations by slerp).
  PoseTrack& MoveTo(const Pose& to, double duration);
  /// Stays at the end pose for `duration` s.
  PoseTrack& Hold(double duration);
  /// A scripted segment: pose(local time in [0, duration]). It should begin at
  /// end_pose(); its value at `duration` becomes the new end pose.
  PoseTrack& Follow(double duration, std::function<Pose(double)> pose);
  /// Adds jitter(t) to the position at every time (the tremor).
  PoseTrack& SetJitter(std::function<Eigen::Vector3f(double)> jitter);

  double end_time() const { return end_time_; }
  const Pose& end_pose() const { return end_pose_; }
  Pose At(double t) const;

 private:
  struct Segment {
    double start = 0, end = 0;
    Pose from, to;                      // for MoveTo and Hold
    std::function<Pose(double)> pose;   // for Follow
  };
  Pose start_;
  std::vector<Segment> segments_;
  double end_time_ = 0;
  Pose end_pose_;
  std::function<Eigen::Vector3f(double)> jitter_;
};

/// Physiological tremor plus a slow sway of the holding hand: per axis, two
/// sinusoids at 8-12 Hz (Elble, "Physiologic and essential tremor",
/// Neurology 1986) and one at 0.5-1.5 Hz, faded in and out over 0.3 s at the
/// ends of [start, end] and zero outside it.
struct Tremor {
  /// Draws amplitudes (fast part `fast_amplitude`, slow part `slow_amplitude`, metres), frequencies and phases.
  static Tremor Draw(Rng& rng, double start, double end, float fast_amplitude, float slow_amplitude);
  Eigen::Vector3f operator()(double t) const;

  double start = 0, end = 0;
  float amplitude[3][3] = {};
  float frequency[3][3] = {};
  float phase[3][3] = {};
};

/// The person's arm: a shoulder, an upper arm and a forearm of fixed lengths,
/// and a hand around the grip point.
struct ArmModel {
  Eigen::Vector3f shoulder = Eigen::Vector3f(0.0f, 0.72f, 0.42f);  // table frame
  float upper_arm = 0.30f;
  float forearm = 0.27f;
  Material skin{Eigen::Vector3f(0.86f, 0.66f, 0.54f), Texture::kPlain, Surface::kSkin};
  Material sleeve{Eigen::Vector3f(0.20f, 0.30f, 0.55f), Texture::kFabric, Surface::kMatte};
  bool bare_forearm = true;  // sleeve rolled up
};

/// The hand, forearm and upper arm for a hand whose palm is at `grip`, as
/// occluder parts (id FrameTruth::kOccluderLabel). The elbow comes from
/// two-link inverse kinematics (law of cosines) with the elbow bent down and
/// outwards; out of reach, the shoulder leans towards the hand and the arm
/// straightens.
std::vector<SceneObject> ArmParts(const ArmModel& arm, const Eigen::Vector3f& grip);

/// A towel held up by `arm` (the person's other arm): a thin cloth centred at
/// `center` and facing `towards_camera`, with the arm that holds its edge; all
/// occluder parts (ScenarioOptions::occlusion_s).
std::vector<SceneObject> TowelParts(const ArmModel& arm, const Eigen::Vector3f& center,
                                    const Eigen::Vector3f& towards_camera);

}  // namespace anchoring::sim

#endif  // ANCHORING_SIM_SRC_MOTION_H_
