#include "anchoring/sim/scenario.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <array>
#include <cmath>
#include <map>
#include <set>

#include "anchoring/sim/renderer.h"
#include "anchoring/sim/sim_source.h"

namespace anchoring::sim {
namespace {

constexpr double kFps = 30.0;
constexpr int kSeeds = 6;                       // seeds 1..kSeeds for the trajectory properties
constexpr float kStillTolerance = 1e-6f;        // m: an object that is not moved does not move
constexpr float kReversalHysteresis = 0.01f;    // m: a reversal must go back at least this far
constexpr double kTurn = 2 * M_PI;

// The active (id 1) and passive (id 2) objects' truth at every frame of [t0, t1].
struct Track {
  std::vector<double> t;
  std::vector<ObjectTruth> active, passive;
};

Track Sample(const Scenario& scenario, double t0, double t1) {
  Track track;
  for (int k = static_cast<int>(std::ceil(t0 * kFps)); k / kFps <= t1; ++k) {
    const std::vector<ObjectTruth> truths = ObjectTruths(scenario.SceneAt(k / kFps));
    track.t.push_back(k / kFps);
    track.active.push_back(truths[0]);
    track.passive.push_back(truths[1]);
  }
  return track;
}

Track SampleWindow(const Scenario& scenario) {
  return Sample(scenario, scenario.action_window().start, scenario.action_window().end);
}

double TiltDeg(const ObjectTruth& o) {
  return std::acos(std::clamp((o.orientation_table * Eigen::Vector3f::UnitZ()).z(), -1.0f, 1.0f)) * 180 / M_PI;
}

// Total signed angle swept by `points` around `center` in the table plane, in turns.
double WindingTurns(const std::vector<ObjectTruth>& objects, const Eigen::Vector3f& center) {
  double total = 0;
  for (std::size_t i = 1; i < objects.size(); ++i) {
    const Eigen::Vector3f a = objects[i - 1].position_table - center, b = objects[i].position_table - center;
    total += std::atan2(a.x() * b.y() - a.y() * b.x(), a.x() * b.x() + a.y() * b.y());
  }
  return total / kTurn;
}

// Direction changes of a 1-D signal that go back by more than `hysteresis`.
int Reversals(const std::vector<double>& x, double hysteresis) {
  int reversals = 0, direction = 0;  // +1 rising, -1 falling, 0 not yet known
  double extreme = x.empty() ? 0 : x.front();
  for (double value : x) {
    if (direction == 0) {
      if (value > extreme + hysteresis) direction = 1, extreme = value;
      else if (value < extreme - hysteresis) direction = -1, extreme = value;
    } else if (direction > 0) {
      if (value > extreme) extreme = value;
      else if (value < extreme - hysteresis) ++reversals, direction = -1, extreme = value;
    } else {
      if (value < extreme) extreme = value;
      else if (value > extreme + hysteresis) ++reversals, direction = 1, extreme = value;
    }
  }
  return reversals;
}

// The principal axis of the positions and the eigenvalues, largest first.
std::pair<Eigen::Vector3d, Eigen::Vector3d> Principal(const std::vector<ObjectTruth>& objects) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& o : objects) mean += o.position_table.cast<double>();
  mean /= static_cast<double>(objects.size());
  Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
  for (const auto& o : objects) {
    const Eigen::Vector3d d = o.position_table.cast<double>() - mean;
    c += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(c / static_cast<double>(objects.size()));
  return {eigen.eigenvectors().col(2), eigen.eigenvalues().reverse()};
}

std::vector<double> Project(const std::vector<ObjectTruth>& objects, const Eigen::Vector3d& axis) {
  std::vector<double> out;
  for (const auto& o : objects) out.push_back(axis.dot(o.position_table.cast<double>()));
  return out;
}

float MaxDisplacement(const std::vector<ObjectTruth>& objects) {
  float worst = 0;
  for (const auto& o : objects) worst = std::max(worst, (o.position_table - objects.front().position_table).norm());
  return worst;
}

// Every scenario, for many seeds, lasts 6-15 s, has its action window inside
// the time the hand holds the object, two objects of interest (ids 1 and 2),
// and distractors that overlap nothing.
TEST(ScenarioTest, ScriptsAreWellFormedForManySeeds) {
  for (const std::string& name : ScenarioNames()) {
    for (std::uint64_t seed = 1; seed <= 30; ++seed) {
      SCOPED_TRACE(name + " seed " + std::to_string(seed));
      const Scenario s = Scenario::Make(name, seed).value();
      EXPECT_EQ(s.action(), name);
      EXPECT_GE(s.duration(), 6.0);
      EXPECT_LE(s.duration(), 15.0);
      EXPECT_GT(s.action_window().length(), 1.0);
      EXPECT_LE(s.hold_window().start, s.action_window().start);
      EXPECT_GE(s.hold_window().end, s.action_window().end);
      EXPECT_LT(s.hold_window().end, s.duration());
      EXPECT_EQ(s.objects_of_interest(), (std::vector<int>{1, 2}));
      const auto& objects = s.objects();
      const int supports = name == "slice" ? 1 : 0;
      const int distractors = static_cast<int>(objects.size()) - 2 - supports;
      EXPECT_GE(distractors, 2);
      EXPECT_LE(distractors, 4);
      std::set<std::string> categories;
      for (std::size_t i = 0; i < objects.size(); ++i) {
        EXPECT_EQ(objects[i].id, static_cast<int>(i) + 1);
        EXPECT_TRUE(categories.insert(objects[i].shape.category).second) << "two " << objects[i].shape.category;
        if (i < 2u + supports) continue;
        for (std::size_t j = 0; j < objects.size(); ++j) {
          if (j == i) continue;
          const float gap = (objects[i].pose.position - objects[j].pose.position).head<2>().norm() -
                            objects[i].shape.footprint_radius - objects[j].shape.footprint_radius;
          EXPECT_GE(gap, 0.0f) << objects[i].shape.category << " overlaps " << objects[j].shape.category;
        }
      }
    }
  }
}

// A scenario is a function of its seed: the same seed, the same script; another, another.
TEST(ScenarioTest, SeedDeterminesTheScript) {
  const Scenario a = Scenario::Make("grate", 11).value(), b = Scenario::Make("grate", 11).value();
  const Scenario c = Scenario::Make("grate", 12).value();
  EXPECT_EQ(a.duration(), b.duration());
  ASSERT_EQ(a.objects().size(), b.objects().size());
  for (double t : {0.0, 3.3, 7.7}) {
    const Scene sa = a.SceneAt(t), sb = b.SceneAt(t);
    for (std::size_t i = 0; i < sa.objects.size(); ++i) {
      EXPECT_EQ(sa.objects[i].shape.category, sb.objects[i].shape.category);
      EXPECT_EQ(sa.objects[i].pose.position, sb.objects[i].pose.position);
      EXPECT_EQ(sa.objects[i].pose.orientation.coeffs(), sb.objects[i].pose.orientation.coeffs());
    }
  }
  EXPECT_NE(a.duration(), c.duration());
  EXPECT_NE(a.objects()[0].pose.position, c.objects()[0].pose.position);
}

// Unknown scenarios and distractor counts are invalid arguments with a
// message for the user; in-range counts give exactly that many distractors.
TEST(ScenarioTest, BadNamesAndCountsAreInvalidArguments) {
  const Status unknown = Scenario::Make("juggle", 1).status();
  EXPECT_EQ(unknown.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(unknown.message(), "unknown scenario 'juggle'; use pour, stir, put, grate or slice");
  ScenarioOptions options;
  options.distractors = 10;
  EXPECT_EQ(Scenario::Make("pour", 1, options).status().code(), StatusCode::kInvalidArgument);
  options.distractors = 0;
  EXPECT_EQ(Scenario::Make("pour", 1, options)->objects().size(), 2u);
  options.distractors = 4;
  EXPECT_EQ(Scenario::Make("pour", 1, options)->objects().size(), 6u);
}

// Issue 7: the occluder set to break tracks. With occlusion_s, the other
// hand's towel hides the moved object in the middle of the hold window (at
// most a tenth of its pixels left), and not before or after; without it,
// nothing changes. Out-of-range durations are invalid arguments.
TEST(ScenarioTest, TheTowelHidesTheMovedObjectForTheOcclusion) {
  Renderer renderer;
  ScenarioOptions options;
  options.occlusion_s = 1.5;
  for (const std::string& name : ScenarioNames()) {
    SCOPED_TRACE(name);
    const Scenario plain = Scenario::Make(name, 1).value();
    const Scenario towel = Scenario::Make(name, 1, options).value();
    EXPECT_EQ(plain.occlusion_window().length(), 0.0);
    const TimeWindow w = towel.occlusion_window();
    EXPECT_NEAR(w.length(), 1.5 + 2 * 0.25, 1e-9);
    EXPECT_NEAR(w.start + w.end, towel.hold_window().start + towel.hold_window().end, 1e-9);
    auto moved_pixels = [&](const Scenario& s, double t) {
      const Frame frame = RenderScenarioFrame(s, static_cast<int>(t * kFps), kFps, renderer);
      for (const ObjectTruth& o : frame.truth->objects)
        if (o.object_id == 1) return o.visible_pixels;
      return -1;
    };
    const double mid = 0.5 * (w.start + w.end);
    const int seen = moved_pixels(plain, mid), hidden = moved_pixels(towel, mid);
    EXPECT_GT(seen, 300);
    EXPECT_LE(hidden, seen / 10) << "of " << seen;
    EXPECT_EQ(moved_pixels(towel, w.start - 0.2), moved_pixels(plain, w.start - 0.2));
    EXPECT_EQ(moved_pixels(towel, w.end + 0.2), moved_pixels(plain, w.end + 0.2));
  }
  options.occlusion_s = 6;
  const Status bad = Scenario::Make("pour", 1, options).status();
  EXPECT_EQ(bad.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(bad.message(), "occlusion_s must be in [0, 5] seconds, not 6.000000");
}

// Each of the five actions renders every object with its truth: labels agree
// with the pixel counts, every object is in view at the start, both objects
// of interest are seen, and the hand and arm appear while the action runs.
TEST(ScenarioTest, EveryActionRendersEveryObjectWithTruth) {
  Renderer renderer;
  for (const std::string& name : ScenarioNames()) {
    SCOPED_TRACE(name);
    const Scenario s = Scenario::Make(name, 1).value();
    const int last = s.FrameCount(kFps) - 1;
    const int middle = static_cast<int>(0.5 * (s.action_window().start + s.action_window().end) * kFps);
    std::map<int, int> seen;
    for (int k : {0, middle, last}) {
      const Frame frame = RenderScenarioFrame(s, k, kFps, renderer);
      ASSERT_NE(frame.truth, nullptr);
      const FrameTruth& truth = *frame.truth;
      EXPECT_EQ(truth.scenario, name);
      EXPECT_EQ(truth.action, name);
      EXPECT_EQ(truth.action_active, k == middle);
      ASSERT_EQ(truth.objects.size(), s.objects().size());
      ASSERT_EQ(truth.labels.size(), frame.pixel_count());
      std::map<int, int> counts;
      for (std::uint16_t label : truth.labels) ++counts[label];
      for (const ObjectTruth& o : truth.objects) {
        EXPECT_NE(std::find(Categories().begin(), Categories().end(), o.category), Categories().end());
        EXPECT_EQ(counts[o.object_id], o.visible_pixels) << o.category;
        EXPECT_LE(o.visible_pixels, o.projected_pixels);
        EXPECT_EQ(o.manipulated, o.object_id <= 2);
        if (k == 0) {
          EXPECT_GT(o.projected_pixels, 100) << o.category << " is out of view";
        }
        seen[o.object_id] = std::max(seen[o.object_id], o.visible_pixels);
      }
      if (k == middle) {
        EXPECT_GT(counts[FrameTruth::kOccluderLabel], 500);
      }
    }
    EXPECT_GT(seen[1], 100);
    EXPECT_GT(seen[2], 100);
  }
}

// pour: the bottle is lifted more than 10 cm, tilted more than 60° over the
// mug, and put back where it stood; the mug does not move.
TEST(ScenarioTest, PourLiftsAndTiltsTheBottleOverTheMug) {
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    SCOPED_TRACE(seed);
    const Scenario s = Scenario::Make("pour", seed).value();
    const Track all = Sample(s, 0, s.duration());
    double lift = 0, tilt = 0;
    for (const auto& o : all.active) {
      lift = std::max(lift, static_cast<double>(o.position_table.z() - all.active.front().position_table.z()));
      tilt = std::max(tilt, TiltDeg(o));
    }
    EXPECT_GT(lift, 0.10);
    EXPECT_GT(tilt, 60.0);
    EXPECT_LT((all.active.back().position_table - all.active.front().position_table).norm(), 0.01f);
    EXPECT_LT(MaxDisplacement(all.passive), kStillTolerance);
    // While pouring, the bottle hangs over the mug, not beside it.
    const Track window = SampleWindow(s);
    const ObjectTruth& pouring = window.active[window.active.size() / 2];
    EXPECT_GT(TiltDeg(pouring), 60.0);
    EXPECT_GT(pouring.position_table.z(), 0.08f);
  }
}

// stir: the spoon's path winds round the bowl's centre more than twice while
// the bowl stays still, and stays in the bowl.
TEST(ScenarioTest, StirCirclesTheSpoonRoundTheBowl) {
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    SCOPED_TRACE(seed);
    const Scenario s = Scenario::Make("stir", seed).value();
    const Track window = SampleWindow(s);
    const Eigen::Vector3f bowl = window.passive.front().position_table;
    EXPECT_GT(std::fabs(WindingTurns(window.active, bowl)), 2.0);
    EXPECT_LT(MaxDisplacement(window.passive), kStillTolerance);
    for (const auto& o : window.active) EXPECT_LT((o.position_table - bowl).head<2>().norm(), 0.13f);
  }
}

// put: the object ends more than 10 cm from where it started, resting upright
// on the table (its centroid back at its resting height).
TEST(ScenarioTest, PutMovesTheObjectAndSetsItDown) {
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    SCOPED_TRACE(seed);
    const Scenario s = Scenario::Make("put", seed).value();
    const Track all = Sample(s, 0, s.duration());
    const ObjectTruth &first = all.active.front(), &last = all.active.back();
    EXPECT_GT((last.position_table - first.position_table).head<2>().norm(), 0.10f);
    EXPECT_NEAR(last.position_table.z(), first.position_table.z(), 1e-4);
    EXPECT_LT(TiltDeg(last), 0.1);
    double lift = 0;
    for (const auto& o : all.active) lift = std::max(lift, static_cast<double>(o.position_table.z() - first.position_table.z()));
    EXPECT_GT(lift, 0.05);
    EXPECT_LT(MaxDisplacement(all.passive), kStillTolerance);
  }
}

