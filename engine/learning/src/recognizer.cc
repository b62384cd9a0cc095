#include "anchoring/learning/recognizer.h"

#include <algorithm>
#include <cmath>

namespace anchoring::learning {

namespace {

using Vec6 = Eigen::Matrix<float, 6, 1>;

// Where a track was at time `t`: linear between its samples, clamped to the
// first and last.
Eigen::Vector3f PositionAt(const std::deque<std::pair<double, Eigen::Vector3f>>& samples, double t) {
  if (t <= samples.front().first) return samples.front().second;
  for (std::size_t i = 1; i < samples.size(); ++i) {
    if (samples[i].first >= t) {
      const auto& [t0, p0] = samples[i - 1];
      const auto& [t1, p1] = samples[i];
      const float w = static_cast<float>((t - t0) / (t1 - t0));
      return (1 - w) * p0 + w * p1;
    }
  }
  return samples.back().second;
}

Vec6 Stack(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  Vec6 v;
  v.head<3>() = a;
  v.tail<3>() = b;
  return v;
}

}  // namespace

std::vector<bool> MovingSamples(const std::vector<double>& t, const std::vector<Eigen::Vector3f>& p,
                                const RecognizerOptions& options) {
  ANCHORING_THROW_UNLESS(t.size() == p.size(), t.size(), p.size());
  std::vector<bool> moving(t.size(), false);
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (t[k] - t.front() < 0.5 * options.move_window_s) continue;
    for (std::size_t j = k; j-- > 0 && t[j] >= t[k] - options.move_window_s;)
      if ((p[k] - p[j]).norm() > options.move_threshold_m) {
        moving[k] = true;
        break;
      }
  }
  return moving;
}

int PairRecognition::label() const {
  if (averaged == 0 || mean.size() == 0) return -1;
  Eigen::Index best = 0;
  mean.maxCoeff(&best);
  return static_cast<int>(best);
}

const char* RecognizerEventName(RecognizerEvent::Kind kind) {
  switch (kind) {
    case RecognizerEvent::Kind::kStart: return "start";
    case RecognizerEvent::Kind::kChange: return "change";
    case RecognizerEvent::Kind::kEnd: return "end";
  }
  return "?";
}

std::vector<RecognizerEvent> ActionRecognizer::ContinueFrom(ActionRecognizer& previous, double t) {
  std::vector<RecognizerEvent> ended = previous.Restart(t);
  if (previous.model_->classes == model_->classes) {
    finished_ = previous.finished_;
    while (finished_.size() > options_.keep_finished) finished_.pop_front();
  }
  next_id_ = std::max(next_id_, previous.next_id_);
  return ended;
}

std::vector<RecognizerEvent> ActionRecognizer::Restart(double t) {
  std::vector<RecognizerEvent> ended;
  for (Pair& pair : pairs_) {
    pair.out.end = t;
    if (pair.announced < 0) continue;  // never announced: nobody heard of it
    ended.push_back({RecognizerEvent::Kind::kEnd, pair.out});
    finished_.push_back(pair.out);
    while (finished_.size() > options_.keep_finished) finished_.pop_front();
  }
  pairs_.clear();
  tracks_.clear();
  return ended;
}

ActionRecognizer::ActionRecognizer(std::shared_ptr<const LoadedModel> model, RecognizerOptions options)
    : model_(std::move(model)), options_(std::move(options)) {
  ANCHORING_THROW_UNLESS(model_ && model_->model, "ActionRecognizer needs a fitted model");
  const Preprocessing& p = model_->preprocessing;
  ANCHORING_THROW_UNLESS(p.rate_hz > 0 && p.mean.size() == SignalsWidth(p.signals) &&
                             model_->model->input_width() == SignalsWidth(p.signals),
                         "the model's preprocessing does not match its input", p.mean.size(),
                         model_->model->input_width());
  ANCHORING_THROW_UNLESS(options_.move_window_s > 0 && options_.end_after_still_s > 0, options_.move_window_s);
}

bool ActionRecognizer::Ignored(const std::string& category) const {
  return std::find(options_.ignored_categories.begin(), options_.ignored_categories.end(), category) !=
         options_.ignored_categories.end();
}

