#include "anchoring/perception/tracker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <utility>

namespace anchoring::perception {
namespace {

constexpr float kFollowTolerance = 0.01f;  // metres

// A fronto-parallel grey wall at 1.2 m and square patches in front of it.
struct Patch {
  Eigen::Vector2f center;  // metres, x right and y down, at the patch's depth
  float half_size;
  float z;
  Rgb8 color;
};

Frame Render(const std::vector<Patch>& patches) {
  const Intrinsics k;
  const int w = 640, h = 480;
  std::vector<float> depth(w * h, 1.2f);
  std::vector<Rgb8> colors(w * h, Rgb8{120, 120, 120});
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      for (const Patch& p : patches) {  // nearest patch wins
        const float x = (u - k.cx) * p.z / k.fx, y = (v - k.cy) * p.z / k.fy;
        if (std::abs(x - p.center.x()) <= p.half_size && std::abs(y - p.center.y()) <= p.half_size &&
            p.z < depth[v * w + u]) {
          depth[v * w + u] = p.z;
          colors[v * w + u] = p.color;
        }
      }
    }
  }
  return Frame::FromDepth(w, h, k, depth, colors);
}

std::vector<int> PixelsAt(const Frame& f, float z) {
  std::vector<int> pixels;
  for (int i = 0; i < static_cast<int>(f.points.size()); ++i)
    if (std::abs(f.points[i].z() - z) < 1e-4f) pixels.push_back(i);
  return pixels;
}

const Rgb8 kRed{200, 30, 30};
const Rgb8 kBlue{30, 30, 200};

// The footprint is where the model agrees with the frame: on the object's
// own pixels while it is there; nowhere once a differently coloured patch
// stands in its place at the same depth (depth agrees, colour does not), or
// it is gone.
TEST(TrackerPoolTest, FootprintIsWhereTheModelAgreesWithTheFrame) {
  TrackerOptions options;
  TrackerPool pool(options);
  const Patch box{{0.0f, 0.0f}, 0.04f, 1.0f, kRed};
  const Frame frame = Render({box});
  const std::vector<int> pixels = PixelsAt(frame, 1.0f);
  const TrackId id = pool.Seed(frame, pixels);
  const std::vector<int> footprint = pool.Footprint(id, frame);
  EXPECT_GE(footprint.size(), static_cast<std::size_t>(0.9 * options.model_points));
  for (int p : footprint) EXPECT_TRUE(std::binary_search(pixels.begin(), pixels.end(), p)) << p;
  Patch blue = box;
  blue.color = kBlue;
  EXPECT_TRUE(pool.Footprint(id, Render({blue})).empty());
  EXPECT_TRUE(pool.Footprint(id, Render({})).empty());
  EXPECT_TRUE(pool.Footprint(TrackId(99), frame).empty());
}

// Update runs the filters on TrackerOptions::threads threads; each draws
// from its own stream, so three boxes moving apart end exactly where they
// do on one thread (the annealed filter, as the daemon runs it).
TEST(TrackerPoolTest, ThreadsDoNotChangeTheTracks) {
  auto run = [](int threads) {
    TrackerOptions options = TrackerOptions::Annealed();
    options.threads = threads;
    TrackerPool pool(options);
    std::vector<Patch> boxes = {{{-0.15f, 0.0f}, 0.03f, 1.0f, kRed},
                                {{0.0f, 0.0f}, 0.03f, 0.9f, kBlue},
                                {{0.15f, 0.0f}, 0.03f, 0.8f, Rgb8{30, 200, 30}}};
    const Frame first = Render(boxes);
    for (const Patch& b : boxes) pool.Seed(first, PixelsAt(first, b.z));
    for (int i = 1; i <= 15; ++i) {
      for (std::size_t k = 0; k < boxes.size(); ++k) boxes[k].center.y() = 0.006f * i * (k + 1.0f);
      pool.Update(Render(boxes));
    }
    return pool.tracks();
  };
  const std::vector<TrackState> one = run(1), two = run(2);
  ASSERT_EQ(one.size(), 3u);
  ASSERT_EQ(two.size(), 3u);
  for (std::size_t k = 0; k < one.size(); ++k) {
    EXPECT_EQ(one[k].id, two[k].id);
    EXPECT_EQ(one[k].position, two[k].position) << k;
    EXPECT_EQ(one[k].support, two[k].support) << k;
    EXPECT_NEAR(one[k].position.y(), 0.006f * 15 * (k + 1.0f), kFollowTolerance) << k;
  }
}