// grate: the cheese oscillates along one near-vertical axis with several
// reversals, and hardly moves across it.
TEST(ScenarioTest, GrateRubsTheCheeseUpAndDown) {
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    SCOPED_TRACE(seed);
    const Scenario s = Scenario::Make("grate", seed).value();
    const Track window = SampleWindow(s);
    const auto [axis, variance] = Principal(window.active);
    EXPECT_GT(variance[0], 20 * variance[1]);
    EXPECT_GT(std::fabs(axis.z()), 0.9);
    EXPECT_GE(Reversals(Project(window.active, axis), kReversalHysteresis), 6);
    EXPECT_LT(MaxDisplacement(window.passive), kStillTolerance);
  }
}

// slice: the knife saws back and forth along its blade with a slow downward
// drift through the lemon, which stays where it lies.
TEST(ScenarioTest, SliceSawsDownThroughTheLemon) {
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    SCOPED_TRACE(seed);
    const Scenario s = Scenario::Make("slice", seed).value();
    const Track window = SampleWindow(s);
    const Eigen::Vector3d blade = (window.active.front().orientation_table * Eigen::Vector3f::UnitX()).cast<double>();
    EXPECT_LT(std::fabs(blade.z()), 0.05);  // the blade's length stays horizontal
    EXPECT_GE(Reversals(Project(window.active, blade), 0.5 * kReversalHysteresis), 4);
    // Least-squares slope of height over time.
    double st = 0, sz = 0, stt = 0, stz = 0;
    const double n = static_cast<double>(window.t.size());
    for (std::size_t i = 0; i < window.t.size(); ++i) {
      const double t = window.t[i], z = window.active[i].position_table.z();
      st += t, sz += z, stt += t * t, stz += t * z;
    }
    const double slope = (n * stz - st * sz) / (n * stt - st * st);
    EXPECT_LT(slope, 0.0);
    EXPECT_LT(slope * s.action_window().length(), -0.03);  // through most of a 5.6 cm lemon
    EXPECT_LT(MaxDisplacement(window.passive), kStillTolerance);
  }
}

