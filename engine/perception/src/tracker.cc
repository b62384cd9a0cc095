#include "anchoring/perception/tracker.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <optional>
#include <system_error>
#include <thread>

#include "anchoring/core/status.h"

namespace anchoring::perception {

namespace {

// splitmix64: a tiny, fast, well-mixed generator. Each track has its own
// state, drawn from TrackerOptions::seed and its id, so that a run is
// reproducible and one track's draws do not depend on the others.
std::uint64_t NextRandom(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

float Uniform(std::uint64_t& state) { return (NextRandom(state) >> 40) * (1.0f / 16777216.0f); }

// Box-Muller; one of the pair is thrown away to keep the code stateless.
float Gaussian(std::uint64_t& state) {
  const float u1 = std::max(Uniform(state), 1e-7f), u2 = Uniform(state);
  return std::sqrt(-2.0f * std::log(u1)) * std::cos(6.2831853f * u2);
}

// The pixel (v * width + u) a camera-frame point projects to; none when it
// is not in front of the camera (5 cm) or falls outside the image.
std::optional<std::size_t> PixelOf(const Frame& frame, const Eigen::Vector3f& p) {
  if (!(p.z() > 0.05f)) return std::nullopt;
  const float fx = static_cast<float>(frame.intrinsics.fx), fy = static_cast<float>(frame.intrinsics.fy);
  const float cx = static_cast<float>(frame.intrinsics.cx), cy = static_cast<float>(frame.intrinsics.cy);
  const int u = static_cast<int>(std::lround(fx * p.x() / p.z() + cx));
  const int v = static_cast<int>(std::lround(fy * p.y() / p.z() + cy));
  if (u < 0 || v < 0 || u >= frame.width || v >= frame.height) return std::nullopt;
  return static_cast<std::size_t>(v) * frame.width + u;
}

Eigen::Vector2f Chroma(const Rgb8& c) {
  const float sum = static_cast<float>(c.r) + c.g + c.b + 1.0f;
  return Eigen::Vector2f(c.r / sum, c.g / sum);
}

// The mean of r, g and b, plus kBrightnessFloor for the sensor's noise in
// the dark (TrackerOptions::max_brightness_ratio).
constexpr float kBrightnessFloor = 10.0f;
float Brightness(const Rgb8& c) { return (static_cast<float>(c.r) + c.g + c.b) / 3.0f + kBrightnessFloor; }

// What tells colours apart besides their chromaticity, in Brightness()
// units (TrackerOptions::dark_brightness and max_brightness_ratio).
struct ColourRule {
  float dark = 0;       // under this, a colour is dark
  float max_ratio = 0;  // 0: chromaticity alone
};

ColourRule ColourRuleOf(const TrackerOptions& o) {
  return ColourRule{o.dark_brightness + kBrightnessFloor, o.max_brightness_ratio};
}

// The squared chromaticity difference between a model point and an
// observation; infinite (no match) when one is dark and the other more than
// max_ratio times brighter.
float ColourDistance2(const Eigen::Vector2f& model_chroma, float model_brightness, const Eigen::Vector2f& seen_chroma,
                      float seen_brightness, const ColourRule& rule) {
  if (rule.max_ratio > 0 && std::min(seen_brightness, model_brightness) < rule.dark &&
      (seen_brightness > rule.max_ratio * model_brightness || model_brightness > rule.max_ratio * seen_brightness))
    return std::numeric_limits<float>::infinity();
  return (seen_chroma - model_chroma).squaredNorm();
}

// The cost of a model point against the frame, and what it says.
enum class Evidence { kInlier, kOutlier, kOccluded, kUnknown };

// A particle: the model's centroid (camera frame) and its rotation about that
// centroid, relative to the model as it was learnt.
struct Pose {
  Eigen::Vector3f t = Eigen::Vector3f::Zero();
  Eigen::Quaternionf q = Eigen::Quaternionf::Identity();
  Eigen::Vector3f pivot = Eigen::Vector3f::Zero();  // carried: the grip's pivot, relative to the centroid, unturned
};

// exp of a rotation vector (axis * angle) as a unit quaternion.
Eigen::Quaternionf ExpRotation(const Eigen::Vector3f& w) {
  const float angle = w.norm();
  if (angle < 1e-9f) return Eigen::Quaternionf::Identity();
  return Eigen::Quaternionf(Eigen::AngleAxisf(angle, w / angle));
}

// log of a unit quaternion as a rotation vector, the short way round.
Eigen::Vector3f LogRotation(Eigen::Quaternionf q) {
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const float s = q.vec().norm();
  if (s < 1e-9f) return Eigen::Vector3f::Zero();
  return q.vec() * (2.0f * std::atan2(s, q.w()) / s);
}

}  // namespace

struct TrackerPool::Filter {
  TrackState state;
  Eigen::Vector3f angular_velocity = Eigen::Vector3f::Zero();      // rotation vector per frame
  std::vector<Eigen::Vector3f> model;   // offsets from the centroid
  std::vector<Eigen::Vector2f> chroma;  // model point colours: chromaticity
  std::vector<float> brightness;        // and Brightness()
  std::vector<Pose> particles;
  std::vector<float> log_weights;
  Eigen::Vector3d still_sum = Eigen::Vector3d::Zero();  // of the estimates since it has been still
  std::uint64_t rng = 0;                                 // its random stream's state
  // The fist that may carry it (TrackerOptions::carry_in_grip).
  struct Grip {
    bool carriable = true;  // not the hand's own track (SetCarriable)
    bool armed = false;     // held, and a fist in contact: its centre is followed
    int settled_frames = 0;  // armed: frames in a row the fist stepped under grip_settle_m
    int armed_frames = 0;    // frames since it was armed
    bool carrying = false;
    int stay_frames = 0;    // carried: frames in a row `stay` fit better than the carried pose
    Pose stay;              // carried: where it would be had the fist let go
    Eigen::Vector3f centre = Eigen::Vector3f::Zero();   // the fist's visible centre
    Eigen::Vector3f step = Eigen::Vector3f::Zero();     // its last step
    Eigen::Vector3f settled_at = Eigen::Vector3f::Zero();
    Eigen::Vector2f chroma = Eigen::Vector2f::Zero();  // its colour
    Pose rest;  // the object's pose when the fist settled: the carry starts from there
  } grip;
};

namespace {

std::vector<TrackerPool::Filter>::const_iterator FindFilter(const std::vector<TrackerPool::Filter>& filters, TrackId id) {
  return std::find_if(filters.begin(), filters.end(), [&](const TrackerPool::Filter& f) { return f.state.id == id; });
}

struct Score {
  float cost = 0;  // sum over model points
  int inliers = 0, visible = 0, occluded = 0;
  int contradicting = 0;  // visible, not clearly in front of the model point, and no inlier: the object is not there
};

constexpr float kTruncation = 9.0f;     // a point costs at most 3 sigma squared
constexpr float kNeutralCost = 2.0f;    // an unknown point (out of view, no depth): no evidence either way
// The grip (TrackerOptions::carry_in_grip). The fist is first found from the
// contact's centroid, further off than its centre moves in a frame: more
// mean-shift iterations than grip_iterations.
constexpr int kFirstMeanShiftIterations = 5;
constexpr int kSettledFrames = 3;  // the fist has settled: this many steps in a row under grip_settle_m
// A contradicted hold carries the object only this many frames after it
// was armed: sooner, what touches it is as likely the object itself.
constexpr int kArmedFramesToCarry = 3;

// The table, when Update was given one. No model point goes into it: each
// was learnt above the segmenter's height cut, so a pose that puts one
// lower is not one the object can have (a flat model sunk into the table
// would fit it). And the bare table seen where a model point stands is
// evidence that the object is not there, however near in depth: a spoon
// lifted off a wooden table leaves wood 1.4 cm under its model, a match in
// depth and colour.
class Table {
 public:
  // `plane`: n·p + d is the height above it; zero when there is none.
  Table(const Eigen::Vector4f& plane, const TrackerOptions& o)
      : plane_(plane),
        known_(o.table_evidence && plane.head<3>().squaredNorm() > 0),
        min_height_(o.table_min_height_m),
        band_(o.table_band_m) {}
  bool Into(const Eigen::Vector3f& model) const { return known_ && Height(model) < min_height_; }
  bool Bare(const Eigen::Vector3f& seen) const { return known_ && Height(seen) < band_; }

