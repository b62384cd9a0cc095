// stir: a wooden spoon is picked up from beside a soup bowl, dipped into the
// soup, stirred round in circles, lifted out and laid down again.
//
// While stirring, the spoon's tip circles the bowl's axis at radius r (with a
// slow wobble) just under the soup's surface, and the spoon leans outwards by
// alpha, so the whole spoon sweeps round the bowl. Randomised per seed: the
// bowl's place, where the spoon lies (0.16-0.22 m away), r (2.2-3.5 cm),
// alpha (14-24°), the number of turns (3-5.5) and their rate (0.7-1.3 per
// second), the direction, the phase durations, and the tremor.
// Action window: the circling.
#include <cmath>

#include "../scenario_script.h"

namespace anchoring::sim {

using Eigen::Vector2f;
using Eigen::Vector3f;

void BuildStir(ScriptBuilder& b) {
  const Shape bowl = ScriptBuilder::ShapeOf("soup_bowl");
  const Shape spoon = ScriptBuilder::ShapeOf("wooden_spoon");
  // The spoon leans out of the bowl by up to 0.3 sin(24°) = 0.12 m: keep that clear.
  const Vector2f bowl_xy = b.FreeSpot(bowl.footprint_radius + 0.10f).value_or(Vector2f(0.0f, 0.1f));
  Vector2f spoon_xy = bowl_xy + Vector2f(0.0f, -0.18f);
  float spoon_yaw = 0.0f;
  for (int attempt = 0; attempt < 400; ++attempt) {
    const double angle = b.U(0, 2 * M_PI), distance = b.U(0.16, 0.22);
    const Vector2f c = bowl_xy + static_cast<float>(distance) * Vector2f(std::cos(angle), std::sin(angle));
    // Lying roughly tangentially, so that it does not reach into the bowl.
    const float yaw = static_cast<float>(angle + M_PI / 2 + b.U(-0.4, 0.4));
    const Vector2f along(std::cos(yaw), std::sin(yaw));
    const Vector2f tip = c + 0.15f * along, end = c - 0.15f * along;
    auto on_workspace = [&](const Vector2f& p) { return b.IsFree(p, 0.02f); };
    if (on_workspace(tip) && on_workspace(end) && on_workspace(c)) {
      spoon_xy = c;
      spoon_yaw = yaw;
      break;
    }
  }
  const int spoon_index = b.AddObject("wooden_spoon", ScriptBuilder::RestPose(spoon_xy, spoon_yaw), true, false);
  b.AddObject("soup_bowl", ScriptBuilder::RestPose(bowl_xy, static_cast<float>(b.U(0, 2 * M_PI))), true, false);
  b.Reserve(bowl_xy, bowl.footprint_radius + 0.07f);
  b.Reserve(spoon_xy, 0.15f);

  const Vector3f tip_local(spoon.bounds.max().x() - 0.005f, 0.0f, 0.009f);
  const float bowl_top = bowl.bounds.max().z();
  const float tip_z = static_cast<float>(b.U(0.018, 0.026));  // under the soup (3.5 cm), over the bottom
  const float radius = static_cast<float>(b.U(0.022, 0.035));
  const float lean = static_cast<float>(b.U(14, 24) * M_PI / 180.0);
  const Vector3f centre(bowl_xy.x(), bowl_xy.y(), 0.0f);
  // Spoon pose with the tip at angle phi on the circle of radius r at height
  // z: the handle points up and out (u), the bowl of the spoon faces along the
  // circle (tangent t). Columns: local x (towards the tip) = -u, z = t, y = z × x.
  auto stir_pose = [=](double phi, float z, float r) {
    const Vector3f radial(static_cast<float>(std::cos(phi)), static_cast<float>(std::sin(phi)), 0.0f);
    const Vector3f tangent = Vector3f::UnitZ().cross(radial);
    const Vector3f up_out = std::cos(lean) * Vector3f::UnitZ() + std::sin(lean) * radial;
    Eigen::Matrix3f m;
    m.col(0) = -up_out;
    m.col(2) = tangent;
    m.col(1) = tangent.cross(-up_out);
    const Eigen::Quaternionf q(m);
    const Vector3f tip = centre + r * radial + Vector3f(0, 0, z);
    return Pose{tip - q * tip_local, q.normalized()};
  };

  PoseTrack& track = b.track(spoon_index);
  const Pose rest = b.rest(spoon_index);
  const double idle = b.U(0.3, 0.8), reach = b.U(0.8, 1.3);
  const double grasp = idle + reach;
  track.Hold(grasp + 0.1);
  const double lift_start = track.end_time();
  track.MoveTo(Pose{rest.position + Vector3f(0, 0, 0.08f), rest.orientation}, b.U(0.5, 0.8));
  const double phi0 = b.U(0, 2 * M_PI);
  track.MoveTo(stir_pose(phi0, bowl_top + static_cast<float>(b.U(0.04, 0.07)), radius), b.U(0.9, 1.3));
  track.MoveTo(stir_pose(phi0, tip_z, radius), b.U(0.5, 0.8));

  const double action_start = track.end_time();
  const double turns = b.U(3.0, 5.5), rate = b.U(0.7, 1.3);  // turns, turns per second
  const double sense = b.rng().Sign();
  const double ramp = 0.3;  // s to reach and to leave the full angular speed
  const double duration = turns / rate + ramp;
  const double omega = sense * 2 * M_PI * rate;
  const double wobble_phase = b.U(0, 2 * M_PI);
  auto angle_at = [=](double tau) {
    // Angular speed ramps linearly up over `ramp` and down over the last `ramp`.
    auto integral = [&](double s) { return s < ramp ? 0.5 * s * s / ramp : s - 0.5 * ramp; };
    const double full = integral(duration - ramp) + 0.5 * ramp;  // = duration - ramp
    const double swept = tau <= duration - ramp ? integral(tau)
                                                : full - 0.5 * (duration - tau) * (duration - tau) / ramp;
    return phi0 + omega * swept;
  };
  track.Follow(duration, [=](double tau) {
    const double k = tau / duration;
    const float r = radius * static_cast<float>(1.0 + 0.12 * std::sin(2 * M_PI * 2 * k) * std::cos(wobble_phase));
    const float z = tip_z + 0.004f * static_cast<float>(std::sin(2 * M_PI * 3 * k));
    return stir_pose(angle_at(tau), z, r);
  });
  const double action_end = track.end_time();
  const double phi_end = angle_at(duration);
  track.MoveTo(stir_pose(phi_end, bowl_top + 0.06f, radius), b.U(0.5, 0.8));
  // Laid down again near where it lay, turned a little.
  const Vector2f offset(static_cast<float>(b.U(-0.03, 0.03)), static_cast<float>(b.U(-0.03, 0.03)));
  const Pose rest2 = ScriptBuilder::RestPose(spoon_xy + offset, spoon_yaw + static_cast<float>(b.U(-0.3, 0.3)));
  track.MoveTo(Pose{rest2.position + Vector3f(0, 0, 0.06f), rest2.orientation}, b.U(0.8, 1.2));
  track.MoveTo(rest2, b.U(0.4, 0.6));
  const double set_down = track.end_time();

  b.AddTremor(spoon_index, lift_start + 0.1, set_down - 0.1);
  b.Hold(spoon_index, idle, grasp, set_down + b.U(0.1, 0.25), b.U(0.8, 1.2));
  b.Finish(TimeWindow{action_start, action_end}, b.U(0.3, 0.8));
}

}  // namespace anchoring::sim