std::vector<PairRecognition> ActionRecognizer::live() const {
  std::vector<PairRecognition> out;
  for (const Pair& p : pairs_) out.push_back(p.out);
  return out;
}

void ActionRecognizer::Sample(Pair& pair, const Vec6& raw) {
  const Preprocessing& p = model_->preprocessing;
  const float limit = p.velocity_limit;
  Vec6 pos = raw;
  pos.head<3>() -= pair.origin;
  pos.tail<3>() -= pair.origin;
  const Vec6 vel = pair.prev_pos ? Vec6((pos - *pair.prev_pos).cwiseMax(-limit).cwiseMin(limit)) : Vec6::Zero();
  const Vec6 acc = pair.prev_vel ? Vec6((vel - *pair.prev_vel).cwiseMax(-limit).cwiseMin(limit)) : Vec6::Zero();
  pair.prev_pos = pos;
  pair.prev_vel = vel;
  Eigen::MatrixXf x(1, SignalsWidth(p.signals));
  switch (p.signals) {
    case Signals::kPos: x << pos.transpose(); break;
    case Signals::kVel: x << vel.transpose(); break;
    case Signals::kAcc: x << acc.transpose(); break;
    case Signals::kPosVel: x << pos.transpose(), vel.transpose(); break;
    case Signals::kPosVelAcc: x << pos.transpose(), vel.transpose(), acc.transpose(); break;
  }
  const Eigen::VectorXf probabilities = model_->model->Step(*pair.state, Normalise(x, p).row(0).transpose());
  PairRecognition& out = pair.out;
  out.current = probabilities;
  if (out.samples == 0) out.mean = Eigen::VectorXf::Zero(probabilities.size());
  ++out.samples;
  if (!pair.moving) return;
  ++out.averaged;
  out.mean += (probabilities - out.mean) / static_cast<float>(out.averaged);
}

// Resamples as Features() does: sample k at start + k / rate, linear between
// the two inputs around it.
void ActionRecognizer::Feed(Pair& pair, double t, const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  const double step = 1.0 / model_->preprocessing.rate_hz;
  const double start = pair.out.start;
  if (pair.out.samples == 0 && pair.next_sample == 0) {
    // The first input is the first sample and the origin.
    pair.origin = a;
    pair.prev_t = t;
    pair.prev_a = a;
    pair.prev_b = b;
    pair.next_sample = 1;
    Sample(pair, Stack(a, b));
    pair.out.last = t;
    return;
  }
  if (!(t > pair.prev_t)) return;
  const double span = t - pair.prev_t;
  while (pair.next_sample * step <= (t - start) + 1e-9 * step) {
    const double s = start + pair.next_sample * step;
    const float w = static_cast<float>(std::clamp((s - pair.prev_t) / span, 0.0, 1.0));
    const Eigen::Vector3f at_a = (1 - w) * pair.prev_a + w * a, at_b = (1 - w) * pair.prev_b + w * b;
    Sample(pair, Stack(at_a, at_b));
    pair.next_sample += 1;
  }
  pair.prev_t = t;
  pair.prev_a = a;
  pair.prev_b = b;
  pair.out.last = t;
}

