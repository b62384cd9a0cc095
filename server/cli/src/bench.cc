// anchord bench WHAT: measure one part of anchord on this machine and print
// one JSON line. Each WHAT is one entry in Benches(); later issues add
// perception, history, learning and api.
//
//   sim   renders 640x480 frames of a scenario with N objects and the hand and
//         arm on one thread, and the same frames by brute force (culling off)
//         as the baseline: {"bench":"sim","frames","width","height","objects",
//         "occluder","fps","ms_median","ms_p95","baseline_frames",
//         "baseline_fps","ratio"}; ratio = fps / baseline_fps.
#include <algorithm>
#include <chrono>
#include <cstring>
#include <iostream>
#include <nlohmann/json.hpp>
#include <vector>

#include "anchoring/core/ground_truth.h"
#include "anchoring/sim/renderer.h"
#include "anchoring/sim/scenario.h"
#include "anchoring/sim/sim_source.h"
#include "commands.h"
#include "config.h"

namespace anchoring::cli {

namespace {

struct Bench {
  const char* name;
  const char* summary;
  int (*run)(const po::variables_map& flags);
};

double Percentile(std::vector<double> values, double p) {
  std::sort(values.begin(), values.end());
  const std::size_t i = static_cast<std::size_t>(p * static_cast<double>(values.size() - 1) + 0.5);
  return values[std::min(i, values.size() - 1)];
}

// Milliseconds per frame over `frames` frames spread across the time the hand
// holds the object (so the occluder is always in the picture). One warm-up
// frame first: it fills the renderer's cached background.
std::vector<double> TimeFrames(const sim::Scenario& scenario, int frames, sim::Renderer& renderer) {
  const sim::TimeWindow hold = scenario.hold_window();
  auto frame_index = [&](int k) { return static_cast<int>((hold.start + (k + 0.5) / frames * hold.length()) * 30.0); };
  (void)sim::RenderScenarioFrame(scenario, frame_index(0), 30.0, renderer);
  std::vector<double> ms;
  ms.reserve(frames);
  for (int k = 0; k < frames; ++k) {
    const auto start = std::chrono::steady_clock::now();
    const Frame frame = sim::RenderScenarioFrame(scenario, frame_index(k), 30.0, renderer);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    if (frame.truth == nullptr) std::abort();  // keeps the frame observable
  }
  return ms;
}

int RunSimBench(const po::variables_map& vm) {
  const int frames = vm["frames"].as<int>();
  const int objects = vm["objects"].as<int>();
  if (frames < 1 || frames > 100000) return UsageError("bench", "--frames must be in [1, 100000]");
  if (objects < 2 || objects > 11) return UsageError("bench", "--objects must be in [2, 11] (bottle, mug, distractors)");
  sim::ScenarioOptions options;
  options.distractors = objects - 2;
  Result<sim::Scenario> scenario = sim::Scenario::Make("pour", 1, options);
  if (!scenario.ok()) return UsageError("bench", scenario.status().message());

  sim::Renderer culled;
  const std::vector<double> ms = TimeFrames(*scenario, frames, culled);
  sim::RendererOptions brute_force;
  brute_force.cull = false;
  sim::Renderer baseline(brute_force);
  const int baseline_frames = std::clamp(frames / 10, 3, 30);
  const std::vector<double> baseline_ms = TimeFrames(*scenario, baseline_frames, baseline);

  double total = 0, baseline_total = 0;
  for (double m : ms) total += m;
  for (double m : baseline_ms) baseline_total += m;
  const double fps = 1000.0 * frames / total, baseline_fps = 1000.0 * baseline_frames / baseline_total;
  auto round = [](double x, double scale) { return std::round(x * scale) / scale; };
  const sim::CameraOptions& camera = scenario->options().camera;
  std::cout << nlohmann::ordered_json{{"bench", "sim"},
                              {"frames", frames},
                              {"width", camera.width},
                              {"height", camera.height},
                              {"objects", scenario->objects().size()},
                              {"occluder", true},
                              {"fps", round(fps, 10)},
                              {"ms_median", round(Percentile(ms, 0.5), 1000)},
                              {"ms_p95", round(Percentile(ms, 0.95), 1000)},
                              {"baseline_frames", baseline_frames},
                              {"baseline_fps", round(baseline_fps, 100)},
                              {"ratio", round(fps / baseline_fps, 10)}}
                   .dump()
            << "\n";
  return kExitOk;
}

const std::vector<Bench>& Benches() {
  static const std::vector<Bench> kBenches = {
      {"sim", "the simulated kitchen's renderer: 640x480, N objects + hand and arm, one thread", &RunSimBench},
      {"perception", "segmentation, tracking and classification of sim frames vs stock PCL", &RunPerceptionBench},
      {"history", "SQLite history: 20 anchors at 30 frames/s, 10 minutes; reads of one anchor", &RunHistoryBench},
      {"learning", "fit times of the three action models on a data set (--data), and online inference", &RunLearningBench},
      {"conceptnet", "affordance answer latency with ConceptNet upstream offline, down and slow (--data: offline base)",
       &RunConceptNetBench},
      {"api", "GET /api/v1/anchors under keep-alive load, and 50 stream clients + 1 stalled, sim at full rate",
       &RunApiBench},
  };
  return kBenches;
}

}  // namespace

po::options_description BenchFlags() {
  po::options_description d;
  d.add_options()
      ("what", po::value<std::string>(), "what to measure (the first argument): sim, perception, history, learning, conceptnet, api")
      ("frames", po::value<int>()->default_value(300), "frames to measure")
      ("objects", po::value<int>()->default_value(6), "sim: objects on the table, besides the hand and arm")
      ("tracker", po::value<std::string>()->default_value("annealed"), "perception: the particle filters, annealed or single (anchord serve --help)")
      ("seconds", po::value<double>()->default_value(10), "api: seconds of each load")
      ("connections", po::value<int>()->default_value(4), "api: keep-alive HTTP connections")
      ("clients", po::value<int>()->default_value(50), "api: WebSocket stream clients (besides the stalled one)")
      ("dashboards", po::value<int>()->default_value(3),
       "api: stream clients subscribed as the web dashboard is (every type and camera images)")
      ("http-threads", po::value<int>()->default_value(1), "api: the server's threads")
      ("data", po::value<std::string>(), "learning: the data set (anchord dataset build); conceptnet: the offline base to import; api: an action model file (default: the cached built-in one)");
  return d;
}

int RunBench(const po::variables_map& vm) {
  if (!vm.count("what")) return UsageError("bench", "say what to measure, e.g. 'anchord bench sim'");
  const std::string what = vm["what"].as<std::string>();
  std::string names;
  for (const Bench& bench : Benches()) {
    if (what == bench.name) return bench.run(vm);
    names += (names.empty() ? "" : ", ") + std::string(bench.name);
  }
  return UsageError("bench", "unknown benchmark '" + what + "'; use " + names);
}

}  // namespace anchoring::cli
