// Perception against the simulator's ground truth (issue 4):
//  - segmentation finds every object that is at least 30% visible and not
//    touching another one (recall >= 0.95), with a median centroid error
//    <= 1 cm (against the centroid of the object's truly visible points);
//  - the tracker keeps the manipulated objects through contact (the spoon in
//    the bowl, the knife in the lemon) and the hand's occlusions, with a
//    median displacement error <= 1.5 cm, and never loses them: asserted
//    for the lemon and the bowl on seeds 1-3. The tool the hand carries is
//    not kept on every seed (the disabled tests at the end; README.md,
//    Known gaps).
#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <map>
#include <set>

#include "anchoring/core/ground_truth.h"
#include "anchoring/perception/description.h"
#include "anchoring/perception/builtin_classifier.h"
#include "anchoring/perception/perceiver.h"
#include "anchoring/pipeline/classifier_training.h"
#include "anchoring/pipeline/evaluation.h"
#include "anchoring/pipeline/tracking_evaluation.h"
#include "anchoring/sim/scenario.h"
#include "anchoring/sim/scene.h"
#include "anchoring/sim/sim_source.h"

namespace anchoring {
namespace {

constexpr double kMinRecall = 0.95;
constexpr double kMaxMedianCentroidErrorM = 0.01;
constexpr float kTouchDepthM = 0.03f;

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Whether the object's mask borders another object's (or the hand's; only
// `other`'s, if given) at a similar depth: then they touch, and segmentation
// may rightly merge them.
bool Touches(const Frame& f, int id, int other = 0) {
  const auto& labels = f.truth->labels;
  for (int v = 1; v + 1 < f.height; ++v)
    for (int u = 1; u + 1 < f.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * f.width + u;
      if (labels[i] != id || !std::isfinite(f.points[i].z())) continue;
      for (int d : {-1, 1, -f.width, f.width}) {
        const std::size_t j = i + d;
        if (labels[j] != 0 && labels[j] != id && (other == 0 || labels[j] == other) && std::isfinite(f.points[j].z()) &&
            std::abs(f.points[j].z() - f.points[i].z()) < kTouchDepthM)
          return true;
      }
    }
  return false;
}

// The pixels of object `id` that have depth (a glass bottle's middle has none).
int PixelsWithDepth(const Frame& f, int id) {
  int n = 0;
  for (std::size_t i = 0; i < f.points.size(); ++i) n += f.truth->labels[i] == id && std::isfinite(f.points[i].z());
  return n;
}

// IoU of a cluster against object `id`'s pixels with depth (`with_depth`,
// PixelsWithDepth).
double IouWithDepth(const Frame& f, const std::vector<int>& cluster, int id, int with_depth) {
  int inter = 0;
  for (int p : cluster) inter += f.truth->labels[p] == id;
  return static_cast<double>(inter) / (cluster.size() + with_depth - inter);
}

struct SegmentationScore {
  double recall = 0;
  double median_centroid_error_m = 0;
};

// Segments 20 frames of each scenario (5 objects each) and scores them.
SegmentationScore ScoreSegmentation() {
  perception::Segmenter segmenter(perception::SegmenterOptions{});
  sim::Renderer renderer;
  sim::ScenarioOptions options;
  options.distractors = 3;  // 5 objects
  int eligible = 0, found = 0;
  std::vector<double> errors;
  for (const std::string& name : sim::ScenarioNames()) {
    Result<sim::Scenario> scenario = sim::Scenario::Make(name, 11, options);
    EXPECT_TRUE(scenario.ok()) << scenario.status();
    if (!scenario.ok()) return {};
    const int frames = scenario->FrameCount(30.0);
    for (int k = 0; k < 20; ++k) {
      const Frame f = sim::RenderScenarioFrame(*scenario, k * frames / 20, 30.0, renderer);
      Result<perception::Segmentation> seg = segmenter.Segment(f);
      EXPECT_TRUE(seg.ok()) << seg.status();
      if (!seg.ok()) return {};
      const std::vector<Percept> percepts = perception::Describe(f, *seg);
      for (const ObjectTruth& o : f.truth->objects) {
        if (o.projected_pixels == 0 || o.visible_pixels < 0.3 * o.projected_pixels || Touches(f, o.object_id)) continue;
        ++eligible;
        // The cluster with the best IoU against the object's visible mask,
        // counting only pixels with depth.
        const int with_depth = PixelsWithDepth(f, o.object_id);
        double best_iou = 0;
        std::size_t best = 0;
        for (std::size_t c = 0; c < seg->clusters.size(); ++c) {
          const double iou = IouWithDepth(f, seg->clusters[c], o.object_id, with_depth);
          if (iou > best_iou) {
            best_iou = iou;
            best = c;
          }
        }
        if (best_iou < 0.5) {
          std::map<int, int> parts;
          if (best_iou > 0)
            for (int p : seg->clusters[best]) ++parts[f.truth->labels[p]];
          std::cout << name << " frame " << k << ": missed " << o.category << " (" << with_depth << " px with depth, best IoU "
                    << best_iou << ", that cluster:";
          for (const auto& [label, n] : parts) std::cout << " " << label << "x" << n;
          std::cout << ")\n";
          continue;
        }
        ++found;
        if (auto truth = pipeline::VisibleCentroid(f, o.object_id)) errors.push_back((percepts[best].position - *truth).norm());
      }
    }
  }
  const double recall = static_cast<double>(found) / eligible;
  std::cout << "eligible objects " << eligible << ", found " << found << ", recall " << recall
            << ", median centroid error " << Median(errors) * 1000 << " mm\n";
  return {recall, Median(errors)};
}

TEST(PerceptionSimTest, SegmentedCentroidsAreWithinACentimetre) {
  EXPECT_LE(ScoreSegmentation().median_centroid_error_m, kMaxMedianCentroidErrorM);
}

TEST(PerceptionSimTest, SegmentationFindsVisibleSeparateObjects) {
  EXPECT_GE(ScoreSegmentation().recall, kMinRecall);
}

// The slice scene's knife lying with its tip against the cutting board, in the
// first frame of seeds 10, 12 and 24 (issue 4, 2026-12-25): touching at a
// point, where no edge shows, the knife is its own cluster (the refiner's
// side-by-side rule, SegmenterOptions::side_by_side_border), and with the
// rule off it is merged into the board's.
TEST(PerceptionSimTest, AKnifeAgainstTheCuttingBoardIsAnObjectOfItsOwn) {
  constexpr int kKnife = 1, kBoard = 3;  // the slice scene's ids
  constexpr double kMinKnifeIou = 0.5, kMinBoardIou = 0.9;
  sim::Renderer renderer;
  for (const int seed : {10, 12, 24}) {
    Result<sim::Scenario> scenario = sim::Scenario::Make("slice", seed);
    ASSERT_TRUE(scenario.ok()) << scenario.status();
    const Frame f = sim::RenderScenarioFrame(*scenario, 0, 30.0, renderer);
    ASSERT_TRUE(Touches(f, kKnife, kBoard)) << "seed " << seed;
    for (const bool rule : {true, false}) {
      SCOPED_TRACE("seed " + std::to_string(seed) + (rule ? ", the rule on" : ", the rule off"));
      perception::SegmenterOptions o;
      if (!rule) o.side_by_side_border = 0;
      Result<perception::Segmentation> seg = perception::Segmenter(o).Segment(f);
      ASSERT_TRUE(seg.ok()) << seg.status();
      // Each object's cluster: the one that holds most of its pixels.
      auto cluster_of = [&](int id) {
        std::size_t best = seg->clusters.size();
        int most = 0;
        for (std::size_t c = 0; c < seg->clusters.size(); ++c) {
          const int n = static_cast<int>(std::count_if(seg->clusters[c].begin(), seg->clusters[c].end(),
                                                       [&](int p) { return f.truth->labels[p] == id; }));
          if (n > most) most = n, best = c;
        }
        return best;
      };
      const std::size_t knife = cluster_of(kKnife), board = cluster_of(kBoard);
      ASSERT_LT(knife, seg->clusters.size());
      ASSERT_LT(board, seg->clusters.size());
      if (!rule) {
        EXPECT_EQ(knife, board);
        continue;
      }
      ASSERT_NE(knife, board);
      EXPECT_GE(IouWithDepth(f, seg->clusters[knife], kKnife, PixelsWithDepth(f, kKnife)), kMinKnifeIou);
      // The board is not cut up either.
      EXPECT_GE(IouWithDepth(f, seg->clusters[board], kBoard, PixelsWithDepth(f, kBoard)), kMinBoardIou);
    }
  }
}

// The tracker through contact (pipeline::EvaluateTracking, which says how it
// scores): an object is kept by the track that first lay on it when that
// track is never lost and drifts <= 1.5 cm (median). The Perceiver runs as in the
// daemon, with the built-in classifier (trained here on simulated
// scenarios, as many as each test says): a track that loses its object is found again by category.
// `anchord evaluate tracking` runs the same over several seeds.
std::shared_ptr<const perception::Classifier> BuiltinClassifier(int scenarios) {
  pipeline::ClassifierDataOptions options;
  options.scenarios = scenarios;
  Result<pipeline::ClassifierData> data = pipeline::SimulatedClassifierData(options);
  EXPECT_TRUE(data.ok()) << data.status();
  if (!data.ok()) return nullptr;
  Result<perception::BuiltinModel> model = perception::TrainBuiltinModel(data->samples, data->categories, {}, nullptr);
  EXPECT_TRUE(model.ok()) << model.status();
  if (!model.ok()) return nullptr;
  return std::make_shared<perception::BuiltinClassifier>(std::move(model).value());
}

// Runs `scenario` on `seeds` and checks each object of interest whose
// category is in `kept` (each on its own: a well-tracked bowl must not hide a
// lost spoon); the others are only required to have been tracked. The
// filters draw with `tracker_seed` (TrackerOptions::seed; 1, the default, is
// the daemon's): a track kept under one draw only is kept by luck.
void TrackThrough(const std::string& scenario, const std::vector<std::uint64_t>& seeds,
                  const std::set<std::string>& kept, int classifier_scenarios, std::uint64_t tracker_seed = 1) {
  pipeline::TrackingEvaluationOptions options;
  options.scenario = scenario;
  options.classifier = BuiltinClassifier(classifier_scenarios);
  options.perceiver.tracker.seed = tracker_seed;
  ASSERT_NE(options.classifier, nullptr);
  for (std::uint64_t seed : seeds) {
    options.seed = seed;
    Result<pipeline::TrackingEvaluation> evaluation = pipeline::EvaluateTracking(options);
    ASSERT_TRUE(evaluation.ok()) << evaluation.status();
    for (const pipeline::TrackedObject& o : evaluation->objects) {
      const std::string name = scenario + " seed " + std::to_string(seed) + " (filters' draw " +
                               std::to_string(tracker_seed) + "), " + o.category;
      ASSERT_TRUE(o.tracked) << name << " was never tracked";
      ASSERT_GT(o.scored_frames, 0) << name;
      std::cout << name << ": " << o.frames << " frames, median track error " << o.median_error_m * 1000
                << " mm, max " << o.max_error_m * 1000 << " mm, frames lost " << o.lost_frames
                << " (re-learnt off the object " << o.relearnt_off_frames << "); drifted on the object "
                << o.drifted.on_object << ", on the hand " << o.drifted.on_hand << ", elsewhere " << o.drifted.on_other
                << ", unseen " << o.drifted.unseen << "; of those, the estimate fits better than the truth "
                << o.drifted.estimate_fits_better << "\n";
      // Every drifted frame is counted once: with the median over the
      // threshold, at least the upper half of the scored frames drifted.
      EXPECT_EQ(o.median_error_m > pipeline::kKeptMedianDriftM,
                o.drifted.total() >= o.scored_frames - o.scored_frames / 2)
          << name << ": " << o.drifted.total() << " drifted of " << o.scored_frames;
      if (o.onset)
        std::cout << "  first lost at frame " << o.onset->frame << " (" << o.onset->how << "), "
                  << o.onset->visible_fraction * 100 << "% of it showing, " << o.onset->no_depth_fraction * 100
                  << "% of that without depth, held just before: " << o.onset->held_before
                  << ", the estimate fitting better than the truth: " << o.onset->estimate_fits_better << "\n";
      // A frame lost is a loss (pipeline::FirstLoss).
      EXPECT_TRUE(o.lost_frames == 0 || o.onset.has_value()) << name;
      if (!kept.count(o.category)) continue;
      EXPECT_EQ(o.lost_frames, 0) << name;
      EXPECT_LE(o.median_error_m, pipeline::kKeptMedianDriftM) << name;
    }
  }
}

const std::vector<std::uint64_t> kContactSeeds = {1, 2, 3};

// The lemon keeps its track while the knife cuts it, where segmentation
// merges it with the knife and the hand (issue 4, 2026-12-15, `anchord
// evaluate tracking --scenarios 20`: 19 of 20 lemons over seeds 1-20).
TEST(PerceptionSimTest, KeepsTheLemonWhileTheKnifeCutsIt) { TrackThrough("slice", kContactSeeds, {"lemon"}, 15); }

// The bowl keeps its track while the spoon stirs in it and the hand reaches
// over it (issue 4, 2026-12-18, `anchord evaluate tracking --scenarios 20`:
// 20 of 20 bowls over seeds 1-20). It takes the daemon's classifier (trained
// on ClassifierDataOptions' 40 scenarios). Until the classifier knew how high
// a cluster floats over the table, seed 2 lost the bowl for one frame, its
// track re-learnt from a cluster less than half of which was the bowl.
TEST(PerceptionSimTest, KeepsTheBowlWhileTheSpoonStirsInIt) {
  TrackThrough("stir", kContactSeeds, {"soup_bowl"}, pipeline::ClassifierDataOptions{}.scenarios);
}

// Parts the Perceiver splits off the hand's cluster are not anchored as new
// objects (PerceiverOptions::hand_parts_seed): in slice seed 1, seeding from
// them anchors the arm as two coffee mugs and a cutting board (issue 4,
// 2026-12-18; `anchord evaluate anchoring --json`, hand_named_objects). Both
// halves are asserted, so that the scene still shows what the rule prevents.
TEST(PerceptionSimTest, TheArmIsNotAnchoredAsAnObject) {
  pipeline::AnchoringEvaluationOptions options;
  options.scenarios = 1;
  options.scenario_names = {"slice"};
  options.classifier = BuiltinClassifier(pipeline::ClassifierDataOptions{}.scenarios);
  ASSERT_NE(options.classifier, nullptr);
  Result<pipeline::AnchoringEvaluation> kept = pipeline::EvaluateAnchoring(options);
  ASSERT_TRUE(kept.ok()) << kept.status();
  EXPECT_EQ(kept->totals.hand_named_objects, 0);
  options.perceiver.hand_parts_seed = true;
  Result<pipeline::AnchoringEvaluation> seeded = pipeline::EvaluateAnchoring(options);
  ASSERT_TRUE(seeded.ok()) << seeded.status();
  EXPECT_GT(seeded->totals.hand_named_objects, 0);
}

// Re-classified, a track does not cross between the hand and an object: the
// hand's cluster with the spoon merged in is at times classified as the
// spoon, and the spoon's with the fist as the hand (issue 4, 2026-12-22: in
// the daemon on sim:stir,pour, the hand's anchor was renamed wooden_spoon
// and paired with every object as stirring, or the spoon's renamed hand,
// and "which anchor is being stirred?" failed).
TEST(PerceptionSimTest, TracksDoNotCrossBetweenTheHandAndAnObject) {
  std::shared_ptr<const perception::Classifier> classifier = BuiltinClassifier(pipeline::ClassifierDataOptions{}.scenarios);
  ASSERT_NE(classifier, nullptr);
  const perception::PerceiverOptions options;
  int hands = 0, crossed = 0;
  for (std::uint64_t seed : {1, 2, 3}) {
    Result<sim::Scenario> scenario = sim::Scenario::Make("stir", seed);
    ASSERT_TRUE(scenario.ok()) << scenario.status();
    perception::Perceiver perceiver(options, classifier);
    sim::Renderer renderer;
    std::map<std::uint32_t, bool> is_hand;  // per track, as first named
    for (int k = 0; k < scenario->FrameCount(30.0); ++k) {
      Result<PerceptSet> set = perceiver.Perceive(sim::RenderScenarioFrame(*scenario, k, 30.0, renderer));
      ASSERT_TRUE(set.ok()) << set.status();
      for (const Percept& p : set->percepts) {
        if (!p.track || p.categories.empty()) continue;
        const bool hand = p.categories.front().category == options.occluder_category;
        const auto [it, first] = is_hand.emplace(p.track->value(), hand);
        if (first) hands += hand;
        else if (it->second != hand && crossed++ == 0)
          std::cout << "stir seed " << seed << " frame " << k << ": track " << p.track->value() << " named "
                    << p.categories.front().category << "\n";
      }
    }
  }
  EXPECT_GT(hands, 0);
  EXPECT_EQ(crossed, 0) << "percepts of a track named across the hand and an object";
}

// The spoon the hand carries and stirs with keeps its track (issue 4,
// 2026-12-24, `anchord evaluate tracking --scenarios 20`: 14 of 20 spoons
// kept over seeds 1-20). Stir seed 3 failed until a part split off the hand's
// cluster could no longer take the spoon's track while that track was on the
// spoon in contact (PerceiverOptions::contact_visible): the classifier read
// parts of the arm as the spoon, and the track left it for 193 frames.
// Under the filters' draws 2 and 3 (below), stir seeds 1 and 3 lost the
// spoon until its track no longer re-learnt from a cluster that another
// track's footprint covers more than a tenth of (refresh_foreign_max:
// the fist merged into the spoon's cluster), nor from its cluster joined
// with a part split off the hand's, and a track on its object in contact
// needed to show 40% of its model, not 50%, to keep it from parts of the arm
// (contact_visible; issue 4, 2026-12-25; README, Known gaps).
TEST(PerceptionSimTest, KeepsTheSpoonInTheHand) {
  TrackThrough("stir", kContactSeeds, {"wooden_spoon"}, pipeline::ClassifierDataOptions{}.scenarios);
}
TEST(PerceptionSimTest, KeepsTheSpoonInTheHandUnderTheFiltersDraw2) {
  TrackThrough("stir", kContactSeeds, {"wooden_spoon"}, pipeline::ClassifierDataOptions{}.scenarios, 2);
}
TEST(PerceptionSimTest, KeepsTheSpoonInTheHandUnderTheFiltersDraw3) {
  TrackThrough("stir", kContactSeeds, {"wooden_spoon"}, pipeline::ClassifierDataOptions{}.scenarios, 3);
}

// The knife the hand carries keeps its track (issue 4, 2026-12-25). Mostly
// covered by the fist while it is lifted, the knife shows 15-20% of itself,
// and the wrong pose explains that sliver as well as the true one: slice
// seeds 1 and 2 lost it under every draw of the filters until a held
// object a fist closes over was carried in the grip
// (TrackerOptions::carry_in_grip; README, Known gaps). Now seeds 1-3 keep
// it under draws 1, 2 and 3 (this test and the two below; `anchord evaluate
// tracking --actions slice --tracker-seed N`: 5.4-10.7 mm median, 0 frames
// lost).
TEST(PerceptionSimTest, KeepsTheKnifeInTheHand) {
  TrackThrough("slice", kContactSeeds, {"knife"}, pipeline::ClassifierDataOptions{}.scenarios);
}
TEST(PerceptionSimTest, KeepsTheKnifeInTheHandUnderTheFiltersDraw2) {
  TrackThrough("slice", kContactSeeds, {"knife"}, pipeline::ClassifierDataOptions{}.scenarios, 2);
}
TEST(PerceptionSimTest, KeepsTheKnifeInTheHandUnderTheFiltersDraw3) {
  TrackThrough("slice", kContactSeeds, {"knife"}, pipeline::ClassifierDataOptions{}.scenarios, 3);
}

}  // namespace
}  // namespace anchoring