// A box moving 1 cm per frame is followed to within a centimetre.
TEST(TrackerPoolTest, FollowsAMovingObject) {
  TrackerPool pool(TrackerOptions{});
  Patch box{{-0.15f, 0.0f}, 0.04f, 1.0f, kRed};
  Frame first = Render({box});
  const TrackId id = pool.Seed(first, PixelsAt(first, 1.0f));
  for (int i = 1; i <= 30; ++i) {
    box.center.x() = -0.15f + 0.01f * i;
    pool.Update(Render({box}));
  }
  ASSERT_EQ(pool.size(), 1u);
  const TrackState s = pool.tracks()[0];
  EXPECT_EQ(s.id, id);
  EXPECT_NEAR(s.position.x(), 0.15f, kFollowTolerance);
  EXPECT_NEAR(s.position.y(), 0.0f, kFollowTolerance);
  EXPECT_NEAR(s.position.z(), 1.0f, kFollowTolerance);
  EXPECT_GT(s.support, 0.8f);
}

// A bar 20 cm long and 2 half_width wide at 1 m, red on its left half and
// blue on its right, turned by `angle` about its centre in the image plane,
// before the grey wall.
Frame RenderBar(const Eigen::Vector2f& center, float angle, float half_width = 0.015f) {
  const Intrinsics k;
  const int w = 640, h = 480;
  const float z = 1.0f, c = std::cos(angle), s = std::sin(angle);
  std::vector<float> depth(w * h, 1.2f);
  std::vector<Rgb8> colors(w * h, Rgb8{120, 120, 120});
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const float x = (u - k.cx) * z / k.fx - center.x(), y = (v - k.cy) * z / k.fy - center.y();
      const float along = c * x + s * y, across = -s * x + c * y;
      if (std::abs(along) > 0.10f || std::abs(across) > half_width) continue;
      depth[v * w + u] = z;
      colors[v * w + u] = along < 0 ? kRed : kBlue;
    }
  return Frame::FromDepth(w, h, k, depth, colors);
}

// Issue 4, 2026-12-14: a bar turned a quarter turn in 1 s (3 degrees a frame)
// while it moves is followed, turn and all, by the 6-DOF filter: its footprint
// stays on the bar. A translation-only filter keeps only the bar's middle.
TEST(TrackerPoolTest, FollowsATurningObject) {
  auto run = [](bool track_rotation) {
    TrackerOptions options;
    options.track_rotation = track_rotation;
    TrackerPool pool(options);
    const Frame first = RenderBar({-0.05f, 0.0f}, 0.0f);
    const TrackId id = pool.Seed(first, PixelsAt(first, 1.0f));
    Frame last = first;
    for (int i = 1; i <= 30; ++i) {
      last = RenderBar({-0.05f + 0.003f * i, 0.0f}, 0.0523599f * i);
      pool.Update(last);
    }
    EXPECT_EQ(pool.size(), 1u);
    return std::make_pair(pool.tracks()[0], pool.Footprint(id, last).size());
  };
  const auto [turning, turning_footprint] = run(true);
  EXPECT_NEAR(turning.rotation_rad, 1.5708f, 0.2f);
  EXPECT_NEAR(turning.position.x(), 0.04f, kFollowTolerance);
  EXPECT_NEAR(turning.position.y(), 0.0f, kFollowTolerance);
  EXPECT_GT(turning.support, 0.8f);
  const auto [sliding, sliding_footprint] = run(false);
  EXPECT_FLOAT_EQ(sliding.rotation_rad, 0.0f);
  EXPECT_GT(turning_footprint, 2 * sliding_footprint)
      << turning.rotation_rad << " rad; footprints " << turning_footprint << " vs " << sliding_footprint;
}

