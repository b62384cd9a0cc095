// The segmentation chain, with its default options, on the real organized
// clouds in ../shared/data: one test per file, and the mOSD target over all
// four mOSD scenes, and the stock-PCL baseline's score on them. Each test
// skips, saying so, when its file is absent.
//
// mOSD scoring (against each cloud's per-point `label` field: 0 invalid, 1-9
// table, object id = label / 10 for labels >= 20):
//   IoU(o)    = max over clusters c of |c ∩ o| / |c ∪ o|; c*(o) is that cluster;
//   over(o)   = share of o's points that fall in clusters other than c*(o);
//   under(o)  = share of c*(o)'s points that are not o's;
//   a cluster "matches no object" when fewer than half its points are any
//   object's. Every cluster of an mOSD scene is on the table (the clouds are
//   cropped to it), so the target is: no such cluster at all.
#include <gtest/gtest.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include <algorithm>
#include <cstring>
#include <iomanip>
#include <iostream>
#include <map>
#include <string>

#include "anchoring/perception/baseline.h"
#include "anchoring/perception/description.h"
#include "anchoring/perception/segmenter.h"
#include "anchoring/sensor/recorded_sources.h"
#include "anchoring/testing/data.h"

namespace anchoring::perception {
namespace {

constexpr double kMatchIou = 0.5;                // an object is found when some cluster has IoU >= this
constexpr double kMosdTargetFoundShare = 0.8;    // issue 4: >= 80% of all mOSD objects found
constexpr int kMosdObjectCount = 10;             // 2 + 3 + 2 + 3
constexpr int kBaselineMosdFound = 6;            // issue 4: the stock-PCL chain's 6 of 10
constexpr float kMugHeightM = 0.11f;             // SOURCES.md: the mug is ~0.11 m tall
constexpr float kMugHeightToleranceM = 0.02f;
constexpr int kMinStandingObjectPoints = 5000;   // the milk scene's three objects show 10k+ points each
constexpr double kBorderShare = 0.15;            // "at the image border": within 15% of the frame's size of an edge

Frame ReadFrame(const std::filesystem::path& path) {
  sensor::PcdSequenceSource source({path}, sensor::RecordedSourceOptions{});
  Status opened = source.Open();
  EXPECT_TRUE(opened.ok()) << opened;
  Result<Frame> frame = source.Next();
  EXPECT_TRUE(frame.ok()) << frame.status();
  return frame.ok() ? std::move(frame).value() : Frame{};
}

// The mOSD object of each pixel, numbered from 1 (0 for invalid and table points).
std::vector<int> ReadMosdObjects(const std::filesystem::path& path) {
  pcl::PCLPointCloud2 blob;
  pcl::PCDReader reader;
  EXPECT_GE(reader.read(path.string(), blob), 0);
  const pcl::PCLPointField* field = nullptr;
  for (const pcl::PCLPointField& f : blob.fields)
    if (f.name == "label") field = &f;
  EXPECT_NE(field, nullptr) << path << " has no label field";
  std::vector<int> objects(static_cast<std::size_t>(blob.width) * blob.height, 0);
  if (field == nullptr) return objects;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    std::uint32_t label;
    std::memcpy(&label, &blob.data[i * blob.point_step + field->offset], sizeof label);
    objects[i] = label >= 20 ? static_cast<int>(label / 10) - 1 : 0;  // labels 20-29: object 1
  }
  return objects;
}

struct ObjectScore {
  int object = 0, points = 0;
  double iou = 0, over = 0, under = 0;
};

struct SceneScore {
  std::vector<ObjectScore> objects;
  int unmatched_clusters = 0;
  int found() const {
    return static_cast<int>(std::count_if(objects.begin(), objects.end(), [](const ObjectScore& o) { return o.iou >= kMatchIou; }));
  }
};

SceneScore ScoreMosd(const Segmentation& s, const std::vector<int>& truth) {
  std::map<int, int> object_points;
  for (int o : truth)
    if (o != 0) ++object_points[o];
  // overlap[c][o]: points of cluster c in object o (o = 0: in none).
  std::vector<std::map<int, int>> overlap(s.clusters.size());
  for (std::size_t c = 0; c < s.clusters.size(); ++c)
    for (int i : s.clusters[c]) ++overlap[c][truth[i]];
  SceneScore score;
  for (const auto& [object, points] : object_points) {
    ObjectScore o{object, points};
    std::size_t best = s.clusters.size();
    for (std::size_t c = 0; c < s.clusters.size(); ++c) {
      const int common = overlap[c].count(object) ? overlap[c].at(object) : 0;
      const double iou = common / static_cast<double>(s.clusters[c].size() + points - common);
      if (iou > o.iou) o.iou = iou, best = c;
    }
    int elsewhere = 0;
    for (std::size_t c = 0; c < s.clusters.size(); ++c)
      if (c != best && overlap[c].count(object)) elsewhere += overlap[c].at(object);
    o.over = elsewhere / static_cast<double>(points);
    if (best < s.clusters.size())
      o.under = 1.0 - overlap[best].at(object) / static_cast<double>(s.clusters[best].size());
    score.objects.push_back(o);
  }
  for (std::size_t c = 0; c < s.clusters.size(); ++c) {
    const int in_none = overlap[c].count(0) ? overlap[c].at(0) : 0;
    if (2 * (static_cast<int>(s.clusters[c].size()) - in_none) < static_cast<int>(s.clusters[c].size()))
      ++score.unmatched_clusters;
  }
  return score;
}

void Print(const std::string& scene, const Segmentation& s, const SceneScore& score) {
  std::cout << std::fixed << std::setprecision(3) << scene << ": " << s.clusters.size() << " clusters, "
            << score.found() << "/" << score.objects.size() << " objects at IoU >= " << kMatchIou << ", "
            << score.unmatched_clusters << " clusters matching no object\n";
  for (const ObjectScore& o : score.objects)
    std::cout << "  object " << o.object << " (" << o.points << " points): IoU " << o.iou << ", over-segmentation "
              << o.over << ", under-segmentation " << o.under << "\n";
}

SceneScore SegmentAndScoreMosd(const std::filesystem::path& path, const std::string& name, bool baseline = false) {
  const Frame frame = ReadFrame(path);
  Result<Segmentation> s = baseline ? BaselineSegmenter(BaselineOptions{BaselineNormals::kAverage3dGradient}).Segment(frame)
                                    : Segmenter(SegmenterOptions{}).Segment(frame);
  EXPECT_TRUE(s.ok()) << s.status();
  if (!s.ok()) return {};
  EXPECT_TRUE(s->table.has_value()) << name;
  const SceneScore score = ScoreMosd(*s, ReadMosdObjects(path));
  Print(name, *s, score);
  return score;
}

// Per scene, what the scene needs: all its objects found, each by its own
// cluster, and no cluster matching nothing.
void ExpectSceneSegmented(const SceneScore& score, int objects) {
  EXPECT_EQ(static_cast<int>(score.objects.size()), objects);
  EXPECT_EQ(score.found(), objects);
  EXPECT_EQ(score.unmatched_clusters, 0);
}

// Two cereal boxes, one standing in front of the other.
TEST(RealCloudsTest, MosdTest3) {
  ANCHORING_SHARED_DATA_OR_SKIP(path, "pcd/mOSD/test3.pcd");
  ExpectSceneSegmented(SegmentAndScoreMosd(path, "mOSD test3"), 2);
}

// A box lying flat, a box standing on it, a box beside them touching both.
TEST(RealCloudsTest, MosdTest21) {
  ANCHORING_SHARED_DATA_OR_SKIP(path, "pcd/mOSD/test21.pcd");
  ExpectSceneSegmented(SegmentAndScoreMosd(path, "mOSD test21"), 3);
}

// A Pringles can lying on a flat box.
TEST(RealCloudsTest, MosdTest28) {
  ANCHORING_SHARED_DATA_OR_SKIP(path, "pcd/mOSD/test28.pcd");
  ExpectSceneSegmented(SegmentAndScoreMosd(path, "mOSD test28"), 2);
}

// A tall can standing, a cookie tin lying down, a can lying against the tin.
TEST(RealCloudsTest, MosdTest38) {
  ANCHORING_SHARED_DATA_OR_SKIP(path, "pcd/mOSD/test38.pcd");
  ExpectSceneSegmented(SegmentAndScoreMosd(path, "mOSD test38"), 3);
}

// Issue 4's target over the four scenes: IoU >= 0.5 for at least 80% of the
// 10 objects, and no cluster on the table that matches no object.
TEST(RealCloudsTest, MosdTargetOverAllFourScenes) {
  int objects = 0, found = 0, unmatched = 0, scenes = 0;
  for (const char* name : {"test3", "test21", "test28", "test38"}) {
    const std::string relative = std::string("pcd/mOSD/") + name + ".pcd";
    ANCHORING_SHARED_DATA_OR_SKIP(path, relative);
    const SceneScore score = SegmentAndScoreMosd(path, std::string("mOSD ") + name);
    objects += static_cast<int>(score.objects.size());
    found += score.found();
    unmatched += score.unmatched_clusters;
    ++scenes;
  }
  std::cout << "mOSD total: " << found << "/" << objects << " objects at IoU >= " << kMatchIou << ", " << unmatched
            << " clusters matching no object\n";
  EXPECT_EQ(objects, kMosdObjectCount);
  EXPECT_GE(found, kMosdTargetFoundShare * kMosdObjectCount);
  EXPECT_EQ(unmatched, 0);
}

// The baseline to beat (issue 4): stock PCL with its demo parameters and
// average-3D-gradient normals, at full resolution, finds 6 of the 10 mOSD
// objects (it merges the touching ones); printed for the record, and pinned
// so that a change of PCL or of the baseline shows.
TEST(RealCloudsTest, BaselineFindsSixOfTheTenMosdObjects) {
  int objects = 0, found = 0;
  for (const char* name : {"test3", "test21", "test28", "test38"}) {
    const std::string relative = std::string("pcd/mOSD/") + name + ".pcd";
    ANCHORING_SHARED_DATA_OR_SKIP(path, relative);
    const SceneScore score = SegmentAndScoreMosd(path, std::string("baseline, mOSD ") + name, /*baseline=*/true);
    objects += static_cast<int>(score.objects.size());
    found += score.found();
  }
  std::cout << "baseline mOSD total: " << found << "/" << objects << " objects at IoU >= " << kMatchIou << "\n";
  EXPECT_EQ(objects, kMosdObjectCount);
  EXPECT_EQ(found, kBaselineMosdFound);
}

// The stereo mug scene: the mug, handle and all, is one object, and there is
// no other object on the table.
TEST(RealCloudsTest, MugSceneGivesTheMugAlone) {
  ANCHORING_SHARED_DATA_OR_SKIP(path, "pcd/table_scene_mug_stereo_textured.pcd");
  const Frame frame = ReadFrame(path);
  Result<Segmentation> s = Segmenter(SegmenterOptions{}).Segment(frame);
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_TRUE(s->table.has_value());
  const std::vector<Percept> percepts = Describe(frame, *s);
  for (const Percept& p : percepts)
    std::cout << "mug scene: cluster of " << p.point_count << " points at " << p.position.transpose() << ", box "
              << p.box.extents.transpose() << "\n";
  ASSERT_EQ(s->clusters.size(), 1u);
  EXPECT_NEAR(percepts[0].box.extents.z(), kMugHeightM, kMugHeightToleranceM);
  // SOURCES.md's mug cluster is ~14.8k px; the handle is a sixth of it.
  EXPECT_GT(percepts[0].point_count, 13'000);
}

// The Kinect carpet scene: the detergent bottle, the milk carton and the
// Clorox bottle, one cluster each (the Clorox's handle included); any other
// cluster lies at the image border (chair wheels at the top edge).
TEST(RealCloudsTest, MilkSceneGivesItsThreeStandingObjects) {
  ANCHORING_SHARED_DATA_OR_SKIP(path, "pcd/milk_cartoon_all_small_clorox.pcd");
  const Frame frame = ReadFrame(path);
  Result<Segmentation> s = Segmenter(SegmenterOptions{}).Segment(frame);
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_TRUE(s->table.has_value());
  const std::vector<Percept> percepts = Describe(frame, *s);
  int standing = 0;
  for (std::size_t k = 0; k < s->clusters.size(); ++k) {
    int u0 = frame.width, u1 = -1, v0 = frame.height, v1 = -1;
    for (int i : s->clusters[k]) {
      u0 = std::min(u0, i % frame.width), u1 = std::max(u1, i % frame.width);
      v0 = std::min(v0, i / frame.width), v1 = std::max(v1, i / frame.width);
    }
    // Entirely within the band along one edge of the image.
    const bool at_border = u1 < kBorderShare * frame.width || v1 < kBorderShare * frame.height ||
                           u0 > (1 - kBorderShare) * frame.width || v0 > (1 - kBorderShare) * frame.height;
    const Percept& p = percepts[k];
    std::cout << "milk scene: cluster of " << p.point_count << " points, height " << p.box.extents.z()
              << " m, pixels " << u0 << ".." << u1 << " x " << v0 << ".." << v1 << (at_border ? " (at the border)" : "")
              << "\n";
    if (p.point_count >= kMinStandingObjectPoints) {
      ++standing;
      EXPECT_FALSE(at_border);
    } else {
      EXPECT_TRUE(at_border) << "a small cluster away from the border";
    }
  }
  EXPECT_EQ(standing, 3);
}

}  // namespace
}  // namespace anchoring::perception
