// The identity metrics of `anchord evaluate anchoring` (issue 5): CLEAR-MOT
// counts, fragmentations and IDF1 on hand-built tracks whose answers are
// computed by hand here, and one short end-to-end run on the simulator.
#include "anchoring/pipeline/evaluation.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <iostream>

#include "anchoring/core/ground_truth.h"
#include "anchoring/sim/renderer.h"
#include "anchoring/sim/sim_source.h"

namespace anchoring::pipeline {
namespace {

constexpr double kTolerance = 1e-12;

TruthObservation Truth(int id, Eigen::Vector3f position, const std::string& category = "coffee_mug") {
  return {id, category, position};
}

AnchorObservation Hypothesis(const std::string& id, Eigen::Vector3f position,
                             const std::string& category = "coffee_mug", bool on_occluder = false) {
  AnchorObservation h;
  h.anchor_id = AnchorId(id);
  h.category = category;
  h.position = position;
  h.on_occluder = on_occluder;
  return h;
}

const Eigen::Vector3f kA(0.0f, 0.0f, 1.0f);
const Eigen::Vector3f kB(0.3f, 0.0f, 1.0f);
const Eigen::Vector3f kNudge(0.01f, 0.0f, 0.0f);  // 1 cm: well within the 5 cm match distance

// A perfect tracker: two objects, each followed by its own anchor 1 cm off,
// for 10 frames.
TEST(EvaluationTest, PerfectTrackerScoresOne) {
  std::vector<EvaluationFrame> frames(10);
  for (EvaluationFrame& f : frames) {
    f.truth = {Truth(1, kA), Truth(2, kB, "soup_bowl")};
    f.anchors = {Hypothesis("coffee-mug-1", kA + kNudge), Hypothesis("soup-bowl-1", kB - kNudge, "soup_bowl")};
  }
  const IdentityScores s = ScoreIdentities(frames);
  EXPECT_EQ(s.frames, 10);
  EXPECT_EQ(s.truth_observations, 20);
  EXPECT_EQ(s.matches, 20);
  EXPECT_EQ(s.misses, 0);
  EXPECT_EQ(s.false_positives, 0);
  EXPECT_EQ(s.id_switches, 0);
  EXPECT_EQ(s.fragmentations, 0);
  EXPECT_EQ(s.false_anchors, 0);
  EXPECT_EQ(s.idtp, 20);
  EXPECT_DOUBLE_EQ(s.idf1(), 1.0);
  EXPECT_DOUBLE_EQ(s.mota(), 1.0);
  EXPECT_NEAR(s.motp_m(), 0.01, 1e-6);
  EXPECT_DOUBLE_EQ(s.category_accuracy(), 1.0);
  ASSERT_EQ(s.objects.size(), 2u);
  EXPECT_EQ(s.objects[0].identity, AnchorId("coffee-mug-1"));
  EXPECT_EQ(s.objects[1].identity, AnchorId("soup-bowl-1"));
}

// One swap: the two objects' anchors exchange after frame 6 of 10 (the
// objects stay apart; the anchors jump). Each object changes anchor once:
// 2 switches, 1 per object. By hand: the best global matching pairs object 1
// with anchor x and object 2 with y (6 frames each), IDTP = 12 of 20 truth
// and 20 hypothesis observations, IDF1 = 24 / (24 + 8 + 8) = 0.6.
TEST(EvaluationTest, OneSwapGivesOneSwitchPerObjectAndTheHandComputedIdf1) {
  std::vector<EvaluationFrame> frames(10);
  for (int k = 0; k < 10; ++k) {
    frames[k].truth = {Truth(1, kA), Truth(2, kB)};
    const bool swapped = k >= 6;
    frames[k].anchors = {Hypothesis("x", swapped ? kB : kA), Hypothesis("y", swapped ? kA : kB)};
  }
  const IdentityScores s = ScoreIdentities(frames);
  EXPECT_EQ(s.id_switches, 2);
  EXPECT_EQ(s.objects[0].id_switches, 1);
  EXPECT_EQ(s.objects[1].id_switches, 1);
  EXPECT_EQ(s.matches, 20);
  EXPECT_EQ(s.fragmentations, 0);
  EXPECT_EQ(s.idtp, 12);
  EXPECT_EQ(s.idfp, 8);
  EXPECT_EQ(s.idfn, 8);
  EXPECT_NEAR(s.idf1(), 0.6, kTolerance);
  // MOTA = 1 - (0 + 0 + 2) / 20.
  EXPECT_NEAR(s.mota(), 0.9, kTolerance);
}

// One object whose anchor is taken over by a second anchor at frame 4 of 10:
// exactly 1 ID switch. IDTP = 6 (the later, longer anchor), IDFP = 4,
// IDFN = 4: IDF1 = 12 / 20 = 0.6.
TEST(EvaluationTest, ANewAnchorForTheSameObjectIsOneSwitch) {
  std::vector<EvaluationFrame> frames(10);
  for (int k = 0; k < 10; ++k) {
    frames[k].truth = {Truth(1, kA)};
    frames[k].anchors = {Hypothesis(k < 4 ? "coffee-mug-1" : "coffee-mug-2", kA)};
  }
  const IdentityScores s = ScoreIdentities(frames);
  EXPECT_EQ(s.id_switches, 1);
  EXPECT_EQ(s.idtp, 6);
  EXPECT_EQ(s.idfp, 4);
  EXPECT_EQ(s.idfn, 4);
  EXPECT_NEAR(s.idf1(), 0.6, kTolerance);
  EXPECT_EQ(s.objects[0].identity, AnchorId("coffee-mug-2"));
  EXPECT_EQ(s.false_anchors, 0);
}

// Last frame's pairs are kept (CLEAR-MOT step 1) even when another anchor is
// nearer: anchor "near" appears beside the object that "kept" follows, and
// takes no identity from it; it is a false positive (a duplicate).
TEST(EvaluationTest, KeepsLastFramesPairOverANearerNewcomer) {
  std::vector<EvaluationFrame> frames(4);
  for (int k = 0; k < 4; ++k) {
    frames[k].truth = {Truth(1, kA)};
    frames[k].anchors = {Hypothesis("kept", kA + 4.0f * kNudge)};
    if (k >= 2) frames[k].anchors.push_back(Hypothesis("near", kA));
  }
  const IdentityScores s = ScoreIdentities(frames);
  EXPECT_EQ(s.id_switches, 0);
  EXPECT_EQ(s.false_positives, 2);
  EXPECT_EQ(s.duplicate_positives, 2);
  EXPECT_EQ(s.false_anchors, 1);  // "near" never matched
}

// A fragmented track: matched in frames 0-2, observable but unmatched in 3-4
// (the anchor is 10 cm off), matched again in 5-7 by the same anchor: one
// fragmentation, no switch. A gap in which the object is not observable
// (frames 8-9 have no truth) is no fragmentation.
TEST(EvaluationTest, AnInterruptedTrackIsOneFragmentation) {
  std::vector<EvaluationFrame> frames(12);
  for (int k = 0; k < 12; ++k) {
    if (k == 8 || k == 9) continue;  // not observable, no anchor either
    frames[k].truth = {Truth(1, kA)};
    const bool off = k == 3 || k == 4;
    frames[k].anchors = {Hypothesis("coffee-mug-1", off ? Eigen::Vector3f(kA + 10.0f * kNudge) : kA)};
  }
  const IdentityScores s = ScoreIdentities(frames);
  EXPECT_EQ(s.fragmentations, 1);
  EXPECT_EQ(s.objects[0].fragmentations, 1);
  EXPECT_EQ(s.id_switches, 0);
  EXPECT_EQ(s.misses, 2);
  EXPECT_EQ(s.false_positives, 2);
  EXPECT_EQ(s.matches, 8);
  // IDTP 8 of 10 truth and 10 hypothesis observations: IDF1 = 16 / 20.
  EXPECT_NEAR(s.idf1(), 0.8, kTolerance);
}

// The diagnosis counts: an anchor 8 cm off its object's centroid but on its
// surface (a partial or merged cluster) is a false positive on an object and
// makes the object's miss a miss with an anchor on it.
TEST(EvaluationTest, DisplacedAnchorOnTheObjectIsDiagnosed) {
  std::vector<EvaluationFrame> frames(3);
  for (EvaluationFrame& f : frames) {
    f.truth = {Truth(1, kA)};
    f.anchors = {Hypothesis("coffee-mug-1", kA + 8.0f * kNudge)};
    f.anchors[0].surface_label = 1;
  }
  const IdentityScores s = ScoreIdentities(frames);
  EXPECT_EQ(s.misses, 3);
  EXPECT_EQ(s.false_positives, 3);
  EXPECT_EQ(s.false_positives_on_objects, 3);
  EXPECT_EQ(s.misses_with_anchor_on, 3);
  EXPECT_EQ(s.duplicate_positives, 0);
  EXPECT_EQ(s.anchor_identities[0].surface_frames.at(1), 3);
}

// A spurious anchor, far from every object, is one false anchor and its
// frames false positives; a hand anchor (on the occluder, no object near) is
// counted apart and left out of the FP and IDF1 counts.
TEST(EvaluationTest, SpuriousAnchorIsAFalseAnchorAndHandAnchorsAreApart) {
  std::vector<EvaluationFrame> frames(5);
  for (int k = 0; k < 5; ++k) {
    frames[k].truth = {Truth(1, kA)};
    frames[k].anchors = {Hypothesis("coffee-mug-1", kA), Hypothesis("lemon-1", Eigen::Vector3f(-0.3f, 0.0f, 1.0f)),
                         Hypothesis("hand-1", Eigen::Vector3f(0.0f, -0.3f, 1.0f), "hand", /*on_occluder=*/true)};
  }
  const IdentityScores s = ScoreIdentities(frames);
  EXPECT_EQ(s.false_anchors, 1);
  EXPECT_EQ(s.hand_anchors, 1);
  EXPECT_EQ(s.hand_observations, 5);
  EXPECT_EQ(s.false_positives, 5);
  EXPECT_EQ(s.anchor_observations, 10);
  EXPECT_EQ(s.idtp, 5);
  EXPECT_EQ(s.idfp, 5);
  EXPECT_EQ(s.idfn, 0);
  EXPECT_NEAR(s.idf1(), 10.0 / 15.0, kTolerance);
  ASSERT_EQ(s.anchor_identities.size(), 3u);
  EXPECT_TRUE(s.anchor_identities[1].false_anchor);
  EXPECT_TRUE(s.anchor_identities[2].hand_anchor);
  EXPECT_FALSE(s.anchor_identities[2].false_anchor);
}

// An anchor on the occluder that is also near an object is not ignored: the
// hand holding the mug may be what perception sees of it.
TEST(EvaluationTest, OccluderObservationNearAnObjectCounts) {
  std::vector<EvaluationFrame> frames(1);
  frames[0].truth = {Truth(1, kA)};
  frames[0].anchors = {Hypothesis("coffee-mug-1", kA + kNudge, "coffee_mug", /*on_occluder=*/true)};
  const IdentityScores s = ScoreIdentities(frames);
  EXPECT_EQ(s.hand_observations, 0);
  EXPECT_EQ(s.matches, 1);
}

// An anchor that calls itself the hand is left out even beside an object:
// the grater's own anchor, 6 cm off while the hand covers half of it, is a
// miss, not an identity switch to the hand's anchor 1 cm from it.
TEST(EvaluationTest, AnchorNamedAsTheHandIsLeftOutEvenNearAnObject) {
  std::vector<EvaluationFrame> frames(3);
  const Eigen::Vector3f off(0.06f, 0.0f, 0.0f);
  for (int k = 0; k < 3; ++k) {
    frames[k].truth = {Truth(1, kA, "grater")};
    AnchorObservation hand = Hypothesis("hand-1", kA + kNudge, "hand");
    hand.named_occluder = true;
    frames[k].anchors = {Hypothesis("grater-1", k == 1 ? kA + off : kA, "grater"), hand};
  }
  const IdentityScores s = ScoreIdentities(frames);
  EXPECT_EQ(s.hand_observations, 3);
  EXPECT_EQ(s.matches, 2);
  EXPECT_EQ(s.misses, 1);
  EXPECT_EQ(s.id_switches, 0);
  EXPECT_EQ(s.fragmentations, 1);
}

// The per-frame matching maximises the matches first: anchor p is nearest
// to object 1 but also the only one within reach of object 2, so the
// Hungarian method gives p to 2 and q to 1 (a greedy nearest-first matching
// would leave object 2 unmatched).
TEST(EvaluationTest, PerFrameMatchingIsOptimalNotGreedy) {
  std::vector<EvaluationFrame> frames(1);
  frames[0].truth = {Truth(1, Eigen::Vector3f(0.0f, 0.0f, 1.0f)), Truth(2, Eigen::Vector3f(0.06f, 0.0f, 1.0f))};
  frames[0].anchors = {Hypothesis("p", Eigen::Vector3f(0.02f, 0.0f, 1.0f)),
                       Hypothesis("q", Eigen::Vector3f(-0.03f, 0.0f, 1.0f))};
  const IdentityScores s = ScoreIdentities(frames);
  EXPECT_EQ(s.matches, 2);
  EXPECT_EQ(s.objects[0].anchors, std::vector<AnchorId>{AnchorId("q")});
  EXPECT_EQ(s.objects[1].anchors, std::vector<AnchorId>{AnchorId("p")});
}

// IDF1's global matching maximises IDTP, not the number of pairs: object 1
// agrees with x for 8 frames and with y for 1; object 2 with x for 1. The
// best identity is 1 -> x alone (IDTP 8), not {1 -> y, 2 -> x} (IDTP 2).
TEST(EvaluationTest, IdentityMatchingMaximisesAgreementNotPairs) {
  std::vector<EvaluationFrame> frames(10);
  for (int k = 0; k < 8; ++k) {
    frames[k].truth = {Truth(1, kA)};
    frames[k].anchors = {Hypothesis("x", kA)};
  }
  frames[8].truth = {Truth(1, kA)};
  frames[8].anchors = {Hypothesis("y", kA)};
  frames[9].truth = {Truth(2, kB)};
  frames[9].anchors = {Hypothesis("x", kB)};
  const IdentityScores s = ScoreIdentities(frames);
  EXPECT_EQ(s.idtp, 8);
  EXPECT_EQ(s.objects[0].identity, AnchorId("x"));
  EXPECT_EQ(s.objects[1].identity, AnchorId());
}

TEST(EvaluationTest, CategoryAccuracyCountsMatchedPairs) {
  std::vector<EvaluationFrame> frames(4);
  for (int k = 0; k < 4; ++k) {
    frames[k].truth = {Truth(1, kA, "lemon")};
    frames[k].anchors = {Hypothesis("orange-1", kA, k == 0 ? "orange" : "lemon")};
  }
  EXPECT_NEAR(ScoreIdentities(frames).category_accuracy(), 0.75, kTolerance);
}

TEST(EvaluationTest, RefusesBadArguments) {
  std::vector<EvaluationFrame> frames(1);
  frames[0].truth = {Truth(1, kA), Truth(1, kB)};
  EXPECT_THROW(ScoreIdentities(frames), ProgrammerError);
  frames[0].truth = {Truth(1, kA)};
  EXPECT_THROW(ScoreIdentities(frames, {/*match_distance_m=*/0.0}), ProgrammerError);
  frames[0].anchors = {Hypothesis("a", kA), Hypothesis("a", kB)};
  EXPECT_THROW(ScoreIdentities(frames), ProgrammerError);
}

TEST(EvaluationTest, EmptyInputScoresAsNothingToFind) {
  const IdentityScores s = ScoreIdentities({});
  EXPECT_EQ(s.frames, 0);
  EXPECT_DOUBLE_EQ(s.idf1(), 1.0);
  EXPECT_DOUBLE_EQ(s.mota(), 1.0);
  EXPECT_DOUBLE_EQ(s.category_accuracy(), 0.0);
}

// Sums pool the counts: IDF1 of the sum is from the summed IDTP, IDFP, IDFN.
TEST(EvaluationTest, TotalsPoolTheCounts) {
  IdentityScores a, b;
  a.idtp = 9, a.idfp = 1, a.idfn = 0;
  b.idtp = 1, b.idfp = 0, b.idfn = 9;
  IdentityScores sum;
  sum.Add(a);
  sum.Add(b);
  EXPECT_NEAR(sum.idf1(), 20.0 / 30.0, kTolerance);
}

// End to end: the first 90 frames (3 s) of two scenarios through the real
// perception and anchoring, without a classifier. The metrics are rates in
// [0, 1] and the counts are consistent with each other.
TEST(EvaluationTest, EndToEndOnTwoShortScenarios) {
  AnchoringEvaluationOptions options;
  options.scenarios = 2;  // pour and stir, seed 1
  options.first_seed = 1;
  options.max_frames = 90;
  int started = 0, done = 0;
  options.on_scenario_start = [&](int, int n, const sim::Scenario&) {
    ++started;
    EXPECT_EQ(n, 2);
  };
  options.on_scenario_done = [&](int, int, const ScenarioEvaluation&) { ++done; };
  const auto start = std::chrono::steady_clock::now();
  Result<AnchoringEvaluation> result = EvaluateAnchoring(options);
  ASSERT_TRUE(result.ok()) << result.status();
  std::cout << "2 x 90 frames in " << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
            << " s\n";
  EXPECT_EQ(started, 2);
  EXPECT_EQ(done, 2);
  ASSERT_EQ(result->scenarios.size(), 2u);
  EXPECT_EQ(result->scenarios[0].scenario, "pour");
  EXPECT_EQ(result->scenarios[1].scenario, "stir");
  IdentityScores sum;
  for (const ScenarioEvaluation& e : result->scenarios) {
    const IdentityScores& s = e.scores;
    std::cout << e.scenario << " seed " << e.seed << ": IDF1 " << s.idf1() << ", MOTA " << s.mota() << ", "
              << s.id_switches << " switches, " << s.fragmentations << " fragmentations, " << s.anchors << " anchors ("
              << s.false_anchors << " false, " << s.hand_anchors << " on the hand), " << s.truth_objects
              << " objects\n";
    EXPECT_EQ(e.frames, 90);
    EXPECT_EQ(s.frames, 90);
    EXPECT_EQ(e.perception_failures, 0);
    EXPECT_GE(s.truth_objects, 4);  // two objects of interest and at least 2 distractors
    EXPECT_GT(s.anchors, 0);
    for (double rate : {s.idf1(), s.idp(), s.idr(), s.category_accuracy()}) {
      EXPECT_GE(rate, 0.0);
      EXPECT_LE(rate, 1.0);
    }
    EXPECT_LE(s.mota(), 1.0);
    EXPECT_EQ(s.matches + s.misses, s.truth_observations);
    EXPECT_EQ(s.matches + s.false_positives, s.anchor_observations);
    EXPECT_EQ(s.idtp + s.idfn, s.truth_observations);
    EXPECT_EQ(s.idtp + s.idfp, s.anchor_observations);
    EXPECT_LE(s.idtp, s.truth_observations);
    EXPECT_LE(s.false_anchors + s.hand_anchors, s.anchors);
    EXPECT_EQ(s.objects.size(), static_cast<std::size_t>(s.truth_objects));
    EXPECT_EQ(s.anchor_identities.size(), static_cast<std::size_t>(s.anchors));
    EXPECT_DOUBLE_EQ(s.category_accuracy(), 0.0);  // no classifier: every anchor is "object"
    sum.Add(s);
  }
  EXPECT_EQ(result->totals.idtp, sum.idtp);
  EXPECT_EQ(result->totals.truth_observations, sum.truth_observations);
  EXPECT_DOUBLE_EQ(result->totals.idf1(), sum.idf1());
}

// The ground truth of a frame: observable objects only, at the centroid of
// their visible points with depth; the hand is no object unless asked.
TEST(EvaluationTest, FrameTruthIsTheObservableObjects) {
  Result<sim::Scenario> scenario = sim::Scenario::Make("pour", 1);
  ASSERT_TRUE(scenario.ok());
  sim::Renderer renderer;
  // Mid-hold: the hand is in the picture.
  const int k = static_cast<int>(0.5 * (scenario->hold_window().start + scenario->hold_window().end) * 30.0);
  const Frame frame = sim::RenderScenarioFrame(*scenario, k, 30.0, renderer);
  AnchoringEvaluationOptions options;
  const EvaluationFrame f = MakeEvaluationFrame(frame, anchors::AnchorDelta{}, options);
  EXPECT_TRUE(f.anchors.empty());
  ASSERT_FALSE(f.truth.empty());
  for (const TruthObservation& o : f.truth) {
    EXPECT_NE(o.object_id, FrameTruth::kOccluderLabel);
    int with_depth = 0;
    for (std::size_t i = 0; i < frame.pixel_count(); ++i)
      with_depth += frame.truth->labels[i] == o.object_id && std::isfinite(frame.points[i].z());
    EXPECT_GE(with_depth, options.min_visible_pixels);
  }
  options.include_hand = true;
  const EvaluationFrame with_hand = MakeEvaluationFrame(frame, anchors::AnchorDelta{}, options);
  ASSERT_EQ(with_hand.truth.size(), f.truth.size() + 1);
  EXPECT_EQ(with_hand.truth.back().object_id, FrameTruth::kOccluderLabel);
  EXPECT_EQ(with_hand.truth.back().category, "hand");
}

}  // namespace
}  // namespace anchoring::pipeline
