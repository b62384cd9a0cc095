#include "anchoring/anchors/anchorer.h"

#include <algorithm>
#include <tuple>

#include "anchoring/anchors/matching.h"
#include "anchoring/core/status.h"

namespace anchoring::anchors {

std::string MakeSymbol(const std::string& category, std::uint64_t number) {
  std::string symbol = category.empty() ? "object" : category;
  std::replace(symbol.begin(), symbol.end(), '_', '-');
  std::replace(symbol.begin(), symbol.end(), ' ', '-');
  return symbol + "-" + std::to_string(number);
}

std::string CategoryOfSymbol(const std::string& symbol) {
  const std::size_t dash = symbol.rfind('-');
  if (dash == std::string::npos || dash == 0 || dash + 1 == symbol.size() ||
      !std::all_of(symbol.begin() + static_cast<std::ptrdiff_t>(dash) + 1, symbol.end(),
                   [](char c) { return c >= '0' && c <= '9'; }))
    return "";
  std::string category = symbol.substr(0, dash);
  std::replace(category.begin(), category.end(), '-', '_');
  return category;
}

namespace {
// The category and confidence from the distribution: its top, unless
// feedback decided the category (then only the confidence follows).
void SetCategoryFromDistribution(Anchor& a) {
  if (a.category_distribution.empty()) return;
  if (a.category_decided) {
    a.confidence = a.category_distribution[a.category];
    return;
  }
  const auto best = std::max_element(a.category_distribution.begin(), a.category_distribution.end(),
                                     [](const auto& x, const auto& y) { return x.second < y.second; });
  a.category = best->first;
  a.confidence = best->second;
}
}  // namespace

Anchorer::Anchorer(AnchorerOptions options, std::vector<std::unique_ptr<VolatileAttributeExtractor>> extra)
    : options_(options), extra_attributes_(std::move(extra)), snapshot_(std::make_shared<AnchorSet>()) {
  ANCHORING_THROW_UNLESS(options_.th_obj > 0 && options_.th_obj < 1, options_.th_obj);
  ANCHORING_THROW_UNLESS(options_.th_pos > 0 && options_.th_pos < 1, options_.th_pos);
  ANCHORING_THROW_UNLESS(options_.lifespan > Duration::zero(), options_.lifespan.count());
  ANCHORING_THROW_UNLESS(options_.samples_in_memory > 0, options_.samples_in_memory);
}

void Anchorer::Observe(Anchor& anchor, const Percept& percept, Time stamp, AnchorDelta& delta) {
  ++anchor.observations;
  delta.bindings.push_back({anchor.anchor_id, percept.index});
  anchor.last_seen = stamp;
  anchor.lifespan_left = options_.lifespan;
  anchor.state = AnchorState::kActive;
  if (!anchor.confirmed && stamp - anchor.created >= options_.confirm_after) anchor.confirmed = true;
  if (!percept.categories.empty()) {
    // Running mean of each category's probability over the observations that
    // carried categories; categories a percept does not list count as 0.
    std::map<std::string, double> seen;
    for (const CategoryScore& c : percept.categories) seen[c.category] += c.probability;
    const double n = static_cast<double>(++anchor.category_observations);
    for (auto& [category, p] : anchor.category_distribution) {
      const auto it = seen.find(category);
      p += ((it == seen.end() ? 0.0 : it->second) - p) / n;
    }
    for (const auto& [category, p] : seen)
      if (!anchor.category_distribution.count(category)) anchor.category_distribution[category] = p / n;
    SetCategoryFromDistribution(anchor);
  }
  auto append = [&](const std::string& name, std::vector<float> values) {
    std::deque<Sample>& series = anchor.volatile_attributes[name];
    series.push_back(Sample{stamp, values});
    while (series.size() > options_.samples_in_memory) series.pop_front();
    delta.samples.push_back({anchor.anchor_id, name, Sample{stamp, std::move(values)}});
  };
  append(kPositionAttribute, {percept.position.x(), percept.position.y(), percept.position.z()});
  for (const auto& extractor : extra_attributes_) {
    if (auto values = extractor->Extract(percept)) append(extractor->name(), std::move(*values));
  }
}

AnchorDelta Anchorer::Update(const PerceptSet& percepts) {
  const Time stamp = percepts.stamp;
  const Duration elapsed = last_stamp_ && stamp > *last_stamp_ ? stamp - *last_stamp_ : Duration::zero();
  const std::optional<Time> previous = last_stamp_;
  last_stamp_ = stamp;
  AnchorDelta delta;
  delta.stamp = stamp;
  std::vector<bool> updated(anchors_.size(), false);
  auto index_of = [&](const AnchorId& id) -> std::optional<std::size_t> {
    for (std::size_t i = 0; i < anchors_.size(); ++i)
      if (anchors_[i].anchor_id == id) return i;
    return std::nullopt;
  };
  auto event = [&](EventKind kind, const Anchor& a, bool continuous = false) {
    delta.events.push_back({kind, a.anchor_id, stamp, {}, continuous});
  };
  // Whether the anchor was updated in the previous frame (read before Observe).
  auto seen_last_frame = [&](const Anchor& a) { return previous && a.last_seen == *previous; };

  // 1. Track: percepts whose tracker is bound to an anchor.
  std::vector<const Percept*> unmatched;
  for (const Percept& p : percepts.percepts) {
    const auto bound = p.track ? track_to_anchor_.find(*p.track) : track_to_anchor_.end();
    const std::optional<std::size_t> i = bound != track_to_anchor_.end() ? index_of(bound->second) : std::nullopt;
    if (!i || updated[*i]) {
      unmatched.push_back(&p);
      continue;
    }
    const bool continuous = seen_last_frame(anchors_[*i]);
    Observe(anchors_[*i], p, stamp, delta);
    updated[*i] = true;
    event(EventKind::kTrack, anchors_[*i], continuous);
  }

  // 2. Match the rest by Eq. 1 and Eq. 2 against anchors not updated yet.
  struct Candidate {
    double score;
    std::size_t percept, anchor;
  };
  std::vector<Candidate> candidates;
  // An anchor whose tracker is still live is held by it (its object is
  // occluded, or in contact with another): no other percept re-acquires it.
  std::vector<bool> held(anchors_.size(), false);
  for (std::size_t ai = 0; ai < anchors_.size(); ++ai)
    held[ai] = anchors_[ai].track && std::find(percepts.live_tracks.begin(), percepts.live_tracks.end(),
                                               *anchors_[ai].track) != percepts.live_tracks.end();
  for (std::size_t pi = 0; pi < unmatched.size(); ++pi) {
    const Percept& p = *unmatched[pi];
    for (std::size_t ai = 0; ai < anchors_.size(); ++ai) {
      if (updated[ai]) continue;
      const Anchor& a = anchors_[ai];
      if (held[ai] && (!p.track || *p.track != *a.track)) continue;
      const double d_obj = CategoryMatch(p.top_category(), p.top_probability(), a.category, a.confidence);
      const double d_pos = PositionMatch(p.position, a.last_position());
      if (d_obj > options_.th_obj || d_pos > options_.th_pos) candidates.push_back({d_obj + d_pos, pi, ai});
    }
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
  std::vector<std::optional<std::size_t>> match(unmatched.size());
  std::vector<bool> taken(anchors_.size(), false);
  for (const Candidate& c : candidates) {
    if (match[c.percept]) continue;
    if (options_.assignment == AnchorerOptions::Assignment::kOneToOne && taken[c.anchor]) continue;
    match[c.percept] = c.anchor;
    taken[c.anchor] = true;
  }

  // 3. Re-acquire matched anchors; acquire new ones for the rest.
  std::vector<Anchor> acquired;
  for (std::size_t pi = 0; pi < unmatched.size(); ++pi) {
    const Percept& p = *unmatched[pi];
    if (match[pi]) {
      Anchor& a = anchors_[*match[pi]];
      const bool first_this_frame = !updated[*match[pi]];
      const bool continuous = seen_last_frame(a) && a.state == AnchorState::kActive;
      Observe(a, p, stamp, delta);
      updated[*match[pi]] = true;
      if (p.track) {
        if (a.track && *a.track != *p.track) track_to_anchor_.erase(*a.track);
        a.track = p.track;
        track_to_anchor_[*p.track] = a.anchor_id;
      }
      if (first_this_frame) event(EventKind::kReacquire, a, continuous);
      continue;
    }
    Anchor a;
    const std::string category = p.categories.empty() ? "object" : p.top_category();
    a.anchor_id = AnchorId(MakeSymbol(category, ++counters_[category]));
    a.category = category;
    a.created = stamp;
    Observe(a, p, stamp, delta);
    if (p.track) {
      a.track = p.track;
      track_to_anchor_[*p.track] = a.anchor_id;
    }
    event(EventKind::kAcquire, a);
    acquired.push_back(std::move(a));
  }

  // 4. Lifespans of the anchors nobody updated.
  std::vector<bool> erase(anchors_.size(), false), became_lost(anchors_.size(), false);
  for (std::size_t ai = 0; ai < anchors_.size(); ++ai) {
    Anchor& a = anchors_[ai];
    if (updated[ai] || a.state == AnchorState::kLost) continue;
    a.lifespan_left -= elapsed;
    if (a.lifespan_left > Duration::zero()) continue;
    if (a.track) track_to_anchor_.erase(*a.track);
    a.track.reset();
    if (a.confirmed && !options_.delete_confirmed) {
      a.state = AnchorState::kLost;
      a.lifespan_left = Duration::zero();
      became_lost[ai] = true;
      event(EventKind::kLost, a);
    } else {
      event(EventKind::kDelete, a);
      erase[ai] = true;
    }
  }

  for (std::size_t ai = 0; ai < anchors_.size(); ++ai)
    if (updated[ai] || erase[ai] || became_lost[ai]) {
      Anchor copy = anchors_[ai];
      copy.volatile_attributes.clear();
      delta.changed.push_back(std::move(copy));
    }
  std::vector<Anchor> kept;
  kept.reserve(anchors_.size() + acquired.size());
  for (std::size_t ai = 0; ai < anchors_.size(); ++ai)
    if (!erase[ai]) kept.push_back(std::move(anchors_[ai]));
  for (Anchor& a : acquired) {
    Anchor copy = a;
    copy.volatile_attributes.clear();
    delta.changed.push_back(std::move(copy));
    kept.push_back(std::move(a));
  }
  anchors_ = std::move(kept);
  Publish(stamp);
  return delta;
}

namespace {
Anchor WithoutSeries(const Anchor& a) {
  Anchor copy = a;
  copy.volatile_attributes.clear();
  return copy;
}
}  // namespace

Result<AnchorDelta> Anchorer::Merge(const AnchorId& fragment_id, const AnchorId& into_id, Time stamp,
                                    std::map<std::string, std::string> details, const std::string& category) {
  if (fragment_id == into_id)
    return InvalidArgumentError("cannot merge anchor " + fragment_id.value() + " into itself").WithDetail("field", "into");
  auto find = [&](const AnchorId& id) {
    return std::find_if(anchors_.begin(), anchors_.end(), [&](const Anchor& a) { return a.anchor_id == id; });
  };
  auto f = find(fragment_id), t = find(into_id);
  if (f == anchors_.end()) return NotFoundError("no anchor " + fragment_id.value()).WithDetail("field", "anchor_id");
  if (t == anchors_.end()) return NotFoundError("no anchor " + into_id.value()).WithDetail("field", "into");
  Anchor& into = *t;
  Anchor& frag = *f;
  const auto& frag_series = frag.volatile_attributes[kPositionAttribute];
  const auto& into_series = into.volatile_attributes[kPositionAttribute];
  if (!frag_series.empty() && !into_series.empty() && into_series.back().stamp >= frag_series.front().stamp)
    return InvalidArgumentError("anchors " + fragment_id.value() + " and " + into_id.value() +
                                " were seen at the same time: they are two objects")
        .WithDetail("field", "into");
  AnchorDelta delta;
  delta.stamp = stamp;
  // Category evidence: the two running means, weighted by their observations.
  const double n_into = static_cast<double>(into.category_observations);
  const double n_frag = static_cast<double>(frag.category_observations);
  if (n_into + n_frag > 0) {
    std::map<std::string, double> merged;
    for (const auto& [c, p] : into.category_distribution) merged[c] += p * n_into;
    for (const auto& [c, p] : frag.category_distribution) merged[c] += p * n_frag;
    for (auto& [c, p] : merged) p /= n_into + n_frag;
    into.category_distribution = std::move(merged);
    SetCategoryFromDistribution(into);
  }
  if (!category.empty() && into.category == category) into.category_decided = true;
  into.category_observations += frag.category_observations;
  into.observations += frag.observations;
  into.confirmed = into.confirmed || frag.confirmed || frag.last_seen - into.created >= options_.confirm_after;
  into.state = frag.state;
  into.last_seen = std::max(into.last_seen, frag.last_seen);
  into.lifespan_left = frag.lifespan_left;
  for (auto& [name, series] : frag.volatile_attributes) {
    std::deque<Sample>& target = into.volatile_attributes[name];
    for (const Sample& sample : series) {
      if (!target.empty() && target.back().stamp >= sample.stamp) continue;
      target.push_back(sample);
      delta.samples.push_back({into.anchor_id, name, sample});
    }
    while (target.size() > options_.samples_in_memory) target.pop_front();
  }
  if (into.track) track_to_anchor_.erase(*into.track);
  into.track = frag.track;
  if (frag.track) track_to_anchor_[*frag.track] = into.anchor_id;
  details["into"] = into.anchor_id.value();
  delta.events.push_back({EventKind::kMerge, frag.anchor_id, stamp, std::move(details), false});
  delta.changed.push_back(WithoutSeries(into));
  delta.changed.push_back(WithoutSeries(frag));
  anchors_.erase(f);
  Publish(stamp);
  return delta;
}

Result<AnchorDelta> Anchorer::Relabel(const AnchorId& id, const std::string& category, Time stamp,
                                      std::map<std::string, std::string> details) {
  if (category.empty()) return InvalidArgumentError("the new category is empty").WithDetail("field", "category");
  const auto it = std::find_if(anchors_.begin(), anchors_.end(), [&](const Anchor& a) { return a.anchor_id == id; });
  if (it == anchors_.end()) return NotFoundError("no anchor " + id.value()).WithDetail("field", "anchor_id");
  Anchor& a = *it;
  if (a.category == category)
    return InvalidArgumentError("anchor " + id.value() + " is already a " + category).WithDetail("field", "category");
  double top = 0;
  for (const auto& [c, p] : a.category_distribution) top = std::max(top, p);
  details["from"] = a.category;
  details["to"] = category;
  a.category_distribution[category] = std::min(1.0, top + kRelabelMargin);
  a.category = category;
  a.confidence = a.category_distribution[category];
  a.category_decided = true;
  AnchorDelta delta;
  delta.stamp = stamp;
  delta.events.push_back({EventKind::kRelabel, a.anchor_id, stamp, std::move(details), false});
  delta.changed.push_back(WithoutSeries(a));
  Publish(stamp);
  return delta;
}

void Anchorer::Publish(Time stamp) {
  auto set = std::make_shared<AnchorSet>();
  set->stamp = stamp;
  set->anchors = anchors_;
  std::sort(set->anchors.begin(), set->anchors.end(),
            [](const Anchor& a, const Anchor& b) { return a.anchor_id < b.anchor_id; });
  snapshot_ = std::move(set);
}

void Anchorer::Restore(std::vector<Anchor> anchors, std::map<std::string, std::uint64_t> symbol_counters) {
  anchors_ = std::move(anchors);
  for (Anchor& a : anchors_) {
    a.state = AnchorState::kLost;
    a.track.reset();
  }
  counters_ = std::move(symbol_counters);
  track_to_anchor_.clear();
  Publish(last_stamp_.value_or(Time{}));
}

}  // namespace anchoring::anchors