// Issue 4, 2026-12-22: a stick 8 mm wide (4 pixels) turning 0.16 rad a
// frame, as fast as a stirred spoon turns, is followed by the annealed
// filter (TrackerOptions::Annealed: 3 layers, each model point against its
// best match within a pixel of its projection). The default filter (200
// particles weighed once, each point against its pixel alone) falls behind
// the turn and slides off.
TEST(TrackerPoolTest, FollowsAThinStickTurningFast) {
  auto run = [](int particles, int layers, int radius) {
    TrackerOptions options;
    options.particles = particles;
    options.annealing_layers = layers;
    options.search_radius_px = radius;
    TrackerPool pool(options);
    const Frame first = RenderBar({0.0f, 0.0f}, 0.0f, 0.004f);
    const TrackId id = pool.Seed(first, PixelsAt(first, 1.0f));
    Frame last = first;
    for (int i = 1; i <= 15; ++i) {
      last = RenderBar({0.0f, 0.0f}, 0.16f * i, 0.004f);
      pool.Update(last);
    }
    EXPECT_EQ(pool.size(), 1u);
    return std::make_pair(pool.tracks()[0], pool.Footprint(id, last).size());
  };
  const TrackerOptions annealed_options = TrackerOptions::Annealed();
  const auto [annealed, annealed_footprint] =
      run(annealed_options.particles, annealed_options.annealing_layers, annealed_options.search_radius_px);
  EXPECT_NEAR(annealed.rotation_rad, 2.4f, 0.2f);
  EXPECT_NEAR(annealed.position.x(), 0.0f, kFollowTolerance);
  EXPECT_NEAR(annealed.position.y(), 0.0f, kFollowTolerance);
  EXPECT_GT(annealed_footprint, static_cast<std::size_t>(annealed_options.model_points / 2));
  const TrackerOptions defaults;
  const auto [single, single_footprint] = run(defaults.particles, defaults.annealing_layers, defaults.search_radius_px);
  EXPECT_GT(annealed_footprint, 2 * single_footprint)
      << annealed.rotation_rad << " rad against " << single.rotation_rad << "; footprints " << annealed_footprint
      << " vs " << single_footprint;
}

// A hand-like occluder in front of the object for 0.5 s neither loses the
// track nor drags it away; it follows again once the object reappears.
TEST(TrackerPoolTest, HoldsThroughAHalfSecondOcclusion) {
  TrackerPool pool(TrackerOptions{});
  Patch box{{0.0f, 0.0f}, 0.04f, 1.0f, kRed};
  const Patch hand{{0.0f, 0.0f}, 0.07f, 0.8f, Rgb8{220, 170, 140}};
  Frame first = Render({box});
  pool.Seed(first, PixelsAt(first, 1.0f));
  for (int i = 0; i < 15; ++i) pool.Update(Render({box, hand}));
  ASSERT_EQ(pool.size(), 1u);
  EXPECT_LT(pool.tracks()[0].position.norm() - 1.0f, kFollowTolerance);
  EXPECT_LT(pool.tracks()[0].visible, 0.25f);
  for (int i = 1; i <= 10; ++i) {
    box.center.y() = 0.005f * i;
    pool.Update(Render({box}));
  }
  EXPECT_TRUE(pool.DropLost().empty());
  EXPECT_NEAR(pool.tracks()[0].position.y(), 0.05f, kFollowTolerance);
}

// Issue 4, 2026-12-15: a still object that a hand covers stays exactly where
// it lay, however little of it shows, even with a patch of its own colour
// beside it that its model could slide onto; once the hand moves it (it no
// longer is where it lay), the filter follows it again.
TEST(TrackerPoolTest, HoldsAStillObjectUnderAHandUntilItMoves) {
  TrackerPool pool(TrackerOptions{});
  Patch box{{0.0f, 0.0f}, 0.04f, 1.0f, kRed};
  const Patch sleeve{{0.10f, 0.0f}, 0.05f, 1.0f, kRed};
  Patch hand{{-0.01f, 0.0f}, 0.045f, 0.97f, Rgb8{220, 170, 140}};
  Frame first = Render({box});
  pool.Seed(first, PixelsAt(first, 1.0f));
  for (int i = 0; i < 15; ++i) pool.Update(Render({box}));
  ASSERT_EQ(pool.size(), 1u);
  const Eigen::Vector3f rest = pool.tracks()[0].position;
  EXPECT_TRUE(pool.tracks()[0].held);
  for (int i = 0; i < 30; ++i) {
    pool.Update(Render({box, sleeve, hand}));
    ASSERT_EQ(pool.size(), 1u);
    EXPECT_TRUE(pool.tracks()[0].held) << "frame " << i;
    EXPECT_LT((pool.tracks()[0].position - rest).norm(), 1e-6f) << "frame " << i;
  }
  EXPECT_LT(pool.tracks()[0].visible, 0.25f);
  for (int i = 1; i <= 20; ++i) {  // carried down 5 mm a frame, the hand with it
    box.center.y() = hand.center.y() = 0.005f * i;
    pool.Update(Render({box, sleeve, hand}));
  }
  for (int i = 0; i < 5; ++i) pool.Update(Render({box, sleeve}));  // the hand lets go
  EXPECT_TRUE(pool.DropLost().empty());
  const TrackState s = pool.tracks()[0];
  EXPECT_NEAR(s.position.x(), 0.0f, kFollowTolerance);
  EXPECT_NEAR(s.position.y(), 0.10f, kFollowTolerance);
}

