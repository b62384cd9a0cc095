#include "anchoring/pipeline/action_dataset.h"

#include <algorithm>
#include <fstream>
#include <future>
#include <nlohmann/json.hpp>
#include <sstream>

#include "anchoring/perception/description.h"
#include "anchoring/pipeline/evaluation.h"
#include "anchoring/sim/scenario.h"
#include "anchoring/sim/sim_source.h"
#include "recognition_input.h"

namespace anchoring::pipeline {

namespace {

constexpr const char* kFormat = "anchord-action-dataset";
constexpr int kVersion = 1;

// One scenario: per frame of its action window, where each anchor was.
struct Recorded {
  std::vector<double> t;
  std::vector<std::map<std::string, Eigen::Vector3f>> positions;  // anchor -> table-frame position, per frame
  std::map<int, std::map<std::string, int>> nearest;             // object -> anchor -> action frames it was the nearest
  std::map<int, std::map<std::string, int>> nearest_outside;     // the same, before and after the action
  std::vector<double> all_t;                                      // every frame, for Segment::kMotion
  std::vector<std::map<std::string, Eigen::Vector3f>> all_positions;
};

// Segment::kMotion: replaces the action window's frames in `rec` by the
// frames from a second before either anchor first moves to when both last
// moved (held positions; unchanged when neither moves).
void MotionSegment(Recorded& rec, const std::string& a, const std::string& b) {
  const learning::RecognizerOptions rule;
  std::optional<std::size_t> first, last;
  for (const std::string& id : {a, b}) {
    std::vector<double> t;
    std::vector<Eigen::Vector3f> p;
    std::vector<std::size_t> frame;
    for (std::size_t k = 0; k < rec.all_t.size(); ++k)
      if (rec.all_positions[k].count(id)) {
        t.push_back(rec.all_t[k]);
        p.push_back(rec.all_positions[k].at(id));
        frame.push_back(k);
      }
    const std::vector<bool> moving = learning::MovingSamples(t, p, rule);
    for (std::size_t i = 0; i < moving.size(); ++i) {
      if (!moving[i]) continue;
      if (!first || frame[i] < *first) first = frame[i];
      if (!last || frame[i] > *last) last = frame[i];
    }
  }
  if (!first) return;
  rec.t.clear();
  rec.positions.clear();
  const double from = rec.all_t[*first] - rule.move_window_s;
  for (std::size_t k = 0; k <= *last; ++k) {
    if (rec.all_t[k] < from) continue;
    rec.t.push_back(rec.all_t[k]);
    rec.positions.push_back(rec.all_positions[k]);
  }
}

// One scenario through perception and anchoring: its episode, or nullopt
// when its two objects did not get two anchors. A recogniser, if given, is
// fed every frame as the daemon feeds its own (t: seconds from the start).
Result<std::optional<ActionEpisode>> RecordEpisode(const ActionDatasetOptions& options, const std::string& name,
                                                   std::uint64_t seed,
                                                   learning::ActionRecognizer* recognizer = nullptr) {
  AnchoringEvaluationOptions scoring;
  scoring.match_distance_m = options.match_distance_m;
  scoring.perceiver = options.perceiver;
  Result<sim::Scenario> scenario = sim::Scenario::Make(name, seed);
  if (!scenario.ok()) return scenario.status();
  sim::Renderer renderer;
  perception::Perceiver perceiver(options.perceiver, options.classifier);
  anchors::Anchorer anchorer(options.anchorer);
  const sim::TimeWindow window = scenario->action_window();
  const std::vector<int> interest = scenario->objects_of_interest();
  Recorded rec;
  std::map<std::string, Eigen::Vector3f> last;  // held positions
  perception::TableFrame table;                 // the last estimated table
  bool have_table = false;
  const int frames = scenario->FrameCount(options.fps);
  for (int k = 0; k < frames; ++k) {
    if (options.stop.stop_requested()) return CancelledError("dataset: stopped");
    const double t = k / options.fps;
    const Frame frame = sim::RenderScenarioFrame(*scenario, k, options.fps, renderer);
    Result<PerceptSet> percepts = perceiver.Perceive(frame);
    PerceptSet input;
    if (percepts.ok()) input = std::move(percepts).value();
    input.frame_sequence = frame.sequence;
    input.stamp = frame.stamp;
    if (input.table_plane) {
      table = perception::TableFrame::FromPlane(*input.table_plane);
      have_table = true;
    }
    const anchors::AnchorDelta delta = anchorer.Update(input);
    if (recognizer && have_table) recognizer->Update(t, RecognitionInput(*anchorer.snapshot(), input.stamp, table));
    const bool in_action = window.Contains(t);
    const EvaluationFrame ev = MakeEvaluationFrame(frame, delta, scoring);
    for (const AnchorObservation& h : ev.anchors) {
      if (!have_table) continue;
      last[h.anchor_id.value()] = InTableFrame(table, h.position);
    }
    for (const TruthObservation& o : ev.truth) {
      if (std::find(interest.begin(), interest.end(), o.object_id) == interest.end()) continue;
      const AnchorObservation* best = nullptr;
      float best_d = static_cast<float>(options.match_distance_m);
      for (const AnchorObservation& h : ev.anchors) {
        if (h.named_occluder) continue;
        const float dist = (h.position - o.position).norm();
        if (dist <= best_d) best_d = dist, best = &h;
      }
      if (best) ++(in_action ? rec.nearest : rec.nearest_outside)[o.object_id][best->anchor_id.value()];
    }
    if (options.segment == ActionDatasetOptions::Segment::kMotion) {
      rec.all_t.push_back(t);
      rec.all_positions.push_back(last);
    }
    if (!in_action) continue;
    rec.t.push_back(t);
    rec.positions.push_back(last);
  }
  // The anchor of each object of interest: the one most often nearest it
  // during the action, else (no anchor lay on it then: it was merged with
  // the other object, or hidden) before or after it; the two distinct.
  std::vector<std::string> chosen;
  for (int id : interest) {
    std::string pick;
    for (const auto* counts : {&rec.nearest[id], &rec.nearest_outside[id]}) {
      int most = 0;
      for (const auto& [anchor, n] : *counts)
        if (n > most && std::find(chosen.begin(), chosen.end(), anchor) == chosen.end()) most = n, pick = anchor;
      if (!pick.empty()) break;
    }
    if (!pick.empty()) chosen.push_back(pick);
  }
  bool kept = chosen.size() == 2 && !rec.t.empty();
  if (kept) {
    ActionEpisode e;
    e.scenario = name;
    e.seed = seed;
    e.action = scenario->action();
    e.anchor_a = chosen[0];
    e.anchor_b = chosen[1];
    if (options.segment == ActionDatasetOptions::Segment::kMotion) MotionSegment(rec, e.anchor_a, e.anchor_b);
    // Frames before an anchor's first position take that first position.
    std::optional<Eigen::Vector3f> first_a, first_b;
    for (const auto& p : rec.positions) {
      if (!first_a && p.count(e.anchor_a)) first_a = p.at(e.anchor_a);
      if (!first_b && p.count(e.anchor_b)) first_b = p.at(e.anchor_b);
    }
    kept = first_a && first_b;
    for (std::size_t k = 0; kept && k < rec.t.size(); ++k) {
      const auto& p = rec.positions[k];
      e.trajectory.t.push_back(rec.t[k]);
      e.trajectory.a.push_back(p.count(e.anchor_a) ? p.at(e.anchor_a) : *first_a);
      e.trajectory.b.push_back(p.count(e.anchor_b) ? p.at(e.anchor_b) : *first_b);
    }
    if (kept) return std::optional<ActionEpisode>(std::move(e));
  }
  return std::optional<ActionEpisode>();
}

}  // namespace

const std::vector<std::string>& ActionClasses() {
  static const std::vector<std::string> kClasses = {"pour", "put", "stir", "grate", "slice"};
  return kClasses;
}

Result<std::vector<learning::LabelledTrajectory>> Labelled(const std::vector<ActionEpisode>& episodes) {
  std::vector<learning::LabelledTrajectory> out;
  const std::vector<std::string>& classes = ActionClasses();
  for (const ActionEpisode& e : episodes) {
    const auto it = std::find(classes.begin(), classes.end(), e.action);
    if (it == classes.end()) return DataLossError("unknown action '" + e.action + "'");
    out.push_back({e.trajectory, static_cast<int>(it - classes.begin()), e.scenario + "-" + std::to_string(e.seed),
                   {anchors::CategoryOfSymbol(e.anchor_a), anchors::CategoryOfSymbol(e.anchor_b)}});
  }
  if (out.empty()) return DataLossError("no episodes");
  return out;
}

Result<std::vector<ActionEpisode>> BuildActionDataset(const ActionDatasetOptions& options) {
  ANCHORING_THROW_UNLESS(options.fps > 0 && options.match_distance_m > 0 && options.threads >= 1, options.fps,
                         options.match_distance_m, options.threads);
  int total = 0;
  for (const auto& [name, n] : options.counts) {
    if (n < 0) return InvalidArgumentError("dataset: count for '" + name + "' is negative");
    total += n * options.max_attempts_per_episode;
  }
  std::vector<ActionEpisode> episodes;
  int index = 0;
  for (const auto& [name, count] : options.counts) {
    int kept_of_action = 0;
    const int attempts = count > 0 ? options.max_attempts_per_episode * count : 0;
    // Seeds in batches of `threads`, one scenario per thread; the results are
    // taken in seed order and stop at `count`, so that the data set is the
    // same for any number of threads.
    for (int i = 0; i < attempts && kept_of_action < count;) {
      const int batch = std::min({options.threads, attempts - i, count - kept_of_action});
      std::vector<std::future<Result<std::optional<ActionEpisode>>>> running;
      for (int b = 0; b < batch; ++b)
        running.push_back(std::async(std::launch::async, [&options, &name, seed = options.first_seed + i + b] {
          return RecordEpisode(options, name, seed);
        }));
      std::vector<Result<std::optional<ActionEpisode>>> results;
      for (auto& r : running) results.push_back(r.get());
      for (int b = 0; b < batch && kept_of_action < count; ++b, ++i, ++index) {
        if (!results[b].ok()) return results[b].status();
        const bool kept = results[b]->has_value();
        if (kept) episodes.push_back(std::move(**results[b]));
        kept_of_action += kept;
        if (options.on_scenario)
          options.on_scenario(index, total, name, options.first_seed + static_cast<std::uint64_t>(i), kept);
      }
    }
  }
  return episodes;
}

Result<std::vector<OnlineRecognitionResult>> EvaluateOnlineRecognition(
    const ActionDatasetOptions& options, std::shared_ptr<const learning::LoadedModel> model,
    const learning::RecognizerOptions& recognizer_options) {
  ANCHORING_THROW_UNLESS(model && options.threads >= 1, options.threads);
  std::vector<std::pair<std::string, std::uint64_t>> runs;
  for (const auto& [name, count] : options.counts)
    for (int i = 0; i < count; ++i) runs.emplace_back(name, options.first_seed + static_cast<std::uint64_t>(i));
  auto one = [&](const std::string& name, std::uint64_t seed) -> Result<OnlineRecognitionResult> {
    learning::ActionRecognizer recognizer(model, recognizer_options);
    ANCHORING_ASSIGN_OR_RETURN(std::optional<ActionEpisode> episode, RecordEpisode(options, name, seed, &recognizer));
    OnlineRecognitionResult r;
    r.scenario = name;
    r.seed = seed;
    std::vector<learning::PairRecognition> pairs(recognizer.finished().begin(), recognizer.finished().end());
    for (const learning::PairRecognition& p : recognizer.live()) pairs.push_back(p);
    r.pairs = static_cast<int>(pairs.size());
    if (!episode) return r;
    r.truth_pair = true;
    r.anchor_a = episode->anchor_a;
    r.anchor_b = episode->anchor_b;
    const auto& classes = model->classes;
    // The recognised pair of the two objects' anchors (either order) with the
    // most samples.
    const learning::PairRecognition* best = nullptr;
    for (const learning::PairRecognition& p : pairs) {
      const bool same = (p.a == r.anchor_a && p.b == r.anchor_b) || (p.a == r.anchor_b && p.b == r.anchor_a);
      if (same && p.label() >= 0 && (!best || p.samples > best->samples)) best = &p;
    }
    if (!best) return r;
    r.recognised = true;
    r.predicted = classes[best->label()];
    r.probability = best->mean(best->label());
    r.samples = best->samples;
    return r;
  };
  std::vector<OnlineRecognitionResult> out;
  for (std::size_t i = 0; i < runs.size(); i += options.threads) {
    std::vector<std::future<Result<OnlineRecognitionResult>>> running;
    for (std::size_t b = i; b < std::min(runs.size(), i + options.threads); ++b)
      running.push_back(std::async(std::launch::async, one, runs[b].first, runs[b].second));
    for (auto& f : running) {
      Result<OnlineRecognitionResult> r = f.get();
      if (!r.ok()) return r.status();
      if (options.on_scenario) options.on_scenario(static_cast<int>(out.size()), static_cast<int>(runs.size()),
                                                   r->scenario, r->seed, r->recognised);
      out.push_back(std::move(r).value());
    }
  }
  return out;
}

Status SaveActionDataset(const std::vector<ActionEpisode>& episodes, const std::filesystem::path& path) {
  nlohmann::json list = nlohmann::json::array();
  for (const ActionEpisode& e : episodes) {
    nlohmann::json a = nlohmann::json::array(), b = nlohmann::json::array();
    for (std::size_t k = 0; k < e.trajectory.t.size(); ++k) {
      a.push_back({e.trajectory.a[k].x(), e.trajectory.a[k].y(), e.trajectory.a[k].z()});
      b.push_back({e.trajectory.b[k].x(), e.trajectory.b[k].y(), e.trajectory.b[k].z()});
    }
    list.push_back({{"scenario", e.scenario}, {"seed", e.seed}, {"action", e.action}, {"anchor_a", e.anchor_a},
                    {"anchor_b", e.anchor_b}, {"t", e.trajectory.t}, {"a", a}, {"b", b}});
  }
  const nlohmann::json j = {{"format", kFormat}, {"version", kVersion}, {"episodes", list}};
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) return UnavailableError("dataset: cannot write " + tmp.string());
    out << j.dump() << "\n";
    if (!out.flush()) return UnavailableError("dataset: cannot write " + tmp.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return UnavailableError("dataset: cannot rename " + tmp.string() + ": " + ec.message());
  return OkStatus();
}

Result<std::vector<ActionEpisode>> LoadActionDataset(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return NotFoundError("dataset: no file " + path.string());
  std::stringstream text;
  text << in.rdbuf();
  auto fail = [&](const std::string& what) { return DataLossError("dataset: " + path.string() + ": " + what); };
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text.str());
  } catch (const nlohmann::json::exception& e) {
    return fail(std::string("not JSON: ") + e.what());
  }
  if (!j.is_object() || j.value("format", "") != kFormat) return fail("not an anchord action data set (format)");
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != kVersion)
    return fail("unsupported version (expected " + std::to_string(kVersion) + ")");
  std::vector<ActionEpisode> out;
  try {
    for (const nlohmann::json& e : j.at("episodes")) {
      ActionEpisode ep;
      ep.scenario = e.at("scenario").get<std::string>();
      ep.seed = e.at("seed").get<std::uint64_t>();
      ep.action = e.at("action").get<std::string>();
      ep.anchor_a = e.at("anchor_a").get<std::string>();
      ep.anchor_b = e.at("anchor_b").get<std::string>();
      ep.trajectory.t = e.at("t").get<std::vector<double>>();
      for (const char* key : {"a", "b"}) {
        auto& into = key[0] == 'a' ? ep.trajectory.a : ep.trajectory.b;
        for (const nlohmann::json& p : e.at(key)) {
          const std::vector<float> v = p.get<std::vector<float>>();
          if (v.size() != 3) return fail("episode " + std::to_string(out.size()) + ": a position is not x, y, z");
          into.emplace_back(v[0], v[1], v[2]);
        }
      }
      if (ep.trajectory.a.size() != ep.trajectory.t.size() || ep.trajectory.b.size() != ep.trajectory.t.size())
        return fail("episode " + std::to_string(out.size()) + ": t, a and b differ in length");
      out.push_back(std::move(ep));
    }
  } catch (const nlohmann::json::exception& e) {
    return fail(e.what());
  }
  return out;
}

}  // namespace anchoring::pipeline