 private:
  float Height(const Eigen::Vector3f& p) const { return plane_.head<3>().dot(p) + plane_.w(); }
  Eigen::Vector4f plane_;
  bool known_;
  float min_height_, band_;
};

// The frame as the likelihood reads it. For the search about a model point's
// pixel (search_radius_px > 0) and the grip's mean shift (carry_in_grip),
// prepared once per Update: each pixel's
// chromaticity, and its point with the bare table taken out (NaN). The
// pixel itself is read from the frame: one lookup a point does not pay for
// a whole frame's preparation.
struct Observed {
  const Frame& frame;
  const std::vector<Eigen::Vector2f>& chroma;
  const std::vector<float>& brightness;
  const std::vector<Eigen::Vector3f>& objects;
};

// The fist's centre (TrackerOptions::carry_in_grip): from `c`, the mean of
// the frame's points (not the bare table) within `radius` of it whose
// chromaticity is within `gate` of `chroma`, iterated. It stays where it is
// when fewer than 10 points are found; `mean_chroma`, when given, is set to
// the last mean's colour.
Eigen::Vector3f MeanShift(Eigen::Vector3f c, const Observed& seen, float radius, const Eigen::Vector2f& chroma,
                          float gate, int iterations, Eigen::Vector2f* mean_chroma) {
  const Frame& frame = seen.frame;
  const float fx = static_cast<float>(frame.intrinsics.fx), fy = static_cast<float>(frame.intrinsics.fy);
  const float cx = static_cast<float>(frame.intrinsics.cx), cy = static_cast<float>(frame.intrinsics.cy);
  for (int it = 0; it < iterations; ++it) {
    if (!(c.z() > 0.05f)) return c;
    const int u = static_cast<int>(std::lround(fx * c.x() / c.z() + cx));
    const int v = static_cast<int>(std::lround(fy * c.y() / c.z() + cy));
    const int r = static_cast<int>(std::ceil(fx * radius / std::max(0.1f, c.z() - radius)));
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Vector2d chroma_sum = Eigen::Vector2d::Zero();
    int n = 0;
    for (int vv = std::max(0, v - r); vv <= std::min(frame.height - 1, v + r); ++vv)
      for (int uu = std::max(0, u - r); uu <= std::min(frame.width - 1, u + r); ++uu) {
        const std::size_t q = static_cast<std::size_t>(vv) * frame.width + uu;
        const Eigen::Vector3f& p = seen.objects[q];
        if (!std::isfinite(p.z()) || (p - c).squaredNorm() > radius * radius) continue;
        if ((seen.chroma[q] - chroma).norm() > gate) continue;
        sum += p.cast<double>();
        chroma_sum += seen.chroma[q].cast<double>();
        ++n;
      }
    if (n < 10) return c;
    c = (sum / n).cast<float>();
    if (mean_chroma) *mean_chroma = (chroma_sum / n).cast<float>();
  }
  return c;
}

// The occluders touching the model at `pose`: observed in front of a model
// point by more than occlusion_margin_m and less than grip_contact_m. Their
// count, and (when any) their centroid and mean chromaticity.
int Contact(const TrackerPool::Filter& f, const Pose& pose, const Observed& seen, const TrackerOptions& o,
            Eigen::Vector3f* centroid, Eigen::Vector2f* chroma) {
  const Eigen::Matrix3f rotation = pose.q.toRotationMatrix();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Vector2d chroma_sum = Eigen::Vector2d::Zero();
  int n = 0;
  for (const Eigen::Vector3f& offset : f.model) {
    const Eigen::Vector3f p = pose.t + rotation * offset;
    const std::optional<std::size_t> pixel = PixelOf(seen.frame, p);
    if (!pixel) continue;
    const std::size_t q = *pixel;
    const Eigen::Vector3f& obs = seen.frame.points[q];
    if (std::isfinite(obs.z()) && obs.z() < p.z() - o.occlusion_margin_m && obs.z() > p.z() - o.grip_contact_m) {
      sum += obs.cast<double>();
      chroma_sum += seen.chroma[q].cast<double>();
      ++n;
    }
  }
  if (n > 0) {
    *centroid = (sum / n).cast<float>();
    *chroma = (chroma_sum / n).cast<float>();
  }
  return n;
}

// The grip's pivot: grip_pivot_depth_m behind the fist's visible centre,
// along the camera's ray (the fist wraps the handle).
Eigen::Vector3f Pivot(const Eigen::Vector3f& centre, const TrackerOptions& o) {
  return centre + o.grip_pivot_depth_m * centre.normalized();
}

Score ScoreAt(const TrackerPool::Filter& f, const Pose& pose, const Observed& seen, const TrackerOptions& o,
              const Table& table) {
  const Frame& frame = seen.frame;
  Score s;
  const Eigen::Matrix3f rotation = pose.q.toRotationMatrix();
  const float fx = static_cast<float>(frame.intrinsics.fx), fy = static_cast<float>(frame.intrinsics.fy);
  const float cx = static_cast<float>(frame.intrinsics.cx), cy = static_cast<float>(frame.intrinsics.cy);
  const float inv_d2 = 1.0f / (o.distance_sigma_m * o.distance_sigma_m);
  const float inv_c2 = 1.0f / (o.color_sigma * o.color_sigma);
  // An inlier agrees in depth and colour within 2 sigma: a model sitting on
  // the bare table (a thin object's, once the object is lifted) agrees in
  // depth alone, and must not keep its track alive.
  const float inlier_d2 = 4.0f * o.distance_sigma_m * o.distance_sigma_m;
  const float inlier_c2 = 4.0f * o.color_sigma * o.color_sigma;
  const int radius = o.search_radius_px;
  const ColourRule colours = ColourRuleOf(o);
  for (std::size_t i = 0; i < f.model.size(); ++i) {
    const Eigen::Vector3f p = pose.t + rotation * f.model[i];
    if (!(p.z() > 0.05f)) {
      s.cost += kNeutralCost;
      continue;
    }
    if (table.Into(p)) {  // in or under the table: not a pose it can have (and no hidden one)
      s.cost += 2 * kTruncation;
      ++s.visible;
      ++s.contradicting;
      continue;
    }
    const int u = static_cast<int>(std::lround(fx * p.x() / p.z() + cx));
    const int v = static_cast<int>(std::lround(fy * p.y() / p.z() + cy));
    if (u < 0 || v < 0 || u >= frame.width || v >= frame.height) {
      s.cost += kNeutralCost;
      continue;
    }
    const std::size_t pixel = static_cast<std::size_t>(v) * frame.width + u;
    const Eigen::Vector3f& obs = frame.points[pixel];
    if (!std::isfinite(obs.z())) {
      s.cost += kNeutralCost;
      continue;
    }
    if (obs.z() < p.z() - o.occlusion_margin_m) {  // something in front of the object
      s.cost += o.occluded_cost;
      ++s.occluded;
      continue;
    }
    ++s.visible;
    // The best match within `radius` pixels of the projection: a thin
    // object seen edge-on, or a pose a pixel off, still finds its surface
    // beside the pixel it projects to (the bare table is none).
    const bool bare = table.Bare(obs);
    float d2 = std::numeric_limits<float>::infinity(), c2 = d2, best = 2 * kTruncation;
    bool found = !bare;  // an observation that is not the bare table
    if (!bare) {
      d2 = (obs - p).squaredNorm();
      c2 = ColourDistance2(f.chroma[i], f.brightness[i], Chroma(frame.colors[pixel]), Brightness(frame.colors[pixel]),
                           colours);
      best = std::min(d2 * inv_d2, kTruncation) + std::min(c2 * inv_c2, kTruncation);
    }
    if (radius > 0) {
      const int u0 = std::max(0, u - radius), u1 = std::min(frame.width - 1, u + radius);
      for (int vv = std::max(0, v - radius); vv <= std::min(frame.height - 1, v + radius); ++vv)
        for (int uu = u0; uu <= u1; ++uu) {
          const std::size_t q = static_cast<std::size_t>(vv) * frame.width + uu;
          const float dd = (seen.objects[q] - p).squaredNorm();
          const float cost_d = std::min(dd * inv_d2, kTruncation);
          if (!(cost_d < best)) continue;  // also NaN: no point, or the bare table
          const float cc =
              ColourDistance2(f.chroma[i], f.brightness[i], seen.chroma[q], seen.brightness[q], colours);
          const float c = cost_d + std::min(cc * inv_c2, kTruncation);
          if (c < best) {
            best = c;
            d2 = dd;
            c2 = cc;
            found = true;
          }
        }
    }
    if (!found) {  // the bare table where the object should be
      s.cost += 2 * kTruncation;
      ++s.contradicting;
      continue;
    }
    s.cost += best;
    if (d2 < inlier_d2 && c2 < inlier_c2) ++s.inliers;
    else if (obs.z() >= p.z() - 2.0f * o.distance_sigma_m) ++s.contradicting;  // not a finger on top of it
  }
  return s;
}

// What a frame that the track saw (not occluded) says of it, scored where it
// now stands: how much of it shows, how much of that matches, and the runs of
// unsupported and occluded frames.
void RecordEvidence(TrackState& state, const Score& at, int model_size, const TrackerOptions& o) {
  state.visible = static_cast<float>(at.visible) / std::max(1, model_size);
  state.support = static_cast<float>(at.inliers) / std::max(1, at.visible);
  state.unsupported_frames = state.support < o.min_support ? state.unsupported_frames + 1 : 0;
  state.occluded_frames = 0;
}

void LearnModel(TrackerPool::Filter& f, const Frame& frame, const std::vector<int>& pixels, int model_points,
                std::uint64_t& rng, Eigen::Vector3f* centroid_out) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (int i : pixels) {
    const Eigen::Vector3f& p = frame.points[i];
    if (!std::isfinite(p.z())) continue;
    sum += p.cast<double>();
    ++n;
  }
  ANCHORING_THROW_UNLESS(n > 0, "a cluster with no finite point", pixels.size());
  const Eigen::Vector3f centroid = (sum / n).cast<float>();
  f.model.clear();
  f.chroma.clear();
  f.brightness.clear();
  // A strided sample with a random phase covers the whole cluster evenly.
  const double stride = std::max(1.0, static_cast<double>(pixels.size()) / model_points);
  double at = Uniform(rng) * stride;
  while (at < pixels.size() && static_cast<int>(f.model.size()) < model_points) {
    const int i = pixels[static_cast<std::size_t>(at)];
    at += stride;
    const Eigen::Vector3f& p = frame.points[i];
    if (!std::isfinite(p.z())) continue;
    f.model.push_back(p - centroid);
    f.chroma.push_back(Chroma(frame.colors[i]));
    f.brightness.push_back(Brightness(frame.colors[i]));
  }
  *centroid_out = centroid;
}

}  // namespace

TrackerPool::TrackerPool(TrackerOptions options) : options_(options) {
  ANCHORING_THROW_UNLESS(options_.particles > 0 && options_.model_points > 0 && options_.annealing_layers > 0 &&
                             options_.search_radius_px >= 0 && options_.threads > 0 && options_.grip_iterations > 0,
                         options_.particles, options_.model_points, options_.annealing_layers,
                         options_.search_radius_px, options_.threads, options_.grip_iterations);
}

TrackerPool::~TrackerPool() = default;
TrackerPool::TrackerPool(TrackerPool&&) noexcept = default;
TrackerPool& TrackerPool::operator=(TrackerPool&&) noexcept = default;
std::size_t TrackerPool::size() const { return filters_.size(); }

TrackId TrackerPool::Seed(const Frame& frame, const std::vector<int>& cluster_pixels) {
  const TrackId id(next_id_++);
  Revive(id, frame, cluster_pixels);
  return id;
}

void TrackerPool::Revive(TrackId id, const Frame& frame, const std::vector<int>& cluster_pixels) {
  ANCHORING_THROW_UNLESS(
      std::none_of(filters_.begin(), filters_.end(), [&](const Filter& f) { return f.state.id == id; }),
      "track is live", id.value());
  Filter f;
  f.rng = options_.seed ^ (0xD1B54A32D192ED03ull * id.value());
  Eigen::Vector3f centroid;
  LearnModel(f, frame, cluster_pixels, options_.model_points, f.rng, &centroid);
  f.state.id = id;
  f.state.model_generation = ++models_learnt_;
  f.state.position = centroid;
  f.state.support = 1.0f;
  f.state.visible = 1.0f;
  f.particles.resize(options_.particles);
  f.log_weights.assign(options_.particles, 0.0f);
  for (Pose& p : f.particles) {
    p.t = centroid + options_.motion_sigma_m * Eigen::Vector3f(Gaussian(f.rng), Gaussian(f.rng), Gaussian(f.rng));
    p.q = Eigen::Quaternionf::Identity();
  }
  filters_.push_back(std::move(f));
}

bool TrackerPool::Refresh(TrackId id, const Frame& frame, const std::vector<int>& cluster_pixels) {
  for (Filter& f : filters_) {
    if (f.state.id != id) continue;
    Eigen::Vector3f centroid;
    LearnModel(f, frame, cluster_pixels, options_.model_points, f.rng, &centroid);
    // The new model is learnt as the object stands now: the particles keep
    // their spread about the estimate, re-expressed against it.
    const Eigen::Vector3f shift = centroid - f.state.position;
    const Eigen::Quaternionf unturn = f.state.orientation.conjugate();
    for (Pose& p : f.particles) {
      const Eigen::Vector3f pivot = p.q * p.pivot;  // from the old centroid
      p.t += shift;
      p.q = (p.q * unturn).normalized();
      p.pivot = p.q.conjugate() * (pivot - shift);
    }
    f.state.orientation = Eigen::Quaternionf::Identity();
    // The grip's poses are the old model's: a re-learnt track is neither
    // armed nor carried.
    const bool carriable = f.grip.carriable;
    f.grip = Filter::Grip{};
    f.grip.carriable = carriable;
    f.state.carried = false;
    f.still_sum += f.state.still_frames * shift.cast<double>();
    f.state.position = centroid;
    f.state.rotation_rad = 0.0f;
    f.state.model_generation = ++models_learnt_;
    return true;
  }
  return false;
}

void TrackerPool::Update(const Frame& frame, const Eigen::Vector4f& table_plane) {
  if (!frame.organized()) return;
  table_plane_ = table_plane;
  const Table table(table_plane_, options_);
  updated_sequence_ = frame.sequence;
  prepared_ = options_.search_radius_px == 0 || !filters_.empty();
  if (!filters_.empty() && (options_.search_radius_px > 0 || options_.carry_in_grip)) {
    chroma_.resize(frame.colors.size());
    brightness_.resize(frame.colors.size());
    objects_.resize(frame.points.size());
    const Eigen::Vector3f none = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
    for (std::size_t i = 0; i < frame.points.size(); ++i) {
      chroma_[i] = Chroma(frame.colors[i]);
      brightness_[i] = Brightness(frame.colors[i]);
      const Eigen::Vector3f& p = frame.points[i];
      objects_[i] = std::isfinite(p.z()) && !table.Bare(p) ? p : none;
    }
  }
  const Observed seen{frame, chroma_, brightness_, objects_};
  const int n = options_.particles;
  const float rotation_sigma = options_.track_rotation ? options_.rotation_sigma_rad : 0.0f;
  auto update = [&](Filter& f) {
    ++f.state.age_frames;
    const Pose previous{f.state.position, f.state.orientation};
    const Eigen::Quaternionf turn = ExpRotation(f.angular_velocity);
    const Pose predicted{previous.t + f.state.velocity, (turn * previous.q).normalized()};
    const int model_size = static_cast<int>(f.model.size());
    // Held: still, and nothing here says it moved (see tracker.h). Its
    // filter is not run; the particles wait where they were.
    f.state.held = false;
    Filter::Grip& grip = f.grip;
    if (grip.carrying) {  // a carried object is not held
      f.state.still_frames = 0;
      f.still_sum.setZero();
    }
    bool carry_starts = false;
    if (options_.hold_still && f.state.still_frames >= options_.still_frames_to_hold) {
      const Pose rest{(f.still_sum / f.state.still_frames).cast<float>(), previous.q};
      const Score here = ScoreAt(f, rest, seen, options_, table);
      const bool contradicted =
          here.contradicting > options_.hold_max_contradiction * (here.inliers + here.contradicting);
      if (options_.carry_in_grip && grip.carriable) {
        // A fist in contact with a held object that mostly does not show:
        // follow its centre, and carry the object once it moves.
        Eigen::Vector3f centroid;
        Eigen::Vector2f chroma;
        const int touched = Contact(f, rest, seen, options_, &centroid, &chroma);
        if (!grip.armed) {
          if (touched > 0 && touched >= options_.grip_min_contact * model_size &&
              here.visible < options_.grip_max_visible * model_size) {
            grip.armed = true;
            grip.chroma = chroma;
            grip.centre = grip.settled_at = MeanShift(centroid, seen, options_.grip_radius_m, grip.chroma,
                                                      options_.grip_colour_gate, kFirstMeanShiftIterations, &grip.chroma);
            grip.step.setZero();
            grip.settled_frames = 0;
            grip.armed_frames = 0;
            grip.rest = rest;
          }
        } else {
          const Eigen::Vector3f before = grip.centre;
          grip.centre = MeanShift(grip.centre, seen, options_.grip_radius_m, grip.chroma,
                                  options_.grip_colour_gate, options_.grip_iterations, nullptr);
          grip.step = grip.centre - before;
          ++grip.armed_frames;
          if (2 * touched < options_.grip_min_contact * model_size) {
            grip.armed = false;  // the fist left it
          } else if (grip.settled_frames < kSettledFrames) {  // the hand still arriving: it would drag the object
            grip.settled_frames = grip.step.norm() < options_.grip_settle_m ? grip.settled_frames + 1 : 0;
            grip.settled_at = grip.centre;
            grip.rest = rest;
          } else if ((grip.centre - grip.settled_at).norm() > options_.grip_start_m) {
            carry_starts = true;
          }
        }
        // Contradicted: the fist moved it. Just armed, what touches it is as
        // likely the object itself, lifted (a spoon held a moment too long).
        if (grip.armed && contradicted) {
          if (grip.armed_frames >= kArmedFramesToCarry) carry_starts = true;
          else grip.armed = false;
        }
      }
      if (carry_starts) {
        // Carried from where it lay, about the pivot the fist holds it by.
        grip.carrying = true;
        grip.armed = false;
        grip.stay_frames = 0;
        grip.stay = grip.rest;
        for (Pose& p : f.particles) {
          p.t = grip.rest.t;
          p.q = grip.rest.q;
          p.pivot = p.q.conjugate() * (Pivot(grip.settled_at, options_) - p.t);
        }
      } else if (!contradicted) {
        f.state.held = true;
        f.state.position = rest.t;
        f.state.velocity.setZero();
        f.angular_velocity.setZero();
        const float visible = static_cast<float>(here.visible) / std::max(1, model_size);
        if (visible < options_.min_visible_fraction) {
          f.state.visible = visible;
          ++f.state.occluded_frames;
        } else {
          RecordEvidence(f.state, here, model_size, options_);
        }
        return;
      }
      f.state.still_frames = 0;  // it moves: track it
      f.still_sum.setZero();
    }
    if (grip.carrying && !carry_starts) {  // the fist moves on
      const Eigen::Vector3f before = grip.centre;
      grip.centre = MeanShift(grip.centre + grip.step, seen, options_.grip_radius_m, grip.chroma,
                              options_.grip_colour_gate, options_.grip_iterations, nullptr);
      grip.step = grip.centre - before;
    }
    const Score at_prediction = ScoreAt(f, predicted, seen, options_, table);
    const float visible_fraction =
        static_cast<float>(at_prediction.visible) / std::max(1, model_size);
    // Pinned: carried while little of it shows; it turns about the pivot.
    const bool pinned = grip.carrying && visible_fraction < options_.grip_pin_visible;
    const Eigen::Vector3f pivot = Pivot(grip.centre, options_);
    if (visible_fraction < options_.min_visible_fraction && !grip.carrying) {
      // Occluded: coast on the damped velocity, keep the particle cloud with it.
      f.state.position = predicted.t;
      f.state.orientation = predicted.q;
      for (Pose& p : f.particles) {
        p.t += f.state.velocity;
        p.q = (turn * p.q).normalized();
      }
      f.state.velocity *= options_.velocity_damping;
      f.angular_velocity *= options_.velocity_damping;
      f.state.visible = visible_fraction;
      ++f.state.occluded_frames;
      return;
    }
    // A step of `drift` and `turn` plus a random walk of `scale` times the
    // motion model's; the rotation turns the model about its centroid.
    // Pinned, the centroid follows from the turn about the pivot, with
    // grip_noise_m of noise, and the turn's walk is grip_rotation_ratio wider.
    const float turn_sigma = pinned ? options_.grip_rotation_ratio * rotation_sigma : rotation_sigma;
    auto walk = [&](Pose& p, const Eigen::Vector3f& drift, const Eigen::Quaternionf& turn_by, float scale) {
      if (!pinned)
        p.t += drift + scale * options_.motion_sigma_m * Eigen::Vector3f(Gaussian(f.rng), Gaussian(f.rng), Gaussian(f.rng));
      if (turn_sigma > 0)
        p.q = (ExpRotation(scale * turn_sigma * Eigen::Vector3f(Gaussian(f.rng), Gaussian(f.rng), Gaussian(f.rng))) *
               turn_by * p.q)
                  .normalized();
      if (pinned)
        p.t = pivot - p.q * p.pivot +
              scale * options_.grip_noise_m * Eigen::Vector3f(Gaussian(f.rng), Gaussian(f.rng), Gaussian(f.rng));
    };
    // Predict: constant (damped) linear and angular velocity plus the walk.
    for (Pose& p : f.particles) walk(p, f.state.velocity, turn, 1.0f);
    // Weigh and resample, annealed (Deutscher, Blake and Reid 2000): the
    // first layers weigh at a higher temperature and each next one searches
    // about the survivors with a narrower walk, so that a fast turn (a
    // stirred spoon turns 0.15-0.27 rad a frame) is found and then fitted.
    // The last layer's temperature keeps ~30 points' worth of sharpness
    // whatever the model size, so that the weights do not collapse onto one
    // particle; its weighted mean is the estimate.
    const float temperature = std::max(1.0f, model_size / 30.0f);
    std::vector<float> w(n);
    for (int layer = 0; layer < options_.annealing_layers; ++layer) {
      const int above_last = options_.annealing_layers - 1 - layer;
      if (layer > 0) {  // a narrower walk about the survivors
        const float scale = std::pow(options_.annealing_walk_ratio, static_cast<float>(layer));
        for (Pose& p : f.particles) walk(p, Eigen::Vector3f::Zero(), Eigen::Quaternionf::Identity(), scale);
      }
      const float layer_temperature =
          temperature * std::pow(options_.annealing_temperature_ratio, static_cast<float>(above_last));
      float best = -std::numeric_limits<float>::infinity();
      int best_index = 0;
      for (int i = 0; i < n; ++i) {
        f.log_weights[i] = -0.5f * ScoreAt(f, f.particles[i], seen, options_, table).cost / layer_temperature;
        if (f.log_weights[i] > best) {
          best = f.log_weights[i];
          best_index = i;
        }
      }
      double total = 0;
      for (int i = 0; i < n; ++i) total += (w[i] = std::exp(f.log_weights[i] - best));
      if (above_last == 0) {
        // The weighted mean pose; quaternions are averaged on the best one's
        // hemisphere (a good approximation for a concentrated cloud).
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        Eigen::Vector4d mean_q = Eigen::Vector4d::Zero();
        const Eigen::Quaternionf& reference = f.particles[best_index].q;
        for (int i = 0; i < n; ++i) {
          const double wi = w[i] / total;
          mean += wi * f.particles[i].t.cast<double>();
          const float sign = f.particles[i].q.dot(reference) < 0 ? -1.0f : 1.0f;
          mean_q += wi * (sign * f.particles[i].q.coeffs()).cast<double>();
        }
        f.state.position = mean.cast<float>();
        f.state.orientation = Eigen::Quaternionf(mean_q.cast<float>().normalized());
      }
      // Systematic resampling.
      std::vector<Pose> resampled(n);
      const double step = total / n;
      double target = Uniform(f.rng) * step, cumulative = w[0];
      for (int i = 0, j = 0; i < n; ++i) {
        while (cumulative < target && j + 1 < n) cumulative += w[++j];
        resampled[i] = f.particles[j];
        target += step;
      }
      f.particles.swap(resampled);
    }
    Score at_estimate = ScoreAt(f, Pose{f.state.position, f.state.orientation}, seen, options_, table);
    bool let_go = false;
    if (grip.carrying) {
      // It shows: the pivot follows the estimate.
      if (!pinned)
        for (Pose& p : f.particles) p.pivot = p.q.conjugate() * (pivot - p.t);
      // Let go: the object stays where it was while the fist moves on.
      // `stay` is the last carried pose that fit at least as well as the
      // next one: while the fist drags the carried pose off an object it
      // let go, `stay` keeps to the object.
      const Score stay = ScoreAt(f, grip.stay, seen, options_, table);
      if (stay.cost < at_estimate.cost) {
        ++grip.stay_frames;
      } else {
        grip.stay_frames = 0;
        grip.stay = Pose{f.state.position, f.state.orientation};
      }
      if (grip.stay_frames >= options_.grip_release_frames &&
          stay.visible >= options_.grip_release_visible * model_size) {
        grip.carrying = false;
        let_go = true;
        for (Pose& p : f.particles) {  // the cloud's spread, about where it stays
          p.t += grip.stay.t - f.state.position;
          p.q = grip.stay.q;
        }
        f.state.position = grip.stay.t;
        f.state.orientation = grip.stay.q;
        at_estimate = stay;
      }
    }
    f.state.carried = grip.carrying;
    if (grip.carrying && at_estimate.visible < options_.min_visible_fraction * model_size) {
      // Carried out of sight, in the fist: occluded, not unsupported.
      f.state.visible = static_cast<float>(at_estimate.visible) / std::max(1, model_size);
      ++f.state.occluded_frames;
    } else {
      RecordEvidence(f.state, at_estimate, model_size, options_);
    }
    // Still: the estimate stays within still_radius_m of its mean since it
    // has been still (the filter's own jitter is a few millimetres a frame).
    const bool still = f.state.still_frames == 0 ||
                       (f.state.position.cast<double>() - f.still_sum / f.state.still_frames).norm() < options_.still_radius_m;
    if (!still) {
      f.state.still_frames = 0;
      f.still_sum.setZero();
    }
    ++f.state.still_frames;
    f.still_sum += f.state.position.cast<double>();
    f.state.velocity = options_.velocity_damping * (f.state.position - previous.t);
    f.angular_velocity = options_.velocity_damping * LogRotation(f.state.orientation * previous.q.conjugate());
    if (let_go) {  // it stays where the fist left it
      f.state.velocity.setZero();
      f.angular_velocity.setZero();
    }
    f.state.rotation_rad = LogRotation(f.state.orientation).norm();
  };
  // The filters are independent (each draws from its own random stream and
  // reads the frame alone), so `threads` of them run at once, with the same
  // result as one after the other.
  const std::size_t threads = std::min<std::size_t>(options_.threads, filters_.size());
  if (threads <= 1) {
    for (Filter& f : filters_) update(f);
    return;
  }
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t i = next++; i < filters_.size(); i = next++) update(filters_[i]);
  };
  std::vector<std::jthread> helpers;
  for (std::size_t k = 1; k < threads; ++k) {
    try {
      helpers.emplace_back(work);
    } catch (const std::system_error&) {  // no thread to be had: this one does the rest
      break;
    }
  }
  work();
}

