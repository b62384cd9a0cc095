// The Perceiver on synthetic tables (no classifier): how tracks and clusters
// are associated.
#include "anchoring/perception/perceiver.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <optional>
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

// A track re-learns its model from its own cluster only when that cluster is
// its object alone (issue 4, 2026-12-25). In the stir scenes the fist merged
// into the spoon's cluster while the rest of the arm lay in a cluster of its
// own: the hand's track did not claim the spoon's cluster, the spoon's track
// re-learnt from spoon and fist, and drifted off the spoon. Here a box slides
// along the end of a bar (the fist) that is cut off from the rest of the bar
// (the arm): the bar's track, learnt on the whole bar, explains that end, so
// the box's track does not re-learn from box and end, and stays on the box.
// With the rule off (refresh_foreign_max 1) it does, and its estimate moves
// towards the end: both halves are asserted, so that the scene still shows
// what the rule prevents.
TEST(PerceiverTest, DoesNotReLearnATrackFromAClusterThatHoldsAnotherTracksObject) {
  constexpr float kBox = 0.045f, kSpeed = 0.004f, kEndLeft = 0.05f;
  constexpr int kJointFrames = 3, kFrames = 40;
  // The bar, left to right: its end, a joint (gone after kJointFrames, which
  // cuts the end off) and the rest; the box's right face against the end's
  // left, sliding towards the camera from 2 cm behind the bar (fast enough
  // not to be held still). The bar stands still: its track is held, and
  // keeps the model learnt with the end. (An arm's track that re-learnt from
  // the rest alone would no longer explain the end; README, Known gaps.)
  const auto box_y = [&](int k) { return 0.8f + 0.02f + kBox / 2 + 0.02f - kSpeed * static_cast<float>(k); };
  const auto in_contact = [&](int k) { return std::abs(box_y(k) - 0.8f) < 0.02f + kBox / 2; };
  const auto scene_at = [&](int k) {
    SyntheticTable scene;
    SyntheticBox box, end, joint, rest;
    const float y = box_y(k);
    box.center = Eigen::Vector2f(kEndLeft - kBox / 2, y);
    box.size = Eigen::Vector3f(kBox, kBox, kBox);
    for (SyntheticBox* b : {&end, &joint, &rest}) b->colour = Rgb8{210, 160, 130};
    end.size = joint.size = Eigen::Vector3f(0.02f, 0.04f, 0.05f);
    rest.size = Eigen::Vector3f(0.2f, 0.04f, 0.05f);
    end.center = Eigen::Vector2f(kEndLeft + 0.01f, 0.8f);
    joint.center = Eigen::Vector2f(kEndLeft + 0.03f, 0.8f);
    rest.center = Eigen::Vector2f(kEndLeft + 0.14f, 0.8f);
    scene.boxes = {box, end, rest};
    if (k < kJointFrames) scene.boxes.push_back(joint);
    return scene;
  };
  for (const bool rule : {true, false}) {
    PerceiverOptions options;
    if (!rule) options.refresh_foreign_max = 1.0f;
    const float foreign_max = options.refresh_foreign_max;
    Perceiver perceiver(options, nullptr);
    std::optional<TrackId> box_track;
    std::uint64_t generation = 0;
    int relearnt_in_contact = 0, contact_frames = 0;
    float worst = 0;
    for (int k = 0; k < kFrames; ++k) {
      contact_frames += in_contact(k);
      std::vector<int> labels;
      Frame frame = scene_at(k).Render(&labels);
      frame.sequence = static_cast<std::uint64_t>(k);
      ASSERT_TRUE(perceiver.Perceive(frame).ok());
      const std::vector<int> box_pixels = testing::PixelsOf(labels, 1);
      ASSERT_FALSE(box_pixels.empty()) << "frame " << k;
      Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
      for (int p : box_pixels) centroid += frame.points[p];
      centroid /= static_cast<float>(box_pixels.size());
      const std::vector<TrackState> tracks = perceiver.tracks();
      if (!box_track) {
        for (const TrackState& s : tracks)
          if ((s.position - centroid).norm() < 0.01f) box_track = s.id, generation = s.model_generation;
        ASSERT_TRUE(box_track) << "frame " << k << ": no track on the box";
        continue;
      }
      const auto it = std::find_if(tracks.begin(), tracks.end(), [&](const TrackState& s) { return s.id == *box_track; });
      ASSERT_NE(it, tracks.end()) << "frame " << k << ": the box's track ended";
      if (it->model_generation != generation) {
        generation = it->model_generation;
        std::cout << "refresh_foreign_max " << foreign_max << ", frame " << k << ": re-learnt"
                  << (in_contact(k) ? ", the box against the bar's end\n" : "\n");
        relearnt_in_contact += in_contact(k);
      }
      if (in_contact(k)) worst = std::max(worst, (it->position - centroid).norm());
    }
    ASSERT_GT(contact_frames, options.refresh_every_frames) << "the box is not against the end long enough";
    std::cout << "refresh_foreign_max " << foreign_max << ": against the end, the box's track at most " << worst * 1000
              << " mm off its centroid\n";
    if (rule) {
      EXPECT_EQ(relearnt_in_contact, 0);
      EXPECT_LT(worst, 0.008f);
    } else {
      EXPECT_GT(relearnt_in_contact, 0);
      EXPECT_GT(worst, 0.01f);
    }
  }
}

}  // namespace
}  // namespace anchoring::perception
