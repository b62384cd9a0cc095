// grate: a block of cheese is taken, rubbed up and down on a box grater's
// face, and put down again.
//
// The cheese lies flat against the grater's wide face and moves sinusoidally
// along a stroke axis in that face, near vertical (tilted by up to 10°).
// Randomised per seed: the grater's place and turn (±40° from facing the
// camera; 30% of the time the face away from the camera is used, so that the
// grater hides the cheese), the cheese's place (0.15-0.22 m away), the stroke
// centre height (0.10-0.14 m), amplitude (3.5-6 cm), rate (1.2-2 strokes per
// second) and count (a whole number of half strokes in 3-5 s), the phase
// durations, and the tremor.
// Action window: the rubbing.
#include <cmath>

#include "../scenario_script.h"

namespace anchoring::sim {

using Eigen::Vector2f;
using Eigen::Vector3f;

void BuildGrate(ScriptBuilder& b) {
  const Shape grater = ScriptBuilder::ShapeOf("grater");
  const Shape cheese = ScriptBuilder::ShapeOf("cheese");
  const Vector2f grater_xy = b.FreeSpot(grater.footprint_radius + 0.09f).value_or(Vector2f(0.0f, 0.12f));
  const float grater_yaw = static_cast<float>(b.U(-40, 40) * M_PI / 180);
  const Pose grater_pose = ScriptBuilder::RestPose(grater_xy, grater_yaw);
  // The grating face: local -y of the grater faces the camera (which looks along +y).
  const float face_sign = b.rng().Chance(0.7) ? -1.0f : 1.0f;
  const Vector3f n = grater_pose.orientation * Vector3f(0, face_sign, 0);
  const float face_offset = grater.bounds.max().y();  // 4 cm
  const Vector3f across = n.cross(Vector3f::UnitZ());
  b.Reserve(grater_xy, grater.footprint_radius);
  b.Reserve((grater_pose.position + 0.08f * n).head<2>(), 0.08f);
  const Vector2f cheese_xy =
      b.FreeSpotNear(grater_xy, 0.15f, 0.22f, cheese.footprint_radius).value_or(grater_xy + Vector2f(0.18f, 0.0f));
  const int cheese_index =
      b.AddObject("cheese", ScriptBuilder::RestPose(cheese_xy, static_cast<float>(b.U(0, 2 * M_PI))), true);
  b.AddObject("grater", grater_pose, true, false);

  // Cheese against the face: local y along n (its -y face touches the
  // grater), local x across the face, z up. Columns [n × z, n, z].
  Eigen::Matrix3f m;
  m.col(0) = across;
  m.col(1) = n;
  m.col(2) = Vector3f::UnitZ();
  const Eigen::Quaternionf pressed(m);
  const float half_thickness = cheese.bounds.max().y();
  const Vector3f cheese_centre_local = cheese.center();
  const float beta = static_cast<float>(b.U(-10, 10) * M_PI / 180);
  const Vector3f stroke = std::cos(beta) * Vector3f::UnitZ() + std::sin(beta) * across;
  const float centre_height = static_cast<float>(b.U(0.10, 0.14));
  const float amplitude = static_cast<float>(b.U(0.035, 0.06));
  const Vector3f face_centre =
      grater_pose.position + (face_offset + half_thickness + 0.001f) * n + Vector3f(0, 0, centre_height);
  auto pressed_pose = [=](float along) {
    const Vector3f centre = face_centre + along * stroke;
    return Pose{centre - pressed * cheese_centre_local, pressed.normalized()};
  };

  PoseTrack& track = b.track(cheese_index);
  const Pose rest = b.rest(cheese_index);
  const double idle = b.U(0.3, 0.8), reach = b.U(0.8, 1.3);
  const double grasp = idle + reach;
  track.Hold(grasp + 0.1);
  const double lift_start = track.end_time();
  track.MoveTo(Pose{rest.position + Vector3f(0, 0, 0.10f), rest.orientation}, b.U(0.5, 0.8));
  track.MoveTo(pressed_pose(0.0f), b.U(0.9, 1.3));
  const double action_start = track.end_time();
  const double rate = b.U(1.2, 2.0);  // strokes (up and down) per second
  const int half_strokes = std::max(6, static_cast<int>(std::lround(2 * rate * b.U(3.0, 5.0))));
  const double duration = half_strokes / (2 * rate);
  track.Follow(duration, [=](double tau) {
    // A slightly skewed sine: people push down harder and faster.
    const double phase = 2 * M_PI * rate * tau;
    const double along = std::sin(phase) + 0.12 * std::sin(2 * phase);
    return pressed_pose(amplitude * static_cast<float>(along / 1.1));
  });
  const double action_end = track.end_time();
  const Vector2f offset(static_cast<float>(b.U(-0.03, 0.03)), static_cast<float>(b.U(-0.03, 0.03)));
  const Pose rest2 = ScriptBuilder::RestPose(cheese_xy + offset, static_cast<float>(b.U(0, 2 * M_PI)));
  track.MoveTo(Pose{rest2.position + Vector3f(0, 0, 0.08f), rest2.orientation}, b.U(0.8, 1.2));
  track.MoveTo(rest2, b.U(0.4, 0.6));
  const double set_down = track.end_time();

  b.AddTremor(cheese_index, lift_start + 0.1, set_down - 0.1);
  b.Hold(cheese_index, idle, grasp, set_down + b.U(0.1, 0.25), b.U(0.8, 1.2));
  b.Finish(TimeWindow{action_start, action_end}, b.U(0.3, 0.8));
}

}  // namespace anchoring::sim
