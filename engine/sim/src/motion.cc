#include "motion.h"

#include <algorithm>
#include <cmath>

#include "anchoring/core/ground_truth.h"

namespace anchoring::sim {

namespace {

using Eigen::Vector3f;
constexpr double kTwoPi = 2.0 * M_PI;

Pose Interpolate(const Pose& a, const Pose& b, double s) {
  const float f = static_cast<float>(s);
  return Pose{a.position + f * (b.position - a.position), a.orientation.slerp(f, b.orientation).normalized()};
}

SceneObject OccluderPart(std::vector<Primitive> primitives, const Material& material, const Pose& pose) {
  SceneObject part;
  part.id = FrameTruth::kOccluderLabel;
  part.shape.category = "occluder";
  part.shape.materials = {material};
  part.shape.primitives = std::move(primitives);
  part.shape.UpdateBounds();
  part.pose = pose;
  return part;
}

}  // namespace

double MinJerk(double tau) {
  tau = std::clamp(tau, 0.0, 1.0);
  return tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
}

PoseTrack::PoseTrack(Pose start) : start_(start), end_pose_(start) {}

PoseTrack& PoseTrack::MoveTo(const Pose& to, double duration) {
  ANCHORING_THROW_UNLESS(duration > 0, duration);
  segments_.push_back(Segment{end_time_, end_time_ + duration, end_pose_, to, {}});
  end_time_ += duration;
  end_pose_ = to;
  return *this;
}

PoseTrack& PoseTrack::Hold(double duration) {
  ANCHORING_THROW_UNLESS(duration >= 0, duration);
  if (duration > 0) return MoveTo(end_pose_, duration);
  return *this;
}

PoseTrack& PoseTrack::Follow(double duration, std::function<Pose(double)> pose) {
  ANCHORING_THROW_UNLESS(duration > 0 && pose != nullptr, duration);
  Segment segment{end_time_, end_time_ + duration, end_pose_, pose(duration), std::move(pose)};
  end_pose_ = segment.to;
  end_time_ += duration;
  segments_.push_back(std::move(segment));
  return *this;
}

PoseTrack& PoseTrack::SetJitter(std::function<Vector3f(double)> jitter) {
  jitter_ = std::move(jitter);
  return *this;
}

Pose PoseTrack::At(double t) const {
  Pose pose = end_pose_;
  if (t <= 0 || segments_.empty()) {
    pose = t <= 0 ? start_ : end_pose_;
  } else {
    // The first segment that ends at or after t (tracks have a dozen segments).
    for (const Segment& s : segments_) {
      if (t > s.end) continue;
      if (s.pose) {
        pose = s.pose(t - s.start);
      } else {
        pose = Interpolate(s.from, s.to, MinJerk((t - s.start) / (s.end - s.start)));
      }
      break;
    }
  }
  if (jitter_) pose.position += jitter_(t);
  return pose;
}

Tremor Tremor::Draw(Rng& rng, double start, double end, float fast_amplitude, float slow_amplitude) {
  Tremor tremor;
  tremor.start = start;
  tremor.end = end;
  for (int axis = 0; axis < 3; ++axis) {
    for (int k = 0; k < 3; ++k) {
      const bool slow = k == 2;
      tremor.amplitude[axis][k] = static_cast<float>((slow ? slow_amplitude : 0.5f * fast_amplitude) *
                                                     rng.Uniform(0.6, 1.0));
      tremor.frequency[axis][k] = static_cast<float>(slow ? rng.Uniform(0.5, 1.5) : rng.Uniform(8.0, 12.0));
      tremor.phase[axis][k] = static_cast<float>(rng.Uniform(0.0, kTwoPi));
    }
  }
  return tremor;
}

Vector3f Tremor::operator()(double t) const {
  constexpr double kFade = 0.3;
  if (t <= start || t >= end) return Vector3f::Zero();
  const double fade = std::min({1.0, (t - start) / kFade, (end - t) / kFade});
  const double envelope = MinJerk(fade);
  Vector3f out;
  for (int axis = 0; axis < 3; ++axis) {
    double sum = 0;
    for (int k = 0; k < 3; ++k) sum += amplitude[axis][k] * std::sin(kTwoPi * frequency[axis][k] * t + phase[axis][k]);
    out[axis] = static_cast<float>(envelope * sum);
  }
  return out;
}

std::vector<SceneObject> ArmParts(const ArmModel& arm, const Vector3f& grip) {
  // Lean: a person reaching far bends forward, carrying the shoulder along.
  constexpr float kComfortableReach = 0.55f;
  constexpr float kLean = 0.7f;
  Vector3f shoulder = arm.shoulder;
  Vector3f to_grip = grip - shoulder;
  to_grip.z() = 0;
  const float horizontal = to_grip.norm();
  if (horizontal > kComfortableReach) shoulder += to_grip / horizontal * ((horizontal - kComfortableReach) * kLean);

  // The wrist sits behind the palm, towards the shoulder and a little above.
  Vector3f back = (shoulder - grip) + Vector3f(0, 0, 0.12f);
  const Vector3f wrist = grip + 0.075f * back.normalized();

  // Elbow by the law of cosines in the plane of shoulder, wrist and the pole
  // (down and away from the table centre).
  const float l1 = arm.upper_arm, l2 = arm.forearm;
  const Vector3f sw = wrist - shoulder;
  const float d = sw.norm();
  Vector3f elbow;
  if (d >= l1 + l2 - 1e-3f || d < 1e-3f) {
    elbow = shoulder + sw * (l1 / (l1 + l2));
  } else {
    const Vector3f axis = sw / d;
    Vector3f outward(shoulder.x(), shoulder.y() - 0.05f, 0.0f);
    if (outward.norm() > 1e-3f) outward.normalize();
    Vector3f pole = Vector3f(0, 0, -1) + 0.6f * outward;
    pole -= axis * pole.dot(axis);
    if (pole.norm() < 1e-4f) pole = axis.unitOrthogonal();
    pole.normalize();
    const float a = (l1 * l1 - l2 * l2 + d * d) / (2 * d);
    const float h = std::sqrt(std::max(0.0f, l1 * l1 - a * a));
    elbow = shoulder + a * axis + h * pole;
  }
  elbow.z() = std::max(elbow.z(), 0.05f);  // the elbow stays above the table top

  // The hand: an ellipsoid palm along the forearm's direction.
  Vector3f x = (grip - wrist).normalized();
  Vector3f y = Vector3f::UnitZ().cross(x);
  y = y.norm() > 1e-3f ? y.normalized() : Vector3f::UnitY();
  const Vector3f z = x.cross(y);
  Eigen::Matrix3f r;
  r << x, y, z;
  Pose hand_pose{grip - 0.01f * x, Eigen::Quaternionf(r).normalized()};

  std::vector<SceneObject> parts;
  parts.push_back(OccluderPart({Primitive::Ellipsoid(Vector3f::Zero(), Vector3f(0.048f, 0.04f, 0.022f), 0)},
                               arm.skin, hand_pose));
  parts.push_back(OccluderPart({Primitive::Capsule(elbow, wrist, 0.032f, 0)},
                               arm.bare_forearm ? arm.skin : arm.sleeve, Pose{}));
  const Vector3f beyond = shoulder + 0.12f * (shoulder - elbow).normalized();  // into the body
  parts.push_back(OccluderPart({Primitive::Capsule(beyond, elbow, 0.045f, 0)}, arm.sleeve, Pose{}));
  return parts;
}

std::vector<SceneObject> TowelParts(const ArmModel& arm, const Vector3f& center, const Vector3f& towards_camera) {
  // The towel: a thin ellipsoid, 34 x 28 cm, facing the camera.
  const Vector3f z = towards_camera.normalized();
  Vector3f x = Vector3f::UnitZ().cross(z);
  x = x.norm() > 1e-3f ? x.normalized() : Vector3f::UnitX();
  const Vector3f y = z.cross(x);
  Eigen::Matrix3f r;
  r << x, y, z;
  const Material towel{Vector3f(0.82f, 0.80f, 0.74f), Texture::kFabric, Surface::kMatte};
  std::vector<SceneObject> parts = {OccluderPart({Primitive::Ellipsoid(Vector3f::Zero(), Vector3f(0.17f, 0.14f, 0.006f), 0)},
                                                 towel, Pose{center, Eigen::Quaternionf(r).normalized()})};
  // The hand holds its edge nearest the shoulder.
  Vector3f to_shoulder = arm.shoulder - center;
  to_shoulder -= z * to_shoulder.dot(z);
  const Vector3f grip = to_shoulder.norm() > 1e-3f ? Vector3f(center + 0.14f * to_shoulder.normalized()) : center;
  for (SceneObject& part : ArmParts(arm, grip)) parts.push_back(std::move(part));
  return parts;
}

}  // namespace anchoring::sim
