#include "anchoring/sim/truth_json.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "anchoring/core/ground_truth.h"
#include "anchoring/sensor/recorded_sources.h"
#include "anchoring/sim/record.h"
#include "anchoring/sim/sim_source.h"

namespace anchoring::sim {
namespace {

namespace fs = std::filesystem;

constexpr double kIntrinsicsTolerance = 0.5;  // px: PcdSequenceSource's least-squares fit of fx, cx

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("anchord_sim_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

MaskRle FromJson(const nlohmann::json& j) {
  MaskRle mask;
  mask.box = ImageBox{j["box"][0], j["box"][1], j["box"][2], j["box"][3]};
  mask.counts = j["counts"].get<std::vector<int>>();
  return mask;
}

// Run lengths start outside the mask, fill the mask's box, and decode back
// to the same pixels; an absent label is the empty mask.
TEST(TruthJsonTest, MasksRoundTripThroughRunLengths) {
  const int w = 5, h = 4;
  std::vector<std::uint16_t> labels = {0, 0, 0, 0, 0,  //
                                       0, 3, 3, 0, 7,  //
                                       0, 0, 3, 3, 7,  //
                                       0, 0, 0, 0, 0};
  const MaskRle three = EncodeMask(labels, w, h, 3);
  EXPECT_EQ(three.box.x, 1);
  EXPECT_EQ(three.box.y, 1);
  EXPECT_EQ(three.box.width, 3);
  EXPECT_EQ(three.box.height, 2);
  EXPECT_EQ(three.counts, (std::vector<int>{0, 2, 2, 2}));  // rows "33." and ".33" inside the box
  const std::vector<std::uint8_t> decoded = DecodeMask(three, w, h);
  for (std::size_t i = 0; i < labels.size(); ++i) EXPECT_EQ(decoded[i], labels[i] == 3 ? 1 : 0) << i;
  const MaskRle seven = EncodeMask(labels, w, h, 7);
  EXPECT_EQ(seven.counts, (std::vector<int>{0, 2}));
  const MaskRle none = EncodeMask(labels, w, h, 9);
  EXPECT_TRUE(none.counts.empty());
  EXPECT_EQ(none.box.width, 0);
  EXPECT_EQ(DecodeMask(none, w, h), std::vector<std::uint8_t>(labels.size(), 0));
  MaskRle broken = three;
  broken.counts.push_back(1);
  EXPECT_THROW(DecodeMask(broken, w, h), ProgrammerError);
}

// `anchord simulate` in a function: PCD frames that PcdSequenceSource reads
// back as the rendered frames, and a truth.json whose masks decode to the
// rendered labels and whose header names the scenario.
TEST(TruthJsonTest, WriteScenarioRecordsFramesAndTruth) {
  const fs::path dir = TempDir("record");
  RecordOptions options;
  options.scenario = "grate";
  options.seed = 3;
  options.out_dir = dir;
  options.max_frames = 3;
  // A stale frame from a longer earlier run must go.
  fs::create_directories(dir);
  std::ofstream(dir / "frame_000009.pcd") << "stale";
  const Result<RecordSummary> summary = WriteScenario(options);
  ASSERT_TRUE(summary.ok()) << summary.status();
  EXPECT_EQ(summary->frames, 3);
  EXPECT_FALSE(fs::exists(dir / "frame_000009.pcd"));

  const Scenario scenario = Scenario::Make("grate", 3).value();
  Renderer renderer;
  sensor::PcdSequenceSource pcd({dir}, sensor::RecordedSourceOptions{});
  ASSERT_TRUE(pcd.Open().ok());
  ASSERT_EQ(pcd.frame_count(), 3u);
  std::ifstream in(summary->truth_path);
  const nlohmann::json truth = nlohmann::json::parse(in);
  EXPECT_EQ(truth["format"], "anchord-sim-truth/1");
  EXPECT_EQ(truth["scenario"], "grate");
  EXPECT_EQ(truth["seed"], 3);
  EXPECT_EQ(truth["action"], "grate");
  EXPECT_EQ(truth["objects_of_interest"], nlohmann::json::array({1, 2}));
  EXPECT_NEAR(truth["action_window"]["start"].get<double>(), scenario.action_window().start, 1e-6);
  EXPECT_EQ(truth["frame_count"], 3);
  EXPECT_EQ(truth["camera"]["fx"], 525.0);
  ASSERT_EQ(truth["objects"].size(), scenario.objects().size());
  EXPECT_EQ(truth["objects"][0]["category"], "cheese");

  for (int k = 0; k < 3; ++k) {
    SCOPED_TRACE(k);
    const Frame rendered = RenderScenarioFrame(scenario, k, 30.0, renderer);
    const Frame read = pcd.Next().value();
    ASSERT_EQ(read.width, 640);
    ASSERT_EQ(read.height, 480);
    for (std::size_t i = 0; i < read.pixel_count(); i += 7) {
      const Eigen::Vector3f &a = rendered.points[i], &b = read.points[i];
      ASSERT_EQ(std::isfinite(a.z()), std::isfinite(b.z())) << i;
      if (std::isfinite(a.z())) {
        ASSERT_EQ(a, b) << i;
      }
      ASSERT_EQ(rendered.colors[i], read.colors[i]) << i;
    }
    EXPECT_NEAR(read.intrinsics.fx, 525.0, kIntrinsicsTolerance);
    EXPECT_NEAR(read.intrinsics.cx, 319.5, kIntrinsicsTolerance);

    const nlohmann::json& frame = truth["frames"][k];
    EXPECT_EQ(frame["sequence"], k);
    EXPECT_EQ(frame["file"], FrameFileName(k));
    EXPECT_NEAR(frame["stamp"].get<double>(), k / 30.0, 1e-6);
    for (const nlohmann::json& object : frame["objects"]) {
      const int id = object["id"];
      const std::vector<std::uint8_t> mask = DecodeMask(FromJson(object["mask"]), 640, 480);
      int pixels = 0;
      for (std::size_t i = 0; i < mask.size(); ++i) {
        ASSERT_EQ(mask[i] == 1, rendered.truth->labels[i] == id) << "object " << id << " pixel " << i;
        pixels += mask[i];
      }
      EXPECT_EQ(object["visible_pixels"], pixels);
      EXPECT_EQ(object["position_table"].size(), 3u);
      EXPECT_EQ(object["orientation_table"].size(), 4u);
    }
    EXPECT_GE(frame["occluder"]["visible_pixels"].get<int>(), 0);
  }
  fs::remove_all(dir);
}

// Bad requests fail before anything is written: an unknown scenario or zero
// frames are invalid arguments (naming the field), an impossible directory a
// failed precondition.
TEST(TruthJsonTest, WriteScenarioRejectsBadRequests) {
  RecordOptions options;
  options.scenario = "boil";
  options.out_dir = TempDir("bad");
  EXPECT_EQ(WriteScenario(options).status().code(), StatusCode::kInvalidArgument);
  options.scenario = "put";
  options.max_frames = 0;
  const Status zero = WriteScenario(options).status();
  EXPECT_EQ(zero.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(zero.details().at("field"), "frames");
  // A directory that cannot exist: below a regular file.
  const fs::path file = TempDir("file");
  std::ofstream(file) << "x";
  options.max_frames = 1;
  options.out_dir = file / "frames";
  EXPECT_EQ(WriteScenario(options).status().code(), StatusCode::kFailedPrecondition);
  fs::remove(file);
}

}  // namespace
}  // namespace anchoring::sim
