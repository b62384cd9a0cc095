// anchord bench perception: the perception stage on simulated 640x480 frames
// of the stir scenario (a spoon in a bowl, so objects touch) with N objects
// and the hand and arm, against the stock-PCL baseline in the same run.
//
//   ours      Perceiver: Segmenter (decimated average-3D-gradient normals,
//             organized multi-plane, connected components, refinement),
//             description, TrackerPool (projective particle filters), the
//             built-in classifier;
//   baseline  PCL's tutorial pipeline at full resolution: covariance-matrix
//             integral normals, organized multi-plane segmentation, organized
//             connected components, and one KLD-adaptive particle filter per
//             object (400 particles, octree coherence), seeded from the first
//             frame's clusters.
// Prints one JSON line: per-stage median and p95 ms, total median and p95,
// hz (1000 / total median), baseline_hz and ratio = hz / baseline_hz.
#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <thread>

#include "anchoring/perception/baseline.h"
#include "anchoring/perception/baseline_tracker.h"
#include "anchoring/perception/perceiver.h"
#include "anchoring/pipeline/classifier_training.h"
#include "anchoring/sim/scenario.h"
#include "anchoring/sim/sim_source.h"
#include "commands.h"
#include "config.h"

namespace anchoring::cli {

namespace {

using SteadyClock = std::chrono::steady_clock;

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5))];
}

double Round(double x, double scale) { return std::round(x * scale) / scale; }

nlohmann::ordered_json Stat(const std::vector<double>& ms) {
  return {{"median", Round(Percentile(ms, 0.5), 1000)}, {"p95", Round(Percentile(ms, 0.95), 1000)}};
}

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

}  // namespace

int RunPerceptionBench(const po::variables_map& vm) {
  const int frames = vm["frames"].as<int>();
  const int objects = vm["objects"].defaulted() ? 5 : vm["objects"].as<int>();  // the 5 tracked objects
  if (frames < 10 || frames > 100000) return UsageError("bench", "--frames must be in [10, 100000]");
  if (objects < 2 || objects > 11) return UsageError("bench", "--objects must be in [2, 11]");
  sim::ScenarioOptions scenario_options;
  scenario_options.distractors = objects - 2;
  Result<sim::Scenario> scenario = sim::Scenario::Make("stir", 3, scenario_options);
  if (!scenario.ok()) return UsageError("bench", scenario.status().message());
  const int scenario_frames = scenario->FrameCount(30.0);
  sim::Renderer renderer;
  auto frame_at = [&](int k) { return sim::RenderScenarioFrame(*scenario, k % scenario_frames, 30.0, renderer); };

  perception::PerceiverOptions options;
  if (const std::optional<int> bad = TrackerFromFlag("bench", vm, &options.tracker)) return *bad;
  Result<std::shared_ptr<const perception::BuiltinClassifier>> classifier = pipeline::LoadOrTrainBuiltinClassifier(
      BuiltinClassifierPath(DefaultDataDir()), options.segmenter);
  if (!classifier.ok()) {
    std::cerr << "anchord bench: " << classifier.status().message() << "\n";
    return kExitFailure;
  }
  perception::Perceiver perceiver(options, *classifier);
  std::vector<double> normals, plane, clusters, refine, describe, track, classify, total;
  double tracked = 0;
  for (int k = 0; k < frames; ++k) {
    const Frame frame = frame_at(k);
    Result<PerceptSet> percepts = perceiver.Perceive(frame);
    if (!percepts.ok()) {
      std::cerr << "anchord bench: " << percepts.status() << "\n";
      return kExitFailure;
    }
    const perception::PerceptionTimes& t = perceiver.last_times();
    normals.push_back(t.segmentation.normals_ms);
    plane.push_back(t.segmentation.plane_ms);
    clusters.push_back(t.segmentation.clusters_ms);
    refine.push_back(t.segmentation.refine_ms);
    describe.push_back(t.segmentation.describe_ms);
    track.push_back(t.track_ms);
    classify.push_back(t.classify_ms);
    total.push_back(t.total_ms);
    tracked += perceiver.tracks().size();
  }

  // The baseline, on the first baseline_frames of the same frames.
  const int baseline_frames = std::clamp(frames / 10, 10, 30);
  perception::BaselineSegmenter baseline_segmenter;
  perception::BaselineTrackerPool baseline_trackers(400, static_cast<int>(std::thread::hardware_concurrency()));
  std::vector<double> baseline_total;
  for (int k = 0; k < baseline_frames; ++k) {
    const Frame frame = frame_at(k);
    const auto start = SteadyClock::now();
    Result<perception::Segmentation> seg = baseline_segmenter.Segment(frame);
    if (!seg.ok()) {
      std::cerr << "anchord bench: baseline: " << seg.status() << "\n";
      return kExitFailure;
    }
    if (k == 0) {
      for (std::size_t c = 0; c < seg->clusters.size() && c < static_cast<std::size_t>(objects); ++c)
        baseline_trackers.Seed(frame, seg->clusters[c]);
    } else {
      baseline_trackers.Update(frame);
    }
    if (k > 0) baseline_total.push_back(std::chrono::duration<double, std::milli>(SteadyClock::now() - start).count());
  }

  const double hz = 1000.0 / Percentile(total, 0.5);
  const double baseline_hz = 1000.0 / Percentile(baseline_total, 0.5);
  nlohmann::ordered_json out = {
      {"bench", "perception"},
      {"frames", frames},
      {"width", 640},
      {"height", 480},
      {"objects", objects},
      {"tracker", vm["tracker"].as<std::string>()},
      {"tracks_mean", Round(tracked / frames, 100)},
      {"normals_ms", Stat(normals)},
      {"plane_ms", Stat(plane)},
      {"clusters_ms", Stat(clusters)},
      {"refine_ms", Stat(refine)},
      {"describe_ms", Stat(describe)},
      {"track_ms", Stat(track)},
      {"classify_ms", Stat(classify)},
      {"total_ms", Stat(total)},
      {"hz", Round(hz, 10)},
      {"baseline_frames", baseline_frames},
      {"baseline_total_ms", Stat(baseline_total)},
      {"baseline_hz", Round(baseline_hz, 100)},
      {"ratio", Round(hz / baseline_hz, 100)},
      {"cpu", CpuModel()},
      {"cores", std::thread::hardware_concurrency()}};
  std::cout << out.dump() << "\n";
  return kExitOk;
}

}  // namespace anchoring::cli