std::vector<TrackId> TrackerPool::DropLost() {
  std::vector<TrackId> lost;
  std::erase_if(filters_, [&](const Filter& f) {
    if (f.state.unsupported_frames < options_.lost_after_frames &&
        f.state.occluded_frames < options_.lost_after_occluded_frames)
      return false;
    lost.push_back(f.state.id);
    return true;
  });
  return lost;
}

void TrackerPool::SetCarriable(TrackId id, bool carriable) {
  for (Filter& f : filters_) {
    if (f.state.id != id) continue;
    f.grip.carriable = carriable;
    if (!carriable) f.grip.carrying = f.grip.armed = f.state.carried = false;
  }
}

bool TrackerPool::Drop(TrackId id) {
  return std::erase_if(filters_, [&](const Filter& f) { return f.state.id == id; }) > 0;
}

std::vector<int> TrackerPool::Footprint(TrackId id, const Frame& frame) const {
  std::vector<int> pixels;
  const auto it = FindFilter(filters_, id);
  if (it == filters_.end() || !frame.organized()) return pixels;
  const float max_d2 = options_.footprint_distance_m * options_.footprint_distance_m;
  const float max_c2 = 4.0f * options_.color_sigma * options_.color_sigma;
  const Table table(table_plane_, options_);
  const ColourRule colours = ColourRuleOf(options_);
  pixels.reserve(it->model.size());
  const Eigen::Matrix3f rotation = it->state.orientation.toRotationMatrix();
  for (const Eigen::Vector3f& offset : it->model) {
    const Eigen::Vector3f p = it->state.position + rotation * offset;
    const std::optional<std::size_t> projected = PixelOf(frame, p);
    if (!projected) continue;
    const int pixel = static_cast<int>(*projected);
    const std::size_t i = static_cast<std::size_t>(&offset - it->model.data());
    const Eigen::Vector3f& obs = frame.points[pixel];
    if (std::isfinite(obs.z()) && (obs - p).squaredNorm() <= max_d2 &&
        ColourDistance2(it->chroma[i], it->brightness[i], Chroma(frame.colors[pixel]), Brightness(frame.colors[pixel]),
                        colours) <= max_c2 &&
        !table.Bare(obs))
      pixels.push_back(pixel);
  }
  return pixels;
}

std::optional<float> TrackerPool::CostAt(TrackId id, const Frame& frame, const Eigen::Vector3f& position,
                                         const Eigen::Quaternionf& orientation) const {
  const auto it = FindFilter(filters_, id);
  ANCHORING_THROW_UNLESS(updated_sequence_ == frame.sequence && frame.organized(), "not the frame last given to Update",
                         frame.sequence, updated_sequence_.value_or(0));
  if (it == filters_.end() || !prepared_) return std::nullopt;
  const Observed seen{frame, chroma_, brightness_, objects_};
  return ScoreAt(*it, Pose{position, orientation.normalized()}, seen, options_, Table(table_plane_, options_)).cost;
}

std::vector<TrackState> TrackerPool::tracks() const {
  std::vector<TrackState> out;
  out.reserve(filters_.size());
  for (const Filter& f : filters_) out.push_back(f.state);
  return out;
}

}  // namespace anchoring::perception