// Issue 4, 2026-12-25: a fist closes over a still object and hides it
// (but for its right edge, flush with the fist's), then carries it off at
// 1.5 cm a frame, down and then to the left. The filter alone has nothing
// to weigh and falls 3 cm or more behind; carried in the grip
// (carry_in_grip, the Perceiver's filter) the object moves with the fist
// within a centimetre. Once the fist lets go and moves on, the track stays
// with the object and is no longer carried.
TEST(TrackerPoolTest, CarriesAHeldObjectInTheFistThatLiftsIt) {
  const Rgb8 skin{220, 170, 140};
  struct Outcome {
    bool carried = false;                        // in some frame of the carry
    float carry_error = 0;                       // the largest, in the carry
    float error = std::numeric_limits<float>::infinity();  // once let go
    bool carried_at_end = true;
  };
  auto run = [&](bool carry) {
    TrackerOptions options = TrackerOptions::Annealed();
    options.carry_in_grip = carry;
    TrackerPool pool(options);
    Patch box{{0.0f, 0.0f}, 0.03f, 1.0f, kRed};
    Patch fist{{-0.35f, 0.0f}, 0.04f, 0.97f, skin};  // off to the side
    const Frame first = Render({box});
    pool.Seed(first, PixelsAt(first, 1.0f));
    std::uint64_t sequence = 0;
    auto step = [&](const std::vector<Patch>& patches) {
      Frame f = Render(patches);
      f.sequence = ++sequence;
      pool.Update(f);
      return pool.size() == 1;
    };
    auto error = [&] {
      return (pool.tracks()[0].position - Eigen::Vector3f(box.center.x(), box.center.y(), 1.0f)).norm();
    };
    Outcome out;
    for (int i = 0; i < 12; ++i) step({box});
    for (int i = 1; i <= 10; ++i) {  // the fist closes over it, its right edge at the object's
      fist.center.x() = -0.35f + 0.034f * i;
      step({box, fist});
    }
    for (int i = 0; i < 8; ++i) step({box, fist});
    for (int i = 0; i < 12; ++i) {  // carried off, down and then to the left
      const Eigen::Vector2f move = i < 6 ? Eigen::Vector2f(0.0f, 0.015f) : Eigen::Vector2f(-0.015f, 0.0f);
      box.center += move;
      fist.center += move;
      if (!step({box, fist})) return out;
      out.carried = out.carried || pool.tracks()[0].carried;
      out.carry_error = std::max(out.carry_error, error());
    }
    for (int i = 0; i < 25; ++i) {  // the fist lets go and moves on
      fist.center.x() -= 0.005f;
      if (!step({box, fist})) return out;
    }
    EXPECT_TRUE(pool.DropLost().empty());
    out.error = error();
    out.carried_at_end = pool.tracks()[0].carried;
    return out;
  };
  const Outcome with_grip = run(true);
  EXPECT_TRUE(with_grip.carried);
  EXPECT_LT(with_grip.carry_error, kFollowTolerance);
  EXPECT_LT(with_grip.error, kFollowTolerance);
  EXPECT_FALSE(with_grip.carried_at_end);
  const Outcome alone = run(false);
  EXPECT_FALSE(alone.carried);
  EXPECT_GT(alone.carry_error, 3 * kFollowTolerance) << "the filter alone follows it: the test no longer shows the grip";
  std::printf("carried: %.1f mm at most in the carry, %.1f mm once let go; the filter alone: %.1f and %.1f mm\n",
              1000 * with_grip.carry_error, 1000 * with_grip.error, 1000 * alone.carry_error, 1000 * alone.error);
}

