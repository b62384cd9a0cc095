// pour: a beer bottle is lifted, tilted over a coffee mug until it pours,
// held there, tilted back and put back where it stood.
//
// Randomised per seed: where the mug stands and where the bottle stands
// (0.20-0.28 m from it), the lift (0.12-0.18 m), the pouring tilt (80-115°)
// and the height of the bottle's mouth over the mug (3-7 cm), the durations of
// every phase, a small wobble of the tilt while pouring, and the tremor.
// Action window: from the start of the tilt to the end of the tilt back.
#include <cmath>

#include "../scenario_script.h"

namespace anchoring::sim {

using Eigen::Vector2f;
using Eigen::Vector3f;

void BuildPour(ScriptBuilder& b) {
  const Shape mug = ScriptBuilder::ShapeOf("coffee_mug");
  const Shape bottle = ScriptBuilder::ShapeOf("beer_bottle");
  // Mug anywhere with room around it; the bottle beside it.
  Vector2f mug_xy = b.FreeSpot(mug.footprint_radius + 0.12f).value_or(Vector2f(0.05f, 0.1f));
  Vector2f bottle_xy = mug_xy + Vector2f(-0.24f, 0.0f);
  for (int attempt = 0; attempt < 400; ++attempt) {
    const double angle = b.U(0, 2 * M_PI), distance = b.U(0.20, 0.28);
    const Vector2f c = mug_xy + static_cast<float>(distance) * Vector2f(std::cos(angle), std::sin(angle));
    if (b.IsFree(c, bottle.footprint_radius)) {
      bottle_xy = c;
      break;
    }
  }
  const int bottle_index =
      b.AddObject("beer_bottle", ScriptBuilder::RestPose(bottle_xy, static_cast<float>(b.U(0, 2 * M_PI))), true);
  b.AddObject("coffee_mug", ScriptBuilder::RestPose(mug_xy, static_cast<float>(b.U(0, 2 * M_PI))), true);
  b.Reserve(0.5f * (mug_xy + bottle_xy), 0.5f * (mug_xy - bottle_xy).norm() + 0.05f);

  // The pouring pose for tilt theta: the bottle turns about the horizontal
  // axis across the line to the mug, its mouth just beyond the mug's centre,
  // at least h_pour over the rim and high enough that the base stays clear of
  // the table.
  const Vector2f dir = (mug_xy - bottle_xy).normalized();
  const Vector3f d(dir.x(), dir.y(), 0.0f);
  const Vector3f axis = Vector3f::UnitZ().cross(d);
  const float mouth_height = bottle.bounds.max().z();
  const float body_radius = 0.031f;
  const float mug_top = mug.bounds.max().z();
  const float h_pour = static_cast<float>(b.U(0.03, 0.07));
  const Pose start = b.rest(bottle_index);
  auto pour_pose = [=](double theta) {
    const float th = static_cast<float>(theta);
    const Eigen::Quaternionf q = (Eigen::Quaternionf(Eigen::AngleAxisf(th, axis)) * start.orientation).normalized();
    const float mouth_z =
        std::max(mug_top + h_pour, mouth_height * std::cos(th) + body_radius * std::sin(th) + 0.03f);
    const Vector3f mouth(mug_xy.x() - 0.012f * dir.x(), mug_xy.y() - 0.012f * dir.y(), mouth_z);
    return Pose{mouth - q * Vector3f(0, 0, mouth_height), q};
  };
  const double degree = M_PI / 180.0;
  const double theta_pre = b.U(10, 20) * degree, theta_max = b.U(80, 115) * degree;

  PoseTrack& track = b.track(bottle_index);
  const double idle = b.U(0.3, 0.8), reach = b.U(0.8, 1.3);
  const double grasp = idle + reach;
  track.Hold(grasp + 0.15);
  const double lift_start = track.end_time();
  const float lift = static_cast<float>(b.U(0.12, 0.18));
  track.MoveTo(Pose{start.position + Vector3f(0, 0, lift), start.orientation}, b.U(0.6, 0.9));
  track.MoveTo(pour_pose(theta_pre), b.U(0.8, 1.2));
  const double action_start = track.end_time();
  const double tilt_in = b.U(0.7, 1.1);
  track.Follow(tilt_in, [=](double tau) {
    return pour_pose(theta_pre + (theta_max - theta_pre) * MinJerk(tau / tilt_in));
  });
  const double pouring = b.U(1.5, 3.0);
  const double wobble = b.U(1.5, 4.0) * degree;
  const int wobbles = std::max(1, static_cast<int>(std::lround(pouring * 0.8)));
  track.Follow(pouring, [=](double tau) {
    return pour_pose(theta_max + wobble * std::sin(2 * M_PI * wobbles * tau / pouring));
  });
  const double tilt_back = b.U(0.6, 1.0);
  track.Follow(tilt_back, [=](double tau) {
    return pour_pose(theta_max + (theta_pre - theta_max) * MinJerk(tau / tilt_back));
  });
  const double action_end = track.end_time();
  track.MoveTo(Pose{start.position + Vector3f(0, 0, lift * static_cast<float>(b.U(0.7, 1.0))), start.orientation},
               b.U(0.9, 1.3));
  track.MoveTo(start, b.U(0.5, 0.8));
  const double set_down = track.end_time();

  b.AddTremor(bottle_index, lift_start + 0.1, set_down - 0.1);
  b.Hold(bottle_index, idle, grasp, set_down + b.U(0.1, 0.25), b.U(0.8, 1.2));
  b.Finish(TimeWindow{action_start, action_end}, b.U(0.3, 0.8));
}

}  // namespace anchoring::sim
