#include "anchoring/perception/tracker.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "anchoring/core/status.h"

namespace anchoring::perception {

namespace {

// splitmix64: a tiny, fast, well-mixed generator; the whole pool shares one
// state so that a run is reproducible from TrackerOptions::seed.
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

Eigen::Vector2f Chroma(const Rgb8& c) {
  const float sum = static_cast<float>(c.r) + c.g + c.b + 1.0f;
  return Eigen::Vector2f(c.r / sum, c.g / sum);
}

// The cost of a model point against the frame, and what it says.
enum class Evidence { kInlier, kOutlier, kOccluded, kUnknown };

}  // namespace

struct TrackerPool::Filter {
  TrackState state;
  std::vector<Eigen::Vector3f> model;   // offsets from the centroid
  std::vector<Eigen::Vector2f> chroma;  // model point colours
  std::vector<Eigen::Vector3f> particles;
  std::vector<float> log_weights;
};

namespace {

struct Score {
  float cost = 0;  // sum over model points
  int inliers = 0, visible = 0, occluded = 0;
};

constexpr float kTruncation = 9.0f;     // a point costs at most 3 sigma squared
constexpr float kNeutralCost = 2.0f;    // an occluded or unknown point: no evidence either way

Score ScoreAt(const TrackerPool::Filter& f, const Eigen::Vector3f& centroid, const Frame& frame,
              const TrackerOptions& o) {
  Score s;
  const float fx = static_cast<float>(frame.intrinsics.fx), fy = static_cast<float>(frame.intrinsics.fy);
  const float cx = static_cast<float>(frame.intrinsics.cx), cy = static_cast<float>(frame.intrinsics.cy);
  const float inv_d2 = 1.0f / (o.distance_sigma_m * o.distance_sigma_m);
  const float inv_c2 = 1.0f / (o.color_sigma * o.color_sigma);
  // An inlier agrees in depth and colour within 2 sigma: a model sitting on
  // the bare table (a thin object's, once the object is lifted) agrees in
  // depth alone, and must not keep its track alive.
  const float inlier_d2 = 4.0f * o.distance_sigma_m * o.distance_sigma_m;
  const float inlier_c2 = 4.0f * o.color_sigma * o.color_sigma;
  for (std::size_t i = 0; i < f.model.size(); ++i) {
    const Eigen::Vector3f p = centroid + f.model[i];
    if (!(p.z() > 0.05f)) {
      s.cost += kNeutralCost;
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
      s.cost += kNeutralCost;
      ++s.occluded;
      continue;
    }
    ++s.visible;
    const float d2 = (obs - p).squaredNorm();
    const float c2 = (Chroma(frame.colors[pixel]) - f.chroma[i]).squaredNorm();
    s.cost += std::min(d2 * inv_d2, kTruncation) + std::min(c2 * inv_c2, kTruncation);
    if (d2 < inlier_d2 && c2 < inlier_c2) ++s.inliers;
  }
  return s;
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
  }
  *centroid_out = centroid;
}

}  // namespace

TrackerPool::TrackerPool(TrackerOptions options) : options_(options), rng_state_(options.seed) {
  ANCHORING_THROW_UNLESS(options_.particles > 0 && options_.model_points > 0, options_.particles,
                         options_.model_points);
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
  Eigen::Vector3f centroid;
  LearnModel(f, frame, cluster_pixels, options_.model_points, rng_state_, &centroid);
  f.state.id = id;
  f.state.position = centroid;
  f.state.support = 1.0f;
  f.state.visible = 1.0f;
  f.particles.resize(options_.particles);
  f.log_weights.assign(options_.particles, 0.0f);
  for (Eigen::Vector3f& p : f.particles)
    p = centroid + options_.motion_sigma_m * Eigen::Vector3f(Gaussian(rng_state_), Gaussian(rng_state_), Gaussian(rng_state_));
  filters_.push_back(std::move(f));
}

bool TrackerPool::Refresh(TrackId id, const Frame& frame, const std::vector<int>& cluster_pixels) {
  for (Filter& f : filters_) {
    if (f.state.id != id) continue;
    Eigen::Vector3f centroid;
    LearnModel(f, frame, cluster_pixels, options_.model_points, rng_state_, &centroid);
    const Eigen::Vector3f shift = centroid - f.state.position;
    for (Eigen::Vector3f& p : f.particles) p += shift;
    f.state.position = centroid;
    return true;
  }
  return false;
}