// Issue 4, 2026-12-24: a hand covers three quarters of an object or more,
// and the strip that shows is in its shadow (another shade of its colour, a
// match about 1.5 sigma off). Priced at the default occluded_cost, 2 (as
// much as a match one sigma off in depth and colour), an occluded model
// point costs about as much as a point of that strip: the daemon's filter
// slides its model under the hand, where every point hides, and only
// coasts. Priced at 4, it stays on the object. (The knife the fist lifts in
// the simulated kitchen is lost otherwise: the fingers on its handle make
// the likelihood prefer a turned pose; README, Known gaps, session 28.)
TEST(TrackerPoolTest, AnOccludedPointPricedAboveAFairMatchDoesNotHideTheModel) {
  auto run = [&](float occluded_cost, float cover) {
    TrackerOptions options = TrackerOptions::Annealed();
    options.occluded_cost = occluded_cost;
    TrackerPool pool(options);
    Patch box{{0.0f, 0.0f}, 0.04f, 1.0f, kRed};
    const Patch hand{{-cover, 0.0f}, 0.04f, 0.95f, Rgb8{220, 170, 140}};
    const Frame first = Render({box});
    pool.Seed(first, PixelsAt(first, 1.0f));
    box.color = Rgb8{200, 70, 50};
    Frame frame = Render({box, hand});
    for (int i = 0; i < 30; ++i) {
      frame.sequence = static_cast<std::uint64_t>(i + 1);
      pool.Update(frame);
    }
    EXPECT_TRUE(pool.DropLost().empty());
    struct Outcome {
      float error = std::numeric_limits<float>::infinity(), visible = 0;
      float cost_at_estimate = 0, cost_at_truth = 0;  // the likelihood's (CostAt), on the last frame
    } out;
    if (pool.size() != 1) return out;
    const TrackState s = pool.tracks()[0];
    const Eigen::Vector3f truth(0.0f, 0.0f, 1.0f);  // where it was seeded, unturned
    out.error = (s.position - truth).norm();
    out.visible = s.visible;
    out.cost_at_estimate = pool.CostAt(s.id, frame, s.position, s.orientation).value_or(0);
    out.cost_at_truth = pool.CostAt(s.id, frame, truth, Eigen::Quaternionf::Identity()).value_or(0);
    return out;
  };
  ASSERT_EQ(TrackerOptions::Annealed().occluded_cost, 2.0f);
  for (float cover : {0.02f, 0.015f}) {  // three quarters and four fifths of it covered
    const auto kept = run(4.0f, cover);
    EXPECT_LT(kept.error, kFollowTolerance) << cover;
    EXPECT_GT(kept.visible, TrackerOptions::Annealed().min_visible_fraction) << cover;
    const auto hidden = run(2.0f, cover);
    EXPECT_GT(hidden.error, 2 * kFollowTolerance) << cover << ": priced at 2, it hides under the hand";
    EXPECT_LT(hidden.visible, TrackerOptions::Annealed().min_visible_fraction) << cover;
    // Not a likelihood that prefers the hidden pose: priced at 2 it still
    // fits the true pose better (measured: 305 against 316 and 460), but
    // by too little to hold the particles there, and once the prediction
    // hides the model the filter only coasts (so `anchord evaluate
    // tracking` does not count such a frame as estimate_fits_better).
    EXPECT_LT(hidden.cost_at_truth, hidden.cost_at_estimate) << cover;
  }
}

