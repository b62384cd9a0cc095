// The Perceiver on synthetic tables (no classifier): how tracks and clusters
// are associated.
#include "anchoring/perception/perceiver.h"

#include <gtest/gtest.h>

#include <vector>

#include "synthetic_table.h"

namespace anchoring::perception {
namespace {

using testing::SyntheticBox;
using testing::SyntheticTable;

// Issue 4, 2026-12-24: a track whose footprint lies on a piece of its object
// too small to be a cluster (the handle of a spoon between a bowl's rim and
// the hand) is not in "no cluster" the way a track that slid onto the bare
// table is: it keeps its object however long that lasts. Here a board
// floating above the segmenter's height band (no object, no cluster) hides
// all but a strip of a box: the strip is under min_cluster_points, yet more
// than the filter's visible floor of the box's model.
TEST(PerceiverTest, KeepsATrackOnAPieceOfItsObjectTooSmallToBeACluster) {
  PerceiverOptions options;
  SyntheticTable scene;
  SyntheticBox box;
  box.center = Eigen::Vector2f(0.0f, 0.8f);
  box.size = Eigen::Vector3f(0.06f, 0.06f, 0.06f);
  scene.boxes = {box};
  std::vector<int> labels;
  const Frame whole = scene.Render(&labels);
  const std::size_t box_pixels = testing::PixelsOf(labels, 1).size();

  // The board: level, above max_height_above_table_m, placed so that only a
  // strip of the box shows beyond its edge.
  SyntheticBox board;
  board.size = Eigen::Vector3f(0.5f, 0.3f, 0.01f);
  board.base = options.segmenter.max_height_above_table_m + 0.05f;
  board.colour = Rgb8{60, 160, 60};
  SyntheticTable hidden = scene;
  std::size_t strip = 0;
  for (float y = 0.45f; y > 0.15f; y -= 0.001f) {
    board.center = Eigen::Vector2f(0.0f, y);
    hidden.boxes = {box, board};
    hidden.Render(&labels);
    strip = testing::PixelsOf(labels, 1).size();
    if (strip < static_cast<std::size_t>(options.segmenter.min_cluster_points) * 9 / 10) break;
  }
  const Frame covered = hidden.Render(&labels);
  ASSERT_LT(strip, static_cast<std::size_t>(options.segmenter.min_cluster_points));
  ASSERT_GT(strip, box_pixels / 4) << "the strip shows too little of the box for its filter to weigh it";

  Perceiver perceiver(options, nullptr);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(perceiver.Perceive(whole).ok());
  ASSERT_EQ(perceiver.tracks().size(), 1u);
  const TrackId id = perceiver.tracks()[0].id;
  const Eigen::Vector3f where = perceiver.tracks()[0].position;
  for (int i = 0; i < 3 * options.max_unclaimed_frames; ++i) {
    Result<PerceptSet> set = perceiver.Perceive(covered);
    ASSERT_TRUE(set.ok()) << set.status();
    ASSERT_EQ(perceiver.tracks().size(), 1u) << "frame " << i << " under the board";
    EXPECT_EQ(perceiver.tracks()[0].id, id);
    EXPECT_GE(perceiver.tracks()[0].visible, options.tracker.min_visible_fraction);
  }
  EXPECT_LT((perceiver.tracks()[0].position - where).norm(), 0.01f) << "the box did not move";
}

// A new scene (Frame::new_scene: the simulator's next scenario, a recording
// played again) drops every track. Found in the daemon's playlist
// (2026-12-24): the last scenario's spoon and bowl tracks held on to the next
// one's cutting board, of the same wood, and gave spoon and bowl percepts on
// it for the whole scenario. Here a wooden stick's track is followed, then
// the scene is a board of the same wood where the stick lay.
TEST(PerceiverTest, ANewSceneDropsTheTracksOfTheLastOne) {
  const auto one_box = [](Eigen::Vector2f center, Eigen::Vector3f size, Rgb8 colour) {
    SyntheticTable scene;
    scene.boxes.emplace_back();
    scene.boxes[0].center = center;
    scene.boxes[0].size = size;
    scene.boxes[0].colour = colour;
    return scene;
  };
  const SyntheticTable stick_scene = one_box({0.0f, 0.8f}, {0.2f, 0.04f, 0.03f}, Rgb8{170, 120, 70});
  const SyntheticTable board_scene = one_box({0.06f, 0.78f}, {0.36f, 0.24f, 0.02f}, Rgb8{180, 128, 76});
  std::vector<int> labels;
  const Frame sticks = stick_scene.Render();
  Frame boards = board_scene.Render(&labels);
  const std::vector<int> board_pixels = testing::PixelsOf(labels, 1);
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  for (int p : board_pixels) centroid += boards.points[p];
  centroid /= static_cast<float>(board_pixels.size());

  Perceiver perceiver(PerceiverOptions{}, nullptr);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(perceiver.Perceive(sticks).ok());
  ASSERT_EQ(perceiver.tracks().size(), 1u);
  const TrackId stick_track = perceiver.tracks()[0].id;
  for (int i = 0; i < 10; ++i) {
    boards.new_scene = i == 0;
    boards.sequence = 5 + i;
    Result<PerceptSet> set = perceiver.Perceive(boards);
    ASSERT_TRUE(set.ok()) << set.status();
    EXPECT_EQ(set->new_scene, i == 0);
    ASSERT_EQ(set->percepts.size(), 1u) << "frame " << i << " of the board: the board alone";
    const Percept& p = set->percepts[0];
    EXPECT_NE(p.track, std::optional<TrackId>(stick_track)) << "frame " << i;
    EXPECT_LT((p.position - centroid).norm(), 0.01f) << "frame " << i << ": the board's own centroid";
    for (const TrackState& s : perceiver.tracks()) EXPECT_NE(s.id, stick_track) << "frame " << i;
  }
}

}  // namespace
}  // namespace anchoring::perception
