// The action data set (issue 6): a simulated scenario through the whole
// pipeline gives one episode of its two anchors, in the table frame, that a
// file keeps exactly; malformed files are refused with a reason.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "anchoring/pipeline/action_dataset.h"

namespace anchoring::pipeline {
namespace {

TEST(ActionDatasetTest, APourScenarioGivesTheBottleAndTheMugInTheTableFrame) {
  ActionDatasetOptions options;
  options.counts = {{"pour", 1}};
  options.max_attempts_per_episode = 1;
  int reported = 0;
  options.on_scenario = [&](int, int, const std::string& name, std::uint64_t seed, bool) {
    ++reported;
    EXPECT_EQ(name, "pour");
    EXPECT_EQ(seed, 1u);
  };
  Result<std::vector<ActionEpisode>> episodes = BuildActionDataset(options);
  ASSERT_TRUE(episodes.ok()) << episodes.status();
  EXPECT_EQ(reported, 1);
  ASSERT_EQ(episodes->size(), 1u);
  const ActionEpisode& e = episodes->front();
  EXPECT_EQ(e.action, "pour");
  EXPECT_NE(e.anchor_a, e.anchor_b);
  const learning::Trajectory& tr = e.trajectory;
  ASSERT_GT(tr.t.size(), 60u);  // more than 2 s of action at 30 Hz
  // Table frame: both objects stand on the table (z up, metres), the poured
  // one is lifted during the action, the other stays within a few cm.
  float a_top = -1, b_moved = 0;
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    EXPECT_GT(tr.a[k].z(), 0.0f);
    EXPECT_LT(tr.a[k].z(), 0.6f);
    a_top = std::max(a_top, tr.a[k].z() - tr.a[0].z());
    b_moved = std::max(b_moved, (tr.b[k] - tr.b[0]).norm());
  }
  EXPECT_GT(a_top, 0.05f) << "the poured object is lifted";
  EXPECT_LT(b_moved, 0.05f) << "the receiving object stays";

  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("anchord-dataset-test-" + std::to_string(std::random_device{}()) + ".json");
  ASSERT_TRUE(SaveActionDataset(*episodes, path).ok());
  Result<std::vector<ActionEpisode>> loaded = LoadActionDataset(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  ASSERT_EQ(loaded->size(), 1u);
  EXPECT_EQ(loaded->front().anchor_a, e.anchor_a);
  EXPECT_EQ(loaded->front().trajectory.t, tr.t);
  EXPECT_EQ(loaded->front().trajectory.a, tr.a);
  std::ofstream(path) << R"({"format": "anchord-action-dataset", "version": 1, "episodes": [{"scenario": "pour"}]})";
  EXPECT_EQ(LoadActionDataset(path).status().code(), StatusCode::kDataLoss);
  std::filesystem::remove(path);
  EXPECT_EQ(LoadActionDataset(path).status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace anchoring::pipeline