// CostAt is the filter's likelihood of a pose on the frame it last saw: the
// seeded pose fits better than one 3 cm off or turned half a radian; it has
// nothing to say of a track it does not have, and refuses a frame that is
// not the one last given to Update (a programmer error).
TEST(TrackerPoolTest, CostAtScoresAPoseOnTheLastFrame) {
  TrackerPool pool(TrackerOptions::Annealed());
  const Patch box{{0.0f, 0.0f}, 0.04f, 1.0f, kRed};
  Frame frame = Render({box});
  frame.sequence = 7;
  const TrackId id = pool.Seed(frame, PixelsAt(frame, 1.0f));
  pool.Update(frame);
  const TrackState s = pool.tracks()[0];
  const std::optional<float> here = pool.CostAt(id, frame, s.position, s.orientation);
  const std::optional<float> off = pool.CostAt(id, frame, s.position + Eigen::Vector3f(0.03f, 0.0f, 0.0f), s.orientation);
  ASSERT_TRUE(here.has_value() && off.has_value());
  EXPECT_LT(*here, 0.25f * *off);
  const Eigen::Quaternionf turned(Eigen::AngleAxisf(0.5f, Eigen::Vector3f::UnitX()));
  EXPECT_LT(*here, *pool.CostAt(id, frame, s.position, turned));
  EXPECT_FALSE(pool.CostAt(TrackId(id.value() + 1), frame, s.position, s.orientation).has_value());
  Frame next = frame;
  next.sequence = 8;
  EXPECT_THROW(pool.CostAt(id, next, s.position, s.orientation), ProgrammerError);
}

// A black knife handle has the chromaticity of the skin. The daemon's
// filter (TrackerOptions::Annealed) tells a dark colour from one over 3
// times brighter, so the handle does not match the hand that covers it,
// though it still matches itself twice as brightly lit; and a bright grey
// still matches itself 3.6 times darker (shading), as it is not dark.
// By chromaticity alone, the hand matches the handle.
TEST(TrackerPoolTest, ABlackHandleIsNotTheSkinOfItsChromaticity) {
  const Rgb8 black{30, 24, 20}, lit_black{60, 48, 40}, skin{220, 170, 140};
  const Rgb8 white{240, 240, 240}, shaded_white{60, 60, 60};
  auto footprint = [&](float max_ratio, const Rgb8& learnt, const Rgb8& seen) {
    TrackerOptions options = TrackerOptions::Annealed();
    options.max_brightness_ratio = max_ratio;
    TrackerPool pool(options);
    Patch patch{{0.0f, 0.0f}, 0.04f, 1.0f, learnt};
    const Frame first = Render({patch});
    const TrackId id = pool.Seed(first, PixelsAt(first, 1.0f));
    patch.color = seen;
    return pool.Footprint(id, Render({patch})).size();
  };
  const float ratio = TrackerOptions::Annealed().max_brightness_ratio;
  ASSERT_GT(ratio, 0.0f);
  const std::size_t all = static_cast<std::size_t>(0.9 * TrackerOptions::Annealed().model_points);
  EXPECT_GE(footprint(ratio, black, black), all);
  EXPECT_GE(footprint(ratio, black, lit_black), all);
  EXPECT_EQ(footprint(ratio, black, skin), 0u);
  EXPECT_EQ(footprint(ratio, skin, black), 0u);
  EXPECT_GE(footprint(ratio, white, shaded_white), all);
  EXPECT_GE(footprint(0.0f, black, skin), all) << "by chromaticity alone, the skin is the handle";
}

// A black object at rest, pushed along by a hand of its chromaticity that
// takes its place: the daemon's filter sees the skin contradict it there
// and follows the object; by chromaticity alone the hand fits it where it
// lay, and the track stays behind, held.
TEST(TrackerPoolTest, FollowsABlackObjectThatTheHandPushesAway) {
  auto end_x = [](float max_ratio) {
    TrackerOptions options = TrackerOptions::Annealed();
    options.max_brightness_ratio = max_ratio;
    TrackerPool pool(options);
    Patch box{{0.0f, 0.0f}, 0.04f, 1.0f, Rgb8{30, 24, 20}};
    Patch hand{{-0.08f, 0.0f}, 0.04f, 1.0f, Rgb8{220, 170, 140}};
    const Frame first = Render({box});
    pool.Seed(first, PixelsAt(first, 1.0f));
    for (int i = 0; i < 15; ++i) pool.Update(Render({box}));
    EXPECT_TRUE(pool.tracks()[0].held);
    for (int i = 1; i <= 20; ++i) {
      box.center.x() = 0.005f * i;
      hand.center.x() = box.center.x() - 0.08f;
      pool.Update(Render({box, hand}));
    }
    EXPECT_TRUE(pool.DropLost().empty());
    return pool.size() == 1 ? pool.tracks()[0].position.x() : std::numeric_limits<float>::quiet_NaN();
  };
  EXPECT_NEAR(end_x(TrackerOptions::Annealed().max_brightness_ratio), 0.10f, kFollowTolerance);
  EXPECT_NEAR(end_x(0.0f), 0.0f, kFollowTolerance) << "by chromaticity alone, it stays where it lay";
}

