// put: a cup (or a coffee mug) is lifted, carried, and set down elsewhere on
// the table, beside a plate.
//
// Randomised per seed: which object (cup 60%, mug 40%), the plate's place,
// the object's start 0.26-0.34 m from the plate and its goal just beside the
// plate's rim (2.5-6 cm clear of it, at least 0.15 m from the start), the lift (8-15 cm), a
// small tilt while carried (up to 4°), a turn about the vertical (±30°), the
// phase durations, and the tremor.
// Action window: from lift-off to set-down.
#include <cmath>

#include "../scenario_script.h"

namespace anchoring::sim {

using Eigen::Vector2f;
using Eigen::Vector3f;

void BuildPut(ScriptBuilder& b) {
  const char* moved_category = b.rng().Chance(0.6) ? "cup" : "coffee_mug";
  const Shape moved = ScriptBuilder::ShapeOf(moved_category);
  const Shape plate = ScriptBuilder::ShapeOf("plate");
  const Vector2f plate_xy = b.FreeSpot(plate.footprint_radius + 0.02f).value_or(Vector2f(0.1f, 0.12f));
  b.Reserve(plate_xy, plate.footprint_radius);
  const Vector2f start_xy =
      b.FreeSpotNear(plate_xy, 0.26f, 0.34f, moved.footprint_radius).value_or(plate_xy + Vector2f(-0.3f, 0.0f));
  const float start_yaw = static_cast<float>(b.U(0, 2 * M_PI));
  // The moved object is id 1, the plate id 2.
  b.AddObject(moved_category, ScriptBuilder::RestPose(start_xy, start_yaw), true);
  b.AddObject("plate", ScriptBuilder::RestPose(plate_xy, static_cast<float>(b.U(0, 2 * M_PI))), true, false);
  // The goal: beside the plate (just clear of its rim), well away from the
  // start; failing that, across the plate from the start.
  const float beside = plate.footprint_radius + moved.footprint_radius + static_cast<float>(b.U(0.025, 0.06));
  Vector2f goal_xy = plate_xy - beside * (start_xy - plate_xy).normalized();
  for (int attempt = 0; attempt < 400; ++attempt) {
    const double angle = b.U(0, 2 * M_PI);
    const Vector2f c = plate_xy + beside * Vector2f(std::cos(angle), std::sin(angle));
    if ((c - start_xy).norm() >= 0.15f && b.IsFree(c, moved.footprint_radius)) {
      goal_xy = c;
      break;
    }
  }
  b.Reserve(goal_xy, moved.footprint_radius);
  b.Reserve(0.5f * (start_xy + goal_xy), 0.5f * (goal_xy - start_xy).norm());

  PoseTrack& track = b.track(0);
  const Pose start = b.rest(0);
  const double idle = b.U(0.6, 1.2), reach = b.U(0.9, 1.4);
  const double grasp = idle + reach;
  track.Hold(grasp + 0.1);
  const double action_start = track.end_time();
  const float lift = static_cast<float>(b.U(0.08, 0.15));
  const Vector3f tilt_axis = Vector3f(static_cast<float>(b.U(-1, 1)), static_cast<float>(b.U(-1, 1)), 0).normalized();
  const Eigen::Quaternionf tilted =
      Eigen::Quaternionf(Eigen::AngleAxisf(static_cast<float>(b.U(0, 4) * M_PI / 180), tilt_axis)) * start.orientation;
  track.MoveTo(Pose{start.position + Vector3f(0, 0, lift), tilted.normalized()}, b.U(0.6, 0.9));
  const Pose goal = ScriptBuilder::RestPose(goal_xy, start_yaw + static_cast<float>(b.U(-0.52, 0.52)));
  track.MoveTo(Pose{goal.position + Vector3f(0, 0, lift * static_cast<float>(b.U(0.8, 1.1))), goal.orientation},
               b.U(1.4, 2.2));
  track.Hold(b.U(0.2, 0.5));  // hovering over the spot before setting it down
  track.MoveTo(goal, b.U(0.6, 0.9));
  const double set_down = track.end_time();

  b.AddTremor(0, action_start + 0.1, set_down - 0.1);
  b.Hold(0, idle, grasp, set_down + b.U(0.3, 0.5), b.U(0.9, 1.3));
  b.Finish(TimeWindow{action_start, set_down}, b.U(0.5, 1.0));
}

}  // namespace anchoring::sim