std::vector<RecognizerEvent> ActionRecognizer::Update(double t, const std::vector<ObjectPosition>& objects) {
  // 1. Each anchor's recent positions, and whether it moves.
  const double keep = options_.move_window_s + options_.end_after_still_s;
  std::map<std::string, const ObjectPosition*> seen;
  for (const ObjectPosition& o : objects) {
    seen[o.id] = &o;
    Track& track = tracks_[o.id];
    track.category = o.category;
    track.samples.emplace_back(t, o.position);
    track.last_seen = t;
    while (track.samples.size() > 1 && track.samples.front().first < t - keep) track.samples.pop_front();
    // Moving: farther than the threshold from any of its positions in the
    // window (a stirring spoon comes back near where it was a turn ago, but
    // not everywhere), once the window is mostly covered.
    const bool covered = t - track.samples.front().first >= 0.5 * options_.move_window_s;
    for (const auto& [ts, p] : track.samples) {
      if (ts < t - options_.move_window_s) continue;
      if (covered && (o.position - p).norm() > options_.move_threshold_m) {
        track.last_moved = t;
        break;
      }
    }
  }
  std::erase_if(tracks_, [&](const auto& entry) { return entry.second.last_seen < t - keep; });

  std::vector<RecognizerEvent> events;
  auto announce = [&](Pair& pair) {
    const int label = pair.out.label();
    if (pair.out.samples < options_.min_samples || label == pair.announced) return;
    events.push_back({pair.announced < 0 ? RecognizerEvent::Kind::kStart : RecognizerEvent::Kind::kChange, pair.out});
    pair.announced = label;
  };

  // 2. The live pairs take this frame's positions (an absent anchor holds its
  // last one), and end when both are still or one is gone.
  for (Pair& pair : pairs_) {
    const auto ta = tracks_.find(pair.out.a), tb = tracks_.find(pair.out.b);
    const Eigen::Vector3f a = seen.count(pair.out.a) ? seen[pair.out.a]->position : pair.prev_a;
    const Eigen::Vector3f b = seen.count(pair.out.b) ? seen[pair.out.b]->position : pair.prev_b;
    pair.moving = false;
    for (const auto& track : {ta, tb}) pair.moving |= track != tracks_.end() && track->second.last_moved == t;
    Feed(pair, t, a, b);
    announce(pair);
    const bool gone = ta == tracks_.end() || tb == tracks_.end() ||
                      t - ta->second.last_seen > options_.end_after_still_s ||
                      t - tb->second.last_seen > options_.end_after_still_s;
    const bool still = !gone && t - std::max(ta->second.last_moved, tb->second.last_moved) > options_.end_after_still_s;
    if (gone || still) pair.out.end = t;
  }
  for (Pair& pair : pairs_) {
    if (!pair.out.end) continue;
    if (pair.announced >= 0) {
      events.push_back({RecognizerEvent::Kind::kEnd, pair.out});
      finished_.push_back(pair.out);
      while (finished_.size() > options_.keep_finished) finished_.pop_front();
    }
  }
  std::erase_if(pairs_, [](const Pair& p) { return p.out.end.has_value(); });

  // 3. New pairs: an anchor that moves now and is in no live pair, with each
  // anchor near it then.
  auto in_pair = [&](const std::string& id) {
    return std::any_of(pairs_.begin(), pairs_.end(), [&](const Pair& p) { return p.out.a == id || p.out.b == id; });
  };
  for (const ObjectPosition& mover : objects) {
    const Track& track = tracks_.at(mover.id);
    if (track.last_moved != t || Ignored(mover.category) || in_pair(mover.id)) continue;
    double t0 = t;
    for (const auto& [ts, p] : track.samples)
      if (ts >= t - options_.move_window_s) {
        t0 = ts;
        break;
      }
    const Eigen::Vector3f at_start = PositionAt(track.samples, t0);
    std::vector<std::pair<float, const ObjectPosition*>> near;
    for (const ObjectPosition& other : objects) {
      if (other.id == mover.id || Ignored(other.category)) continue;
      const float d = (PositionAt(tracks_.at(other.id).samples, t0) - at_start).norm();
      if (d <= options_.pair_radius_m) near.emplace_back(d, &other);
    }
    std::sort(near.begin(), near.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    for (const auto& [d, other] : near) {
      if (pairs_.size() >= options_.max_pairs) break;
      Pair pair;
      pair.out.action_id = next_id_++;
      pair.out.a = mover.id;
      pair.out.b = other->id;
      pair.out.start = t0;
      pair.state = model_->model->Start();
      // Replay the window's samples of the mover, so the onset is included.
      const Track& partner = tracks_.at(other->id);
      for (const auto& [ts, p] : track.samples)
        if (ts >= t0) Feed(pair, ts, p, PositionAt(partner.samples, ts));
      announce(pair);
      pairs_.push_back(std::move(pair));
    }
  }
  return events;
}

}  // namespace anchoring::learning