// A thin object the colour of the table (a wooden spoon on a wooden table),
// lifted away: its model still fits the bare table under it within the
// depth noise, and only knowing the table says it is gone. Here the grey
// wall at 1.2 m is the table (its height n·p + d with n towards the camera).
TEST(TrackerPoolTest, TheBareTableWhereAThinObjectLayIsNotIt) {
  const Eigen::Vector4f table(0.0f, 0.0f, -1.0f, 1.2f);
  auto run = [&](const Eigen::Vector4f& plane) {
    TrackerOptions options;
    options.lost_after_frames = 10;
    TrackerPool pool(options);
    const Patch spoon{{0.0f, 0.0f}, 0.04f, 1.188f, Rgb8{120, 120, 120}};  // 1.2 cm above it
    Frame first = Render({spoon});
    pool.Seed(first, PixelsAt(first, 1.188f));
    for (int i = 0; i < 10; ++i) pool.Update(Render({spoon}), plane);
    EXPECT_GT(pool.tracks()[0].support, 0.9f);
    std::vector<TrackId> lost;
    for (int i = 0; i < 12 && lost.empty(); ++i) {
      pool.Update(Render({}), plane);
      lost = pool.DropLost();
    }
    return lost.size();
  };
  EXPECT_EQ(run(table), 1u) << "lifted off the table, its track is lost";
  EXPECT_EQ(run(Eigen::Vector4f::Zero()), 0u) << "without the table, the bare table keeps it";
}

// An object taken away is lost after lost_after_frames unsupported frames.
TEST(TrackerPoolTest, LosesARemovedObject) {
  TrackerOptions options;
  options.lost_after_frames = 10;
  TrackerPool pool(options);
  Frame first = Render({Patch{{0.0f, 0.0f}, 0.04f, 1.0f, kRed}});
  const TrackId id = pool.Seed(first, PixelsAt(first, 1.0f));
  const Frame empty = Render({});
  for (int i = 0; i < 9; ++i) {
    pool.Update(empty);
    EXPECT_TRUE(pool.DropLost().empty()) << "frame " << i;
  }
  pool.Update(empty);
  EXPECT_EQ(pool.DropLost(), std::vector<TrackId>{id});
  EXPECT_EQ(pool.size(), 0u);
}

// Two touching objects of different colours keep their own tracks when one
// slides away from the other (the case where segmentation merges them).
TEST(TrackerPoolTest, KeepsTouchingObjectsApart) {
  TrackerPool pool(TrackerOptions{});
  Patch red{{-0.04f, 0.0f}, 0.04f, 1.0f, kRed};
  Patch blue{{0.04f, 0.0f}, 0.04f, 1.0f, kBlue};
  Frame first = Render({red, blue});
  std::vector<int> red_pixels, blue_pixels;
  for (int i : PixelsAt(first, 1.0f)) (first.colors[i] == kRed ? red_pixels : blue_pixels).push_back(i);
  pool.Seed(first, red_pixels);
  pool.Seed(first, blue_pixels);
  for (int i = 1; i <= 20; ++i) {
    blue.center.x() = 0.04f + 0.005f * i;
    pool.Update(Render({red, blue}));
  }
  const std::vector<TrackState> tracks = pool.tracks();
  ASSERT_EQ(tracks.size(), 2u);
  EXPECT_NEAR(tracks[0].position.x(), -0.04f, kFollowTolerance);
  EXPECT_NEAR(tracks[1].position.x(), 0.14f, kFollowTolerance);
}

TEST(TrackerPoolTest, SameSeedSameTracks) {
  auto run = [] {
    TrackerPool pool(TrackerOptions{});
    Patch box{{0.0f, 0.0f}, 0.04f, 1.0f, kRed};
    Frame first = Render({box});
    pool.Seed(first, PixelsAt(first, 1.0f));
    for (int i = 1; i <= 5; ++i) {
      box.center.x() = 0.01f * i;
      pool.Update(Render({box}));
    }
    return pool.tracks()[0].position;
  };
  EXPECT_EQ(run(), run());
}

}  // namespace
}  // namespace anchoring::perception
