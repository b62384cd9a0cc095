// ScenarioScript: the data a Scenario is made of, and ScriptBuilder, the
// helpers that the five action builders (actions/*.cc) share: object
// placement without overlap, the hand's reach-hold-retreat, the tremor, and
// the distractors. Private to the sim module.
#ifndef ANCHORING_SIM_SRC_SCENARIO_SCRIPT_H_
#define ANCHORING_SIM_SRC_SCENARIO_SCRIPT_H_

#include <Eigen/Core>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "anchoring/sim/scenario.h"
#include "motion.h"
#include "random.h"

namespace anchoring::sim {

struct ScenarioScript {
  std::string name;
  std::string action;
  std::uint64_t seed = 0;
  ScenarioOptions options;
  double duration = 0;
  TimeWindow action_window;
  TimeWindow hold_window;
  TimeWindow occlusion_window;  // the towel (ScenarioOptions::occlusion_s); empty without one
  int occluded_index = 0;       // the object the towel hides
  std::vector<SceneObject> objects;  // poses at t = 0
  std::vector<PoseTrack> tracks;     // one per object, same order
  PoseTrack hand;                    // the palm (grip point) position
  ArmModel arm;
  std::string person_side;
};

/// Builds one ScenarioScript. An action builder adds its objects of interest
/// (AddObject), scripts the moved object's track, then calls Hold() for the
/// hand and Finish() for the distractors, the window and the duration.
class ScriptBuilder {
 public:
  ScriptBuilder(std::string name, std::uint64_t seed, const ScenarioOptions& options);

  Rng& rng() { return rng_; }
  double U(double lo, double hi) { return rng_.Uniform(lo, hi); }
  ScenarioScript& script() { return script_; }
  const ArmModel& arm() const { return script_.arm; }

  /// The category's shape (the catalogue is fixed, so this cannot fail).
  static Shape ShapeOf(std::string_view category);
  /// Upright on the table (or on a support at height z), turned by yaw.
  static Pose RestPose(const Eigen::Vector2f& xy, float yaw, float z = 0.0f);

  /// Whether a footprint circle is on the workspace and clear of every placed
  /// or reserved circle.
  bool IsFree(const Eigen::Vector2f& center, float radius) const;
  /// A random free spot for a footprint of `radius`; nullopt after 400 tries.
  std::optional<Eigen::Vector2f> FreeSpot(float radius);
  /// A random free spot at distance [min_distance, max_distance] from `around`.
  std::optional<Eigen::Vector2f> FreeSpotNear(const Eigen::Vector2f& around, float min_distance, float max_distance,
                                              float radius);
  /// Keeps distractors out of a circle (a motion's path).
  void Reserve(const Eigen::Vector2f& center, float radius) { circles_.emplace_back(center, radius); }

  /// Adds an object at `pose` with the next id; returns its index. Its
  /// footprint is reserved unless `reserve` is false.
  int AddObject(std::string_view category, const Pose& pose, bool manipulated, bool reserve = true);
  PoseTrack& track(int index) { return script_.tracks[index]; }
  const Shape& shape(int index) const { return script_.objects[index].shape; }
  const Pose& rest(int index) const { return script_.objects[index].pose; }

  /// Tremor on the moved object while it is off the table, [start, end].
  void AddTremor(int index, double start, double end);
  /// The hand: at rest until reach_start, reaches the object's grip by grasp,
  /// holds it until release, back at rest retreat seconds later. Call it
  /// once the object's track and tremor are final: the hand follows a copy.
  void Hold(int index, double reach_start, double grasp, double release, double retreat);
  /// Adds the distractors and sets the action window and the duration (the
  /// last motion plus `idle_end` seconds).
  void Finish(TimeWindow action_window, double idle_end);

 private:
  Rng rng_;
  ScenarioScript script_;
  std::vector<std::pair<Eigen::Vector2f, float>> circles_;
};

void BuildPour(ScriptBuilder& builder);
void BuildStir(ScriptBuilder& builder);
void BuildPut(ScriptBuilder& builder);
void BuildGrate(ScriptBuilder& builder);
void BuildSlice(ScriptBuilder& builder);

}  // namespace anchoring::sim

#endif  // ANCHORING_SIM_SRC_SCENARIO_SCRIPT_H_
