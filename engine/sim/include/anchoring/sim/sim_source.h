// SimSource: the simulated kitchen as a FrameSource (`--source sim`). It plays
// scenarios one after another, rendering each frame on demand.
//
// Frame k of a scenario shows the scene at t = k / fps and is rendered with a
// noise seed derived from (scenario seed, scenario name, k) only, so a
// scenario's frames are the same bit for bit whether they come from `serve`,
// `simulate` or a test. Stamps are the sim's own time line, continuous across
// scenarios: frame n of the stream (counting from the first frame after
// Open() or Rewind()) has stamp n / fps seconds after the epoch; Player
// rebases them onto wall time. Every frame carries its FrameTruth.
//
// Seeds: round r (0, 1, ...) of the scenario list plays every scenario with
// seed base + r. With `endless` (the default, for serve) the rounds never
// end; otherwise Next() returns kOutOfRange after the last scenario of round 0.
// Not thread-safe (see FrameSource).
#ifndef ANCHORING_SIM_SIM_SOURCE_H_
#define ANCHORING_SIM_SIM_SOURCE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "anchoring/sensor/frame_source.h"
#include "anchoring/sim/renderer.h"
#include "anchoring/sim/scenario.h"

namespace anchoring::sim {

struct SimSourceOptions {
  std::vector<std::string> scenarios = ScenarioNames();  // played in this order
  std::uint64_t seed = 1;                                // seed of round 0
  double fps = 30.0;
  ScenarioOptions scenario;                              // camera, table, distractors
  RendererOptions renderer;
  bool endless = true;                                   // after the last scenario, the next round
};

/// The noise seed of frame `frame_index` of a scenario.
std::uint64_t FrameNoiseSeed(const Scenario& scenario, int frame_index);

/// Frame `frame_index` of `scenario` at `fps`, with its truth attached
/// (scenario, seed, action, action_active filled), stamp frame_index / fps
/// seconds and sequence frame_index; frame 0 is a new scene (Frame::new_scene).
Frame RenderScenarioFrame(const Scenario& scenario, int frame_index, double fps, Renderer& renderer);

class SimSource final : public sensor::FrameSource {
 public:
  explicit SimSource(SimSourceOptions options);

  /// Builds the first scenario. kInvalidArgument (detail "source") for an
  /// empty list, an unknown scenario name or an fps outside (0, 1000].
  Status Open() override;
  /// The next frame. kFailedPrecondition before Open(); kOutOfRange after the
  /// last frame when not endless.
  Result<Frame> Next() override;
  /// Back to the first scenario of round 0, stamps from 0.
  Status Rewind() override;
  /// "sim:pour,stir,put,grate,slice (seed 1)".
  std::string description() const override;
  /// The frames of one round when not endless; nullopt when endless.
  std::optional<std::size_t> frame_count() const override { return total_frames_; }

  /// The scenario being played; null before Open().
  const Scenario* current_scenario() const { return scenario_ ? &*scenario_ : nullptr; }

 private:
  Status StartScenario(std::size_t index, std::uint64_t round);

  SimSourceOptions options_;
  Renderer renderer_;
  std::optional<Scenario> scenario_;
  std::size_t scenario_index_ = 0;
  std::uint64_t round_ = 0;
  int next_in_scenario_ = 0;
  int scenario_frames_ = 0;
  std::uint64_t emitted_ = 0;
  std::optional<std::size_t> total_frames_;
};

}  // namespace anchoring::sim

#endif  // ANCHORING_SIM_SIM_SOURCE_H_
