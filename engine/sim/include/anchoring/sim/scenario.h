// Scenario: one scripted scene of the kitchen in which a person performs one
// of the paper's five actions on two objects of interest, among distractors.
//
//   pour   a beer bottle is lifted, tilted over a coffee mug, and put back
//   stir   a wooden spoon goes into a soup bowl, stirs in circles, comes out
//   put    a cup or a mug is lifted and set down beside a plate
//   grate  cheese is rubbed up and down on a grater
//   slice  a knife saws down through a lemon on a cutting board
//
// A scenario is a pure function of (name, seed, options): the seed draws the
// durations, speeds, amplitudes, positions on the table, the hand's tremor,
// the side the person stands on, and 2-4 distractors from the categories not
// in use, placed without overlap. Poses are functions of time, so any frame
// rate samples the same motion. Object ids: 1 is the moved object, 2 the
// other object of interest, then supports (slice's board) and distractors.
//
// Immutable once made; SceneAt() may be called from any thread.
#ifndef ANCHORING_SIM_SCENARIO_H_
#define ANCHORING_SIM_SCENARIO_H_

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "anchoring/core/status.h"
#include "anchoring/sim/scene.h"

namespace anchoring::sim {

/// A span of scenario time, seconds from the scenario's start.
struct TimeWindow {
  double start = 0.0;
  double end = 0.0;
  bool Contains(double t) const { return t >= start && t <= end; }
  double length() const { return end - start; }
};

struct ScenarioOptions {
  CameraOptions camera;
  TableOptions table;
  /// -1: 2 to 4 distractors, drawn per seed. Otherwise exactly this many, in
  /// [0, 9], as far as they fit on the table.
  int distractors = -1;
  /// The occluder set to break tracks (issue 7): when positive, the person's
  /// other hand holds a towel between the camera and the moved object for
  /// this many seconds in the middle of the hold window, while the object
  /// moves; it sweeps in and out over 0.25 s. It is part of the occluder
  /// (FrameTruth::kOccluderLabel). Longer than a tracker can coast (0.5 s),
  /// it ends the object's track; the object comes back elsewhere, often
  /// half-hidden and misclassified at first. 0 (default): no towel. In [0, 5].
  double occlusion_s = 0.0;
};

/// The five scenario names, in the paper's order: pour, stir, put, grate, slice.
const std::vector<std::string>& ScenarioNames();

struct ScenarioScript;  // scenario_script.h, private

class Scenario {
 public:
  /// Builds the named scenario. kInvalidArgument (detail "scenario") for an
  /// unknown name, (detail "distractors") for a count outside [-1, 9].
  static Result<Scenario> Make(std::string_view name, std::uint64_t seed, const ScenarioOptions& options = {});

  Scenario(Scenario&&) noexcept;
  Scenario& operator=(Scenario&&) noexcept;
  ~Scenario();

  const std::string& name() const;
  /// The action label, as the paper names it: the scenario's name.
  const std::string& action() const;
  std::uint64_t seed() const;
  const ScenarioOptions& options() const;
  /// Seconds, 6 to 15.
  double duration() const;
  /// When the action itself happens: the tilt and pour, the circling, the
  /// carry from lift-off to set-down, the rubbing, the sawing.
  TimeWindow action_window() const;
  /// When the hand holds the moved object.
  TimeWindow hold_window() const;
  /// When the towel hides the moved object (ScenarioOptions::occlusion_s),
  /// sweeps included; empty (start = end = 0) without one.
  TimeWindow occlusion_window() const;
  /// The two objects of interest: {moved object, other object}.
  std::vector<int> objects_of_interest() const;
  /// "far" (across the table), "left" or "right": where the person stands.
  const std::string& person_side() const;
  /// Every object with its pose at t = 0.
  const std::vector<SceneObject>& objects() const;
  /// Frames at t = k / fps for k in [0, FrameCount(fps)).
  int FrameCount(double fps) const;
  /// Camera, table, objects at time t, and the hand and arm.
  Scene SceneAt(double t) const;

 private:
  explicit Scenario(std::unique_ptr<const ScenarioScript> script);
  std::unique_ptr<const ScenarioScript> script_;
};

}  // namespace anchoring::sim

#endif  // ANCHORING_SIM_SCENARIO_H_
