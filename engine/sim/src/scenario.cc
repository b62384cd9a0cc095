#include "anchoring/sim/scenario.h"

#include <algorithm>
#include <cmath>

#include "scenario_script.h"

namespace anchoring::sim {

namespace {

using Eigen::Vector2f;
using Eigen::Vector3f;

// Where objects may stand: the part of the table top that the default camera
// sees whole (footprints stay inside), metres in the table frame.
constexpr float kWorkspaceXMin = -0.42f, kWorkspaceXMax = 0.42f;
constexpr float kWorkspaceYMin = -0.24f, kWorkspaceYMax = 0.36f;
constexpr float kClearance = 0.02f;  // between two footprints
constexpr int kMaxDistractors = 9;
constexpr double kTowelSweep_s = 0.25;  // the towel sweeps in and out (ScenarioOptions::occlusion_s)
constexpr float kTowelGap_m = 0.13f;    // from the object's centre towards the camera

}  // namespace

const std::vector<std::string>& ScenarioNames() {
  static const std::vector<std::string> kNames = {"pour", "stir", "put", "grate", "slice"};
  return kNames;
}

// --- ScriptBuilder ---------------------------------------------------------

ScriptBuilder::ScriptBuilder(std::string name, std::uint64_t seed, const ScenarioOptions& options)
    : rng_(MixSeed(seed, NameHash(name))) {
  script_.name = name;
  script_.action = std::move(name);
  script_.seed = seed;
  script_.options = options;
  // The person: across the table half of the time, else at one end of it.
  ArmModel& arm = script_.arm;
  const double side = rng_.Uniform();
  if (side < 0.5) {
    script_.person_side = "far";
    arm.shoulder = Vector3f(static_cast<float>(U(-0.25, 0.25)), 0.72f, 0.42f);
  } else {
    const float sign = side < 0.75 ? -1.0f : 1.0f;
    script_.person_side = sign < 0 ? "left" : "right";
    arm.shoulder = Vector3f(sign * 0.78f, static_cast<float>(U(0.0, 0.3)), 0.42f);
  }
  static const Vector3f kSleeves[] = {{0.20f, 0.30f, 0.55f}, {0.55f, 0.12f, 0.14f}, {0.15f, 0.40f, 0.22f},
                                      {0.30f, 0.30f, 0.32f}, {0.85f, 0.85f, 0.82f}, {0.60f, 0.45f, 0.20f}};
  arm.sleeve.color = kSleeves[rng_.Int(0, 5)];
  const float skin = static_cast<float>(U(0.75, 1.05));
  arm.skin.color = Vector3f(0.86f, 0.66f, 0.54f) * skin;
  arm.bare_forearm = rng_.Chance(0.6);
  script_.hand = PoseTrack(Pose{});
}

Shape ScriptBuilder::ShapeOf(std::string_view category) { return MakeShape(category).value(); }

Pose ScriptBuilder::RestPose(const Vector2f& xy, float yaw, float z) {
  return Pose{Vector3f(xy.x(), xy.y(), z), Eigen::Quaternionf(Eigen::AngleAxisf(yaw, Vector3f::UnitZ()))};
}

bool ScriptBuilder::IsFree(const Vector2f& center, float radius) const {
  if (center.x() - radius < kWorkspaceXMin || center.x() + radius > kWorkspaceXMax ||
      center.y() - radius < kWorkspaceYMin || center.y() + radius > kWorkspaceYMax)
    return false;
  for (const auto& [c, r] : circles_)
    if ((center - c).norm() < radius + r + kClearance) return false;
  return true;
}

std::optional<Vector2f> ScriptBuilder::FreeSpot(float radius) {
  for (int attempt = 0; attempt < 400; ++attempt) {
    const Vector2f c(static_cast<float>(U(kWorkspaceXMin, kWorkspaceXMax)),
                     static_cast<float>(U(kWorkspaceYMin, kWorkspaceYMax)));
    if (IsFree(c, radius)) return c;
  }
  return std::nullopt;
}

std::optional<Vector2f> ScriptBuilder::FreeSpotNear(const Vector2f& around, float min_distance, float max_distance,
                                                    float radius) {
  for (int attempt = 0; attempt < 400; ++attempt) {
    const double angle = U(0, 2 * M_PI), distance = U(min_distance, max_distance);
    const Vector2f c = around + static_cast<float>(distance) * Vector2f(std::cos(angle), std::sin(angle));
    if (IsFree(c, radius)) return c;
  }
  return std::nullopt;
}

int ScriptBuilder::AddObject(std::string_view category, const Pose& pose, bool manipulated, bool reserve) {
  SceneObject object;
  object.id = static_cast<int>(script_.objects.size()) + 1;
  object.shape = ShapeOf(category);
  object.pose = pose;
  object.manipulated = manipulated;
  if (reserve) circles_.emplace_back(pose.position.head<2>(), object.shape.footprint_radius);
  script_.objects.push_back(std::move(object));
  script_.tracks.emplace_back(pose);
  return static_cast<int>(script_.objects.size()) - 1;
}

void ScriptBuilder::AddTremor(int index, double start, double end) {
  // 0.5-1.5 mm of 8-12 Hz tremor and 1-3 mm of slow sway (metres).
  const Tremor tremor = Tremor::Draw(rng_, start, end, static_cast<float>(U(0.0005, 0.0015)),
                                     static_cast<float>(U(0.001, 0.003)));
  script_.tracks[index].SetJitter([tremor](double t) { return tremor(t); });
}

void ScriptBuilder::Hold(int index, double reach_start, double grasp, double release, double retreat) {
  ANCHORING_THROW_UNLESS(reach_start < grasp && grasp < release && retreat > 0, reach_start, grasp, release, retreat);
  const ArmModel& arm = script_.arm;
  Vector2f inward = Vector2f(0.0f, 0.05f) - arm.shoulder.head<2>();
  inward.normalize();
  const Vector3f rest(arm.shoulder.x() + 0.28f * inward.x(), arm.shoulder.y() + 0.28f * inward.y(), 0.12f);
  const PoseTrack object = script_.tracks[index];  // a copy, tremor included
  const Vector3f grip = script_.objects[index].shape.grip;
  auto grip_at = [object, grip](double t) { return object.At(t) * grip; };
  // Reach and retreat along an arc that clears the objects on the table.
  auto arc = [](const Vector3f& from, const Vector3f& to, double duration, float lift) {
    return [=](double tau) {
      const double s = MinJerk(tau / duration);
      Vector3f p = from + static_cast<float>(s) * (to - from);
      p.z() += lift * static_cast<float>(std::sin(M_PI * s));
      return Pose{p, Eigen::Quaternionf::Identity()};
    };
  };
  const float lift = static_cast<float>(U(0.04, 0.09));
  PoseTrack hand(Pose{rest, Eigen::Quaternionf::Identity()});
  hand.Hold(reach_start);
  hand.Follow(grasp - reach_start, arc(rest, grip_at(grasp), grasp - reach_start, lift));
  hand.Follow(release - grasp, [grip_at, grasp](double tau) {
    return Pose{grip_at(grasp + tau), Eigen::Quaternionf::Identity()};
  });
  hand.Follow(retreat, arc(grip_at(release), rest, retreat, lift));
  script_.hand = std::move(hand);
  script_.hold_window = TimeWindow{grasp, release};
}

void ScriptBuilder::Finish(TimeWindow action_window, double idle_end) {
  script_.action_window = action_window;
  // Distractors: categories not yet on the table, in a seeded random order.
  std::vector<std::string> unused;
  for (const std::string& category : Categories()) {
    bool used = false;
    for (const SceneObject& o : script_.objects) used |= o.shape.category == category;
    if (!used) unused.push_back(category);
  }
  for (std::size_t i = unused.size(); i > 1; --i) std::swap(unused[i - 1], unused[rng_.Int(0, static_cast<int>(i) - 1)]);
  const int wanted = script_.options.distractors >= 0 ? script_.options.distractors : rng_.Int(2, 4);
  int placed = 0;
  for (const std::string& category : unused) {
    if (placed == wanted) break;
    const Shape shape = ShapeOf(category);
    const std::optional<Vector2f> spot = FreeSpot(shape.footprint_radius);
    if (!spot) continue;  // does not fit: try a smaller category
    AddObject(category, RestPose(*spot, static_cast<float>(U(0, 2 * M_PI))), /*manipulated=*/false);
    ++placed;
  }
  double end = script_.hand.end_time();
  for (const PoseTrack& track : script_.tracks) end = std::max(end, track.end_time());
  script_.duration = end + idle_end;
}

// --- Scenario ---------------------------------------------------------------

Result<Scenario> Scenario::Make(std::string_view name, std::uint64_t seed, const ScenarioOptions& options) {
  if (options.distractors < -1 || options.distractors > kMaxDistractors)
    return InvalidArgumentError("distractors must be -1 (random) or in [0, " + std::to_string(kMaxDistractors) +
                                "], not " + std::to_string(options.distractors))
        .WithDetail("field", "distractors");
  if (!(options.occlusion_s >= 0.0 && options.occlusion_s <= 5.0))
    return InvalidArgumentError("occlusion_s must be in [0, 5] seconds, not " + std::to_string(options.occlusion_s))
        .WithDetail("field", "occlusion_s");
  options.camera.Validate();
  ScriptBuilder builder{std::string(name), seed, options};
  if (name == "pour") {
    BuildPour(builder);
  } else if (name == "stir") {
    BuildStir(builder);
  } else if (name == "put") {
    BuildPut(builder);
  } else if (name == "grate") {
    BuildGrate(builder);
  } else if (name == "slice") {
    BuildSlice(builder);
  } else {
    return InvalidArgumentError("unknown scenario '" + std::string(name) + "'; use pour, stir, put, grate or slice")
        .WithDetail("field", "scenario");
  }
  ScenarioScript& script = builder.script();
  if (options.occlusion_s > 0) {
    // The towel: centred on the hold window, over the moved object (id 1).
    const double mid = 0.5 * (script.hold_window.start + script.hold_window.end);
    script.occlusion_window = TimeWindow{mid - 0.5 * options.occlusion_s - kTowelSweep_s,
                                         mid + 0.5 * options.occlusion_s + kTowelSweep_s};
    for (std::size_t i = 0; i < script.objects.size(); ++i)
      if (script.objects[i].id == 1) script.occluded_index = static_cast<int>(i);
  }
  return Scenario(std::make_unique<const ScenarioScript>(std::move(script)));
}

Scenario::Scenario(std::unique_ptr<const ScenarioScript> script) : script_(std::move(script)) {}
Scenario::Scenario(Scenario&&) noexcept = default;
Scenario& Scenario::operator=(Scenario&&) noexcept = default;
Scenario::~Scenario() = default;

const std::string& Scenario::name() const { return script_->name; }
const std::string& Scenario::action() const { return script_->action; }
std::uint64_t Scenario::seed() const { return script_->seed; }
const ScenarioOptions& Scenario::options() const { return script_->options; }
double Scenario::duration() const { return script_->duration; }
TimeWindow Scenario::action_window() const { return script_->action_window; }
TimeWindow Scenario::hold_window() const { return script_->hold_window; }
TimeWindow Scenario::occlusion_window() const { return script_->occlusion_window; }
const std::string& Scenario::person_side() const { return script_->person_side; }
const std::vector<SceneObject>& Scenario::objects() const { return script_->objects; }

std::vector<int> Scenario::objects_of_interest() const {
  std::vector<int> ids;
  for (const SceneObject& o : script_->objects)
    if (o.manipulated) ids.push_back(o.id);
  return ids;
}

int Scenario::FrameCount(double fps) const {
  ANCHORING_THROW_UNLESS(fps > 0, fps);
  return static_cast<int>(std::ceil(script_->duration * fps - 1e-9));
}

Scene Scenario::SceneAt(double t) const {
  Scene scene;
  scene.camera = script_->options.camera;
  scene.table = script_->options.table;
  scene.objects = script_->objects;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) scene.objects[i].pose = script_->tracks[i].At(t);
  scene.occluder = ArmParts(script_->arm, script_->hand.At(t).position);
  const TimeWindow towel = script_->occlusion_window;
  if (towel.length() > 0 && towel.Contains(t)) {
    // The other arm: the shoulder 36 cm beside this one, towards the table's middle.
    ArmModel other = script_->arm;
    if (script_->person_side == "far")
      other.shoulder.x() += other.shoulder.x() > 0 ? -0.36f : 0.36f;
    else
      other.shoulder.y() += other.shoulder.y() > 0.15f ? -0.36f : 0.36f;
    const SceneObject& hidden = scene.objects[script_->occluded_index];
    const Eigen::Vector3f center = hidden.pose * hidden.shape.center();
    const Eigen::Vector3f camera = CameraPose(scene.camera).translation();
    const Eigen::Vector3f towards = (camera - center).normalized();
    // Sweeping in and out: from 40 cm aside (in the image's horizontal) to in front.
    const double in = std::clamp((t - towel.start) / kTowelSweep_s, 0.0, 1.0);
    const double out = std::clamp((towel.end - t) / kTowelSweep_s, 0.0, 1.0);
    Eigen::Vector3f aside = Eigen::Vector3f::UnitZ().cross(towards);
    aside = aside.norm() > 1e-3f ? aside.normalized() : Eigen::Vector3f::UnitX();
    const float off = 0.40f * static_cast<float>(1.0 - MinJerk(std::min(in, out)));
    const auto parts = TowelParts(other, center + kTowelGap_m * towards + off * aside, towards);
    scene.occluder.insert(scene.occluder.end(), parts.begin(), parts.end());
  }
  return scene;
}

}  // namespace anchoring::sim
