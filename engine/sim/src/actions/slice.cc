// slice: a knife is picked up, its edge set on a lemon lying on a cutting
// board, and sawn back and forth along the blade while it sinks through the
// lemon to the board; then it is laid down again.
//
// The blade stands vertical, edge down, its length b horizontal and pointing
// away from the person, across the lemon's long axis. The edge's middle
// moves as c(t) = lemon + b (x0 + A sin(2 pi f t)) + z h(t), with h falling
// linearly from the lemon's top to the board. Randomised per seed: the
// board's place and turn (±25°), the lemon's place on it, where the knife
// lies, A (2-3.5 cm), f (1.2-2 strokes per second), the cut's duration (a
// whole number of half strokes in 3-5 s), x0 (±2 cm), the phase durations
// and the tremor. Action window: the sawing.
#include <cmath>

#include "../scenario_script.h"

namespace anchoring::sim {

using Eigen::Vector2f;
using Eigen::Vector3f;

void BuildSlice(ScriptBuilder& b) {
  const Shape board = ScriptBuilder::ShapeOf("cutting_board");
  const Shape lemon = ScriptBuilder::ShapeOf("lemon");
  const Shape knife = ScriptBuilder::ShapeOf("knife");
  const Vector2f board_xy = b.FreeSpot(board.footprint_radius).value_or(Vector2f(0.0f, 0.08f));
  const float board_yaw = static_cast<float>(b.U(-25, 25) * M_PI / 180);
  const float board_top = board.bounds.max().z();
  const Vector2f on_board = Eigen::Rotation2Df(board_yaw) *
                            Vector2f(static_cast<float>(b.U(-0.05, 0.05)), static_cast<float>(b.U(-0.03, 0.03)));
  const Vector2f lemon_xy = board_xy + on_board;

  // The blade's direction: from the person's shoulder over the lemon.
  Vector2f away = lemon_xy - b.arm().shoulder.head<2>();
  away = Eigen::Rotation2Df(static_cast<float>(b.U(-20, 20) * M_PI / 180)) * away.normalized();
  const Vector3f blade(away.x(), away.y(), 0.0f);
  const float lemon_yaw = std::atan2(away.y(), away.x()) + static_cast<float>(M_PI / 2 + b.U(-15, 15) * M_PI / 180);

  // Ids: knife 1, lemon 2, board 3 (a support, not of interest).
  const int knife_index = b.AddObject("knife", Pose{}, true, false);
  b.AddObject("lemon", ScriptBuilder::RestPose(lemon_xy, lemon_yaw, board_top), true, false);
  b.AddObject("cutting_board", ScriptBuilder::RestPose(board_xy, board_yaw), false);
  const Vector2f knife_xy =
      b.FreeSpot(knife.footprint_radius).value_or(board_xy + Vector2f(0.0f, -0.2f));
  const Pose knife_rest = ScriptBuilder::RestPose(knife_xy, static_cast<float>(b.U(0, 2 * M_PI)));
  b.script().objects[knife_index].pose = knife_rest;
  b.script().tracks[knife_index] = PoseTrack(knife_rest);
  b.Reserve(knife_xy, knife.footprint_radius);

  // Blade vertical, edge down: local x -> blade, local y -> up, local z -> blade × up.
  Eigen::Matrix3f m;
  m.col(0) = blade;
  m.col(1) = Vector3f::UnitZ();
  m.col(2) = blade.cross(Vector3f::UnitZ());
  const Eigen::Quaternionf upright(m);
  const Vector3f edge_local(0.055f, -0.013f, 0.011f);  // middle of the edge (shapes.cc)
  const float lemon_top = board_top + lemon.bounds.max().z();
  const float x0 = static_cast<float>(b.U(-0.02, 0.02));
  auto slice_pose = [=](float along, float height) {
    const Vector3f edge = Vector3f(lemon_xy.x(), lemon_xy.y(), height) + blade * (x0 + along);
    return Pose{edge - upright * edge_local, upright.normalized()};
  };

  PoseTrack& track = b.track(knife_index);
  const double idle = b.U(0.3, 0.8), reach = b.U(0.8, 1.3);
  const double grasp = idle + reach;
  track.Hold(grasp + 0.1);
  const double lift_start = track.end_time();
  track.MoveTo(Pose{knife_rest.position + Vector3f(0, 0, 0.08f), knife_rest.orientation}, b.U(0.5, 0.8));
  track.MoveTo(slice_pose(0.0f, lemon_top + static_cast<float>(b.U(0.03, 0.05))), b.U(0.9, 1.3));
  const float h0 = lemon_top + 0.003f, h1 = board_top + 0.0015f;
  track.MoveTo(slice_pose(0.0f, h0), b.U(0.3, 0.5));
  const double action_start = track.end_time();
  const double rate = b.U(1.2, 2.0);
  const int half_strokes = std::max(6, static_cast<int>(std::lround(2 * rate * b.U(3.0, 5.0))));
  const double duration = half_strokes / (2 * rate);
  const float amplitude = static_cast<float>(b.U(0.02, 0.035));
  track.Follow(duration, [=](double tau) {
    const float along = amplitude * static_cast<float>(std::sin(2 * M_PI * rate * tau));
    const float height = h0 + (h1 - h0) * static_cast<float>(tau / duration);
    return slice_pose(along, height);
  });
  const double action_end = track.end_time();
  track.MoveTo(slice_pose(0.0f, lemon_top + 0.06f), b.U(0.5, 0.7));
  const Vector2f offset(static_cast<float>(b.U(-0.03, 0.03)), static_cast<float>(b.U(-0.03, 0.03)));
  const Pose rest2 = ScriptBuilder::RestPose(knife_xy + offset, static_cast<float>(b.U(0, 2 * M_PI)));
  track.MoveTo(Pose{rest2.position + Vector3f(0, 0, 0.06f), rest2.orientation}, b.U(0.8, 1.2));
  track.MoveTo(rest2, b.U(0.4, 0.6));
  const double set_down = track.end_time();

  b.AddTremor(knife_index, lift_start + 0.1, set_down - 0.1);
  b.Hold(knife_index, idle, grasp, set_down + b.U(0.1, 0.25), b.U(0.8, 1.2));
  b.Finish(TimeWindow{action_start, action_end}, b.U(0.3, 0.8));
}

}  // namespace anchoring::sim
