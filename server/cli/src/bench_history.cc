// anchord bench history: the SQLite history under the daemon's load.
//
//   writes   20 anchors tracked at 30 frames/s: each frame is one AnchorDelta
//            (20 anchors changed, 20 position samples, 20 continuous events),
//            appended as fast as the store takes them for 10 minutes of
//            stream time (18,000 frames); per_frame_ms is the wall time from
//            the first Append to the committed Flush, divided by the frames:
//            what one frame costs the machine, amortised.
//   read     one anchor's 10 minutes of history (18,000 samples), median of
//            10 reads: read_10min_ms.
//   baseline the same writes without the store's design: one autocommitted
//            INSERT per sample (no batching, default journal), for 300
//            frames: baseline_per_frame_ms, and ratio = baseline / ours.
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "anchoring/history/store.h"
#include "commands.h"

namespace anchoring::cli {

namespace {

using SteadyClock = std::chrono::steady_clock;

constexpr int kAnchors = 20;
constexpr double kFps = 30.0;

anchors::AnchorDelta Frame(int k, Time t0) {
  anchors::AnchorDelta d;
  d.stamp = t0 + DurationFromSeconds(k / kFps);
  for (int a = 0; a < kAnchors; ++a) {
    anchors::Anchor anchor;
    anchor.anchor_id = AnchorId("object-" + std::to_string(a + 1));
    anchor.category = "object";
    anchor.confidence = 0.5;
    anchor.category_distribution = {{"object", 0.5}};
    anchor.observations = static_cast<std::uint64_t>(k + 1);
    anchor.created = t0;
    anchor.last_seen = d.stamp;
    anchor.confirmed = k > 30;
    d.changed.push_back(anchor);
    const float x = 0.01f * a + 0.001f * static_cast<float>(k % 100);
    d.samples.push_back({anchor.anchor_id, anchors::kPositionAttribute, {d.stamp, {x, 0.1f, 1.0f}}});
    d.events.push_back({k == 0 ? anchors::EventKind::kAcquire : anchors::EventKind::kTrack, anchor.anchor_id, d.stamp,
                        {}, k > 0});
  }
  return d;
}

double Ms(SteadyClock::time_point a, SteadyClock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

double Round(double x, double scale) { return std::round(x * scale) / scale; }

}  // namespace

int RunHistoryBench(const po::variables_map& vm) {
  const int frames = vm["frames"].defaulted() ? 18'000 : vm["frames"].as<int>();
  if (frames < 300 || frames > 1'000'000) return UsageError("bench", "--frames must be in [300, 1000000] for history");
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("anchord_bench_history_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const Time t0 = TimeFromSeconds(1'800'000'000.0);

  double per_frame_ms = 0, read_ms = 0;
  std::size_t read_samples = 0;
  history::StoreStats stats;
  {
    auto store = history::Store::Open((dir / "bench.db").string());
    if (!store.ok()) {
      std::cerr << "anchord bench: " << store.status() << "\n";
      return kExitFailure;
    }
    const auto start = SteadyClock::now();
    for (int k = 0; k < frames; ++k) (*store)->Append(Frame(k, t0));
    if (Status s = (*store)->Flush(); !s.ok()) {
      std::cerr << "anchord bench: " << s << "\n";
      return kExitFailure;
    }
    per_frame_ms = Ms(start, SteadyClock::now()) / frames;
    stats = (*store)->stats();
    std::vector<double> reads;
    for (int i = 0; i < 10; ++i) {
      const auto r0 = SteadyClock::now();
      auto samples = (*store)->History(AnchorId("object-7"), t0, t0 + std::chrono::minutes(10), 100'000);
      reads.push_back(Ms(r0, SteadyClock::now()));
      if (!samples.ok()) {
        std::cerr << "anchord bench: " << samples.status() << "\n";
        return kExitFailure;
      }
      read_samples = samples->size();
    }
    std::sort(reads.begin(), reads.end());
    read_ms = reads[reads.size() / 2];
  }

  // Baseline: one autocommitted INSERT per sample, default rollback journal.
  double baseline_per_frame_ms = 0;
  {
    sqlite3* db = nullptr;
    sqlite3_open((dir / "baseline.db").string().c_str(), &db);
    sqlite3_exec(db, "CREATE TABLE positions (anchor_id TEXT, t INTEGER, x REAL, y REAL, z REAL)", nullptr, nullptr,
                 nullptr);
    const int baseline_frames = 300;
    const auto start = SteadyClock::now();
    for (int k = 0; k < baseline_frames; ++k) {
      const anchors::AnchorDelta d = Frame(k, t0);
      for (const auto& s : d.samples) {
        const std::string sql = "INSERT INTO positions VALUES ('" + s.anchor_id.value() + "', " +
                                std::to_string(s.sample.stamp.time_since_epoch().count()) + ", " +
                                std::to_string(s.sample.values[0]) + ", 0.1, 1.0)";
        sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr);
      }
    }
    baseline_per_frame_ms = Ms(start, SteadyClock::now()) / baseline_frames;
    sqlite3_close(db);
  }
  std::filesystem::remove_all(dir);

  nlohmann::ordered_json out = {{"bench", "history"},
                                {"frames", frames},
                                {"anchors", kAnchors},
                                {"fps", kFps},
                                {"samples", stats.samples_written},
                                {"transactions", stats.transactions},
                                {"samples_per_s", Round(stats.samples_written / (per_frame_ms * frames / 1000.0), 1)},
                                {"per_frame_ms", Round(per_frame_ms, 1e4)},
                                {"read_10min_samples", read_samples},
                                {"read_10min_ms", Round(read_ms, 1000)},
                                {"baseline_per_frame_ms", Round(baseline_per_frame_ms, 1000)},
                                {"ratio", Round(baseline_per_frame_ms / per_frame_ms, 10)}};
  std::cout << out.dump() << "\n";
  return kExitOk;
}

}  // namespace anchoring::cli