void TrackerPool::Update(const Frame& frame) {
  if (!frame.organized()) return;
  const int n = options_.particles;
  for (Filter& f : filters_) {
    ++f.state.age_frames;
    const Eigen::Vector3f previous = f.state.position;
    const Eigen::Vector3f predicted = previous + f.state.velocity;
    const Score at_prediction = ScoreAt(f, predicted, frame, options_);
    const int model_size = static_cast<int>(f.model.size());
    const float visible_fraction =
        static_cast<float>(at_prediction.visible) / std::max(1, model_size);
    if (visible_fraction < options_.min_visible_fraction) {
      // Occluded: coast on the damped velocity, keep the particle cloud with it.
      f.state.position = predicted;
      for (Eigen::Vector3f& p : f.particles) p += f.state.velocity;
      f.state.velocity *= options_.velocity_damping;
      f.state.visible = visible_fraction;
      ++f.state.occluded_frames;
      continue;
    }
    // Predict: constant velocity plus a random walk.
    for (Eigen::Vector3f& p : f.particles)
      p += f.state.velocity +
           options_.motion_sigma_m * Eigen::Vector3f(Gaussian(rng_state_), Gaussian(rng_state_), Gaussian(rng_state_));
    // Weigh. The temperature keeps ~30 points' worth of sharpness whatever the
    // model size, so that the weights do not collapse onto one particle.
    const float temperature = std::max(1.0f, model_size / 30.0f);
    float best = -std::numeric_limits<float>::infinity();
    for (int i = 0; i < n; ++i) {
      f.log_weights[i] = -0.5f * ScoreAt(f, f.particles[i], frame, options_).cost / temperature;
      best = std::max(best, f.log_weights[i]);
    }
    std::vector<float> w(n);
    double total = 0;
    for (int i = 0; i < n; ++i) total += (w[i] = std::exp(f.log_weights[i] - best));
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int i = 0; i < n; ++i) mean += (w[i] / total) * f.particles[i].cast<double>();
    f.state.position = mean.cast<float>();
    // Systematic resampling.
    std::vector<Eigen::Vector3f> resampled(n);
    const double step = total / n;
    double target = Uniform(rng_state_) * step, cumulative = w[0];
    for (int i = 0, j = 0; i < n; ++i) {
      while (cumulative < target && j + 1 < n) cumulative += w[++j];
      resampled[i] = f.particles[j];
      target += step;
    }
    f.particles.swap(resampled);

    const Score at_estimate = ScoreAt(f, f.state.position, frame, options_);
    f.state.visible = static_cast<float>(at_estimate.visible) / std::max(1, model_size);
    f.state.support = static_cast<float>(at_estimate.inliers) / std::max(1, at_estimate.visible);
    f.state.unsupported_frames = f.state.support < options_.min_support ? f.state.unsupported_frames + 1 : 0;
    f.state.occluded_frames = 0;
    f.state.velocity = options_.velocity_damping * (f.state.position - previous);
  }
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

bool TrackerPool::Drop(TrackId id) {
  return std::erase_if(filters_, [&](const Filter& f) { return f.state.id == id; }) > 0;
}

std::vector<int> TrackerPool::Footprint(TrackId id, const Frame& frame) const {
  std::vector<int> pixels;
  const auto it = std::find_if(filters_.begin(), filters_.end(), [&](const Filter& f) { return f.state.id == id; });
  if (it == filters_.end() || !frame.organized()) return pixels;
  const float fx = static_cast<float>(frame.intrinsics.fx), fy = static_cast<float>(frame.intrinsics.fy);
  const float cx = static_cast<float>(frame.intrinsics.cx), cy = static_cast<float>(frame.intrinsics.cy);
  const float max_d2 = options_.footprint_distance_m * options_.footprint_distance_m;
  const float max_c2 = 4.0f * options_.color_sigma * options_.color_sigma;
  pixels.reserve(it->model.size());
  for (const Eigen::Vector3f& offset : it->model) {
    const Eigen::Vector3f p = it->state.position + offset;
    if (!(p.z() > 0.05f)) continue;
    const int u = static_cast<int>(std::lround(fx * p.x() / p.z() + cx));
    const int v = static_cast<int>(std::lround(fy * p.y() / p.z() + cy));
    if (u < 0 || v < 0 || u >= frame.width || v >= frame.height) continue;
    const int pixel = v * frame.width + u;
    const Eigen::Vector3f& obs = frame.points[pixel];
    if (std::isfinite(obs.z()) && (obs - p).squaredNorm() <= max_d2 &&
        (Chroma(frame.colors[pixel]) - it->chroma[&offset - it->model.data()]).squaredNorm() <= max_c2)
      pixels.push_back(pixel);
  }
  return pixels;
}

std::vector<TrackState> TrackerPool::tracks() const {
  std::vector<TrackState> out;
  out.reserve(filters_.size());
  for (const Filter& f : filters_) out.push_back(f.state);
  return out;
}

}  // namespace anchoring::perception