// The five actions' trajectories differ in shape: a signature of six
// statistics of the moved object over the action window (turns round the
// other object, change of tilt, reversals along its main horizontal direction
// and along the vertical, net horizontal travel, vertical range) identifies
// the action of every held-out seed by the nearest mean of the other seeds
// (each statistic in units of its pooled spread within an action).
TEST(ScenarioTest, TrajectoryStatisticsTellTheFiveActionsApart) {
  auto signature = [](const Scenario& s) {
    const Track w = SampleWindow(s);
    std::vector<ObjectTruth> flat = w.active;
    for (auto& o : flat) o.position_table.z() = 0;
    const Eigen::Vector3d horizontal = Principal(flat).first;
    double tilt_min = 180, tilt_max = 0, z_min = 1e9, z_max = -1e9;
    for (const auto& o : w.active) {
      tilt_min = std::min(tilt_min, TiltDeg(o)), tilt_max = std::max(tilt_max, TiltDeg(o));
      z_min = std::min(z_min, static_cast<double>(o.position_table.z()));
      z_max = std::max(z_max, static_cast<double>(o.position_table.z()));
    }
    return std::array<double, 6>{
        std::fabs(WindingTurns(w.active, w.passive.front().position_table)) / 3.0,
        (tilt_max - tilt_min) / 90.0,
        Reversals(Project(w.active, horizontal), kReversalHysteresis) / 10.0,
        Reversals(Project(w.active, Eigen::Vector3d::UnitZ()), kReversalHysteresis) / 10.0,
        (w.active.back().position_table - w.active.front().position_table).head<2>().norm() / 0.1,
        (z_max - z_min) / 0.05,
    };
  };
  std::map<std::string, std::vector<std::array<double, 6>>> signatures;
  for (const std::string& name : ScenarioNames())
    for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) signatures[name].push_back(signature(Scenario::Make(name, seed).value()));
  // Each statistic in units of its spread within an action (pooled standard deviation).
  std::array<double, 6> spread{};
  for (const auto& [name, list] : signatures) {
    for (int f = 0; f < 6; ++f) {
      double mean = 0, sq = 0;
      for (const auto& sig : list) mean += sig[f] / kSeeds;
      for (const auto& sig : list) sq += (sig[f] - mean) * (sig[f] - mean);
      spread[f] += sq / (kSeeds - 1) / 5.0;
    }
  }
  for (double& s : spread) s = std::sqrt(s) + 1e-3;
  for (const std::string& name : ScenarioNames()) {
    for (int held_out = 0; held_out < kSeeds; ++held_out) {
      std::string best;
      double best_distance = 1e18;
      for (const auto& [other, list] : signatures) {
        std::array<double, 6> mean{};
        int count = 0;
        for (int i = 0; i < kSeeds; ++i) {
          if (other == name && i == held_out) continue;
          for (int f = 0; f < 6; ++f) mean[f] += list[i][f];
          ++count;
        }
        double distance = 0;
        for (int f = 0; f < 6; ++f) distance += std::pow((signatures[name][held_out][f] - mean[f] / count) / spread[f], 2);
        if (distance < best_distance) best_distance = distance, best = other;
      }
      EXPECT_EQ(best, name) << "seed " << held_out + 1 << " " << [&] {
        std::string text;
        for (double f : signatures[name][held_out]) text += std::to_string(f) + " ";
        return text;
      }();
    }
  }
}

}  // namespace
}  // namespace anchoring::sim
