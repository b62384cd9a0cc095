#include "anchoring/sim/sim_source.h"

#include <memory>

#include "random.h"

namespace anchoring::sim {

std::uint64_t FrameNoiseSeed(const Scenario& scenario, int frame_index) {
  return MixSeed(scenario.seed(), NameHash(scenario.name()), static_cast<std::uint64_t>(frame_index));
}

Frame RenderScenarioFrame(const Scenario& scenario, int frame_index, double fps, Renderer& renderer) {
  ANCHORING_THROW_UNLESS(frame_index >= 0 && fps > 0, frame_index, fps);
  const double t = frame_index / fps;
  RenderedFrame rendered = renderer.Render(scenario.SceneAt(t), FrameNoiseSeed(scenario, frame_index));
  rendered.truth.scenario = scenario.name();
  rendered.truth.seed = scenario.seed();
  rendered.truth.action = scenario.action();
  rendered.truth.action_active = scenario.action_window().Contains(t);
  Frame frame = std::move(rendered.frame);
  frame.truth = std::make_shared<const FrameTruth>(std::move(rendered.truth));
  frame.stamp = TimeFromSeconds(t);
  frame.sequence = static_cast<std::uint64_t>(frame_index);
  frame.new_scene = frame_index == 0;
  return frame;
}

SimSource::SimSource(SimSourceOptions options) : options_(std::move(options)), renderer_(options_.renderer) {}

Status SimSource::Open() {
  auto bad = [](const std::string& message) { return InvalidArgumentError(message).WithDetail("field", "source"); };
  if (options_.scenarios.empty()) return bad("the sim source needs at least one scenario");
  if (!(options_.fps > 0 && options_.fps <= 1000)) return bad("the sim frame rate must be in (0, 1000] frames per second");
  total_frames_.reset();
  std::size_t total = 0;
  for (const std::string& name : options_.scenarios) {
    Result<Scenario> scenario = Scenario::Make(name, options_.seed, options_.scenario);
    if (!scenario.ok()) return bad(scenario.status().message());
    total += static_cast<std::size_t>(scenario->FrameCount(options_.fps));
  }
  if (!options_.endless) total_frames_ = total;
  return Rewind();
}

Status SimSource::StartScenario(std::size_t index, std::uint64_t round) {
  ANCHORING_ASSIGN_OR_RETURN(Scenario scenario,
                             Scenario::Make(options_.scenarios[index], options_.seed + round, options_.scenario));
  scenario_index_ = index;
  round_ = round;
  next_in_scenario_ = 0;
  scenario_frames_ = scenario.FrameCount(options_.fps);
  scenario_ = std::move(scenario);
  return OkStatus();
}

Status SimSource::Rewind() {
  emitted_ = 0;
  return StartScenario(0, 0);
}

Result<Frame> SimSource::Next() {
  if (!scenario_) return FailedPreconditionError("the sim source is not open");
  if (next_in_scenario_ >= scenario_frames_) {
    std::size_t index = scenario_index_ + 1;
    std::uint64_t round = round_;
    if (index == options_.scenarios.size()) {
      if (!options_.endless) return OutOfRangeError("end of the simulated scenarios");
      index = 0;
      ++round;
    }
    ANCHORING_RETURN_IF_ERROR(StartScenario(index, round));
  }
  Frame frame = RenderScenarioFrame(*scenario_, next_in_scenario_, options_.fps, renderer_);
  ++next_in_scenario_;
  frame.stamp = TimeFromSeconds(static_cast<double>(emitted_) / options_.fps);
  frame.sequence = emitted_;
  ++emitted_;
  return frame;
}

std::string SimSource::description() const {
  std::string names;
  for (const std::string& name : options_.scenarios) names += (names.empty() ? "" : ",") + name;
  return "sim:" + names + " (seed " + std::to_string(options_.seed) + ")";
}

}  // namespace anchoring::sim
