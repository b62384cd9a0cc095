#include "anchoring/affordance/feedback.h"

#include <algorithm>
#include <tuple>

#include "anchoring/core/status.h"

namespace anchoring::affordance {

namespace {

using Trajectory = std::vector<std::pair<double, Eigen::Vector3f>>;

constexpr double kAffordsAt = 0.5;       // as KnowledgeBase::Affords
constexpr double kRetryEvery_s = 1.0;    // a candidate that lost is weighed again after this long

const std::deque<anchors::Sample>* Positions(const anchors::Anchor& a) {
  const auto it = a.volatile_attributes.find(anchors::kPositionAttribute);
  return it == a.volatile_attributes.end() || it->second.empty() ? nullptr : &it->second;
}

Eigen::Vector3f Vec(const anchors::Sample& s) {
  return s.values.size() >= 3 ? Eigen::Vector3f(s.values[0], s.values[1], s.values[2]) : Eigen::Vector3f::Zero();
}

void Append(Trajectory& out, const anchors::Anchor& a,
            const std::function<Eigen::Vector3f(const Eigen::Vector3f&)>& to_table) {
  if (const auto* series = Positions(a))
    for (const anchors::Sample& s : *series) {
      const double t = ToSeconds(s.stamp);
      if (!out.empty() && out.back().first >= t) continue;
      out.emplace_back(t, to_table(Vec(s)));
    }
}

// Appends N's positions to L's, with the gap between them (the object
// hidden, L lost, N not yet acquired) filled by linear interpolation at 10 Hz:
// the recogniser ends a pair whose anchor has been gone for 2 s, and the
// joined candidate is one trajectory.
void Bridge(Trajectory& joined, const anchors::Anchor& n,
            const std::function<Eigen::Vector3f(const Eigen::Vector3f&)>& to_table) {
  constexpr double kStep_s = 0.1;
  Trajectory rest;
  Append(rest, n, to_table);
  if (!joined.empty() && !rest.empty()) {
    const auto [t0, p0] = joined.back();
    const auto [t1, p1] = rest.front();
    for (double t = t0 + kStep_s; t < t1 - 0.5 * kStep_s; t += kStep_s)
      joined.emplace_back(t, p0 + static_cast<float>((t - t0) / (t1 - t0)) * (p1 - p0));
  }
  for (const auto& sample : rest)
    if (joined.empty() || sample.first > joined.back().first) joined.push_back(sample);
}

const anchors::Anchor* Find(const anchors::AnchorSet& set, const std::string& id) { return set.Find(AnchorId(id)); }

}  // namespace

CommonSense CommonSenseOf(const KnowledgeBase& base) {
  CommonSense k;
  k.affords = [&base](const std::string& category, const std::string& action) {
    const Result<Affordance> a = base.Affords(category, action);
    return a.ok() ? a->score : 0.0;
  };
  k.related = [&base](const std::string& a, const std::string& b) { return base.Relatedness(a, b).value_or(0.0); };
  return k;
}

CommonSense CommonSenseOf(const ConceptNet& service) {
  constexpr std::chrono::milliseconds kNoWait(0);
  CommonSense k;
  k.affords = [&service](const std::string& category, const std::string& action) {
    const auto a = service.Affords(category, action, kNoWait);
    return a.ok() ? a->value.score : 0.0;
  };
  k.related = [&service](const std::string& a, const std::string& b) {
    const auto r = service.Relatedness(a, b, kNoWait);
    return r.ok() ? std::max(0.0, r->value.value) : 0.0;
  };
  return k;
}

const char* FeedbackDecisionName(FeedbackDecision::Kind kind) {
  return kind == FeedbackDecision::Kind::kMerge ? "merge" : "relabel";
}

AnchorFeedback::AnchorFeedback(std::shared_ptr<const learning::LoadedModel> model, CommonSense knowledge,
                               FeedbackOptions options)
    : model_(std::move(model)), knowledge_(std::move(knowledge)), options_(std::move(options)) {
  ANCHORING_THROW_UNLESS(model_ != nullptr && model_->model != nullptr, "a fitted action model");
  ANCHORING_THROW_UNLESS(options_.min_gap_s >= 0 && options_.max_gap_s > options_.min_gap_s, options_.min_gap_s,
                         options_.max_gap_s);
  ANCHORING_THROW_UNLESS(options_.reach_m > 0, options_.reach_m);
}

double AnchorFeedback::Affords(const std::string& category, const std::string& action, const std::string& partner) {
  if (category.empty() || action.empty()) return 0.0;
  const auto key = std::make_pair(category, action);
  auto it = affords_cache_.find(key);
  if (it == affords_cache_.end())
    it = affords_cache_.emplace(key, knowledge_.affords ? knowledge_.affords(category, action) : 0.0).first;
  // Experience: the share of the action's training episodes done by this
  // category with the partner's.
  return std::max(it->second, learning::TookPartWith(model_->participants, action, category, partner));
}

double AnchorFeedback::Experience(const std::string& category, const std::string& partner) const {
  double best = 0.0;
  for (const std::string& action : model_->classes)
    best = std::max(best, learning::TookPartWith(model_->participants, action, category, partner));
  return best;
}

double AnchorFeedback::Knowledge(const std::string& category, const std::string& action,
                                 const std::string& partner_category) {
  // A pair of two objects of one category is no evidence of their relation.
  double related = 0.0;
  if (knowledge_.related && !category.empty() && !partner_category.empty() && category != partner_category) {
    const auto key = std::make_pair(category, partner_category);
    const auto it = related_cache_.find(key);
    related = it != related_cache_.end() ? it->second : (related_cache_[key] = knowledge_.related(category, partner_category));
  }
  return options_.affordance_weight * Affords(category, action, partner_category) +
         options_.relatedness_weight * related;
}

std::pair<double, int> AnchorFeedback::BestReading(const Eigen::VectorXf& probabilities,
                                                   const std::vector<std::string>& categories,
                                                   const std::string& partner_category) {
  std::pair<double, int> best{-1.0, -1};
  for (int k = 0; k < probabilities.size() && static_cast<std::size_t>(k) < model_->classes.size(); ++k) {
    double knowledge = 0;
    for (const std::string& c : categories)
      knowledge = std::max(knowledge, Knowledge(c, model_->classes[static_cast<std::size_t>(k)], partner_category));
    const double score = probabilities[k] + knowledge;
    if (score > best.first) best = {score, k};
  }
  return best;
}

std::optional<learning::PairRecognition> AnchorFeedback::ClassifyPair(const Trajectory& a, const std::string& a_category,
                                                                      const Trajectory& b,
                                                                      const std::string& b_category) const {
  if (a.empty() || b.empty()) return std::nullopt;
  learning::RecognizerOptions options = options_.recognizer;
  options.max_pairs = 2;
  options.keep_finished = 10;
  learning::ActionRecognizer recognizer(model_, options);
  std::size_t j = 0;
  for (const auto& [t, pa] : a) {
    while (j + 1 < b.size() && b[j + 1].first <= t) ++j;
    recognizer.Update(t, {{"a", a_category, pa}, {"b", b_category, b[j].second}});
  }
  std::optional<learning::PairRecognition> best;
  auto consider = [&](const learning::PairRecognition& p) {
    if (p.averaged > 0 && (!best || p.averaged > best->averaged)) best = p;
  };
  for (const learning::PairRecognition& p : recognizer.live()) consider(p);
  for (const learning::PairRecognition& p : recognizer.finished()) consider(p);
  return best;
}

std::vector<FeedbackDecision> AnchorFeedback::Update(
    const anchors::AnchorSet& anchors, const std::vector<learning::PairRecognition>& live, Time stamp,
    const std::function<Eigen::Vector3f(const Eigen::Vector3f&)>& to_table) {
  auto ignored = [&](const std::string& category) {
    return std::find(options_.ignored_categories.begin(), options_.ignored_categories.end(), category) !=
           options_.ignored_categories.end();
  };
  const double now = ToSeconds(stamp);

  // 1. New anchors: is each the continuation of one that vanished near it?
  for (const anchors::Anchor& n : anchors.anchors) {
    if (!known_.insert(n.anchor_id).second || ignored(n.category)) continue;
    const auto* series = Positions(n);
    if (!series) continue;
    const double first = ToSeconds(series->front().stamp);
    const Eigen::Vector3f p0 = Vec(series->front());
    std::vector<std::pair<double, AnchorId>> older;
    for (const anchors::Anchor& l : anchors.anchors) {
      if (l.anchor_id == n.anchor_id || ignored(l.category) || !Positions(l)) continue;
      const double gap = first - ToSeconds(l.last_seen);
      if (gap < options_.min_gap_s || gap > options_.max_gap_s) continue;
      const double d = (l.last_position() - p0).norm();
      if (d <= options_.reach_m) older.emplace_back(d, l.anchor_id);
    }
    if (older.empty()) continue;
    std::sort(older.begin(), older.end());
    Fragment f{n.anchor_id, {}, series->front().stamp};
    for (const auto& [d, id] : older) f.older.push_back(id);
    fragments_[n.anchor_id] = std::move(f);
  }
  // Drop the candidates that no longer hold.
  for (auto it = fragments_.begin(); it != fragments_.end();) {
    Fragment& f = it->second;
    const anchors::Anchor* n = anchors.Find(f.newer);
    std::erase_if(f.older, [&](const AnchorId& id) {
      const anchors::Anchor* l = anchors.Find(id);
      return !l || l->last_seen > f.appeared;
    });
    if (!n || f.older.empty() || now - ToSeconds(f.appeared) > options_.candidate_window_s || decided_.count(f.newer))
      it = fragments_.erase(it);
    else
      ++it;
  }

  // Forget the anchors that are gone (symbols are never reused), so that a
  // long-running daemon keeps only what it can still decide.
  auto gone = [&](const AnchorId& id) { return anchors.Find(id) == nullptr; };
  std::erase_if(known_, gone);
  std::erase_if(decided_, gone);
  std::erase_if(last_tried_, [&](const auto& kv) { return gone(kv.first.first) || gone(kv.first.second); });
  std::erase_if(asked_, [&](const auto& kv) { return gone(kv.first); });

  // 2-4. The live pairs whose action is announced.
  std::vector<FeedbackDecision> out;
  for (const learning::PairRecognition& p : live) {
    const int label = p.label();
    if (label < 0 || p.samples < options_.min_samples || p.averaged == 0) continue;
    if (static_cast<std::size_t>(label) >= model_->classes.size()) continue;
    const double probability = p.mean[label];
    if (probability < options_.min_action_probability) continue;
    const std::string& action = model_->classes[static_cast<std::size_t>(label)];
    for (const auto& [x_id, y_id] : {std::pair{p.a, p.b}, std::pair{p.b, p.a}}) {
      const anchors::Anchor* x = Find(anchors, x_id);
      const anchors::Anchor* y = Find(anchors, y_id);
      if (!x || !y || decided_.count(x->anchor_id) || ignored(x->category)) continue;
      if (const auto f = fragments_.find(x->anchor_id); f != fragments_.end()) {
        const auto attempt = std::make_pair(x->anchor_id, y->anchor_id);
        if (const auto tried = last_tried_.find(attempt); tried != last_tried_.end() && now - tried->second < kRetryEvery_s)
          continue;
        last_tried_[attempt] = now;
        const auto [alone, alone_label] = BestReading(p.mean, {x->category}, y->category);
        Trajectory partner;
        Append(partner, *y, to_table);
        std::optional<FeedbackDecision> best;
        for (const AnchorId& l_id : f->second.older) {
          const anchors::Anchor* l = anchors.Find(l_id);
          if (!l || l_id == y->anchor_id) continue;
          // The classifier must not rule out that N is L: same category, or
          // L's category has a share of N's distribution. Or the action
          // overrules it (the paper's nematode): N's category does not afford
          // the action recognised on N's pair, and L's does.
          const auto share = x->category_distribution.find(l->category);
          const bool classifier_allows = l->category == x->category ||
                                         (share != x->category_distribution.end() &&
                                          share->second >= options_.min_alternative);
          // Overruling needs experience: N's category never did the action
          // with P's in training, L's did act with P's, and the joined
          // trajectory reads as such an action (below). N and P of one
          // category are more likely one object anchored twice than a pair
          // acting together: no grounds to overrule.
          const bool action_overrules =
              x->category != y->category &&
              learning::TookPartWith(model_->participants, action, x->category, y->category) < kAffordsAt &&
              Experience(l->category, y->category) >= kAffordsAt;
          if (!classifier_allows && !action_overrules) continue;
          // The joined trajectory, classified as the recogniser would have
          // had the track not broken.
          Trajectory joined;
          Append(joined, *l, to_table);
          Bridge(joined, *x, to_table);
          const std::optional<learning::PairRecognition> r = ClassifyPair(joined, l->category, partner, y->category);
          if (!r) continue;
          double merged = 0;
          int merged_label = -1;
          if (classifier_allows) {
            std::tie(merged, merged_label) = BestReading(r->mean, {l->category, x->category}, y->category);
          } else {
            // Overruling the classifier: the joined reading, weighed by
            // experience of L's and P's categories (Bayes), must name an
            // action that they did together (checked below), with at least
            // min_action_probability.
            const Eigen::VectorXf posterior =
                learning::WithExperience(model_->participants, model_->classes, l->category, y->category, r->mean);
            Eigen::Index k = 0;
            if (posterior.maxCoeff(&k) < options_.min_action_probability) continue;
            merged_label = static_cast<int>(k);
            merged = r->mean[k] + Knowledge(l->category, model_->classes[static_cast<std::size_t>(k)], y->category);
          }
          const double score = merged + options_.merge_prior;
          if (score < alone || (best && score <= best->score)) continue;
          const std::string& merged_action = model_->classes[static_cast<std::size_t>(merged_label)];
          if (!classifier_allows &&
              learning::TookPartWith(model_->participants, merged_action, l->category, y->category) < kAffordsAt)
            continue;
          FeedbackDecision d;
          d.kind = FeedbackDecision::Kind::kMerge;
          d.anchor = x->anchor_id;
          d.into = l_id;
          // The category that the action and commonsense favour; L's on a
          // tie, and when the action overruled the classifier.
          d.category = classifier_allows && Knowledge(x->category, merged_action, y->category) >
                                                Knowledge(l->category, merged_action, y->category)
                           ? x->category
                           : l->category;
          d.action = merged_action;
          d.partner = y_id;
          d.score = score;
          d.alternative = alone;
          best = d;
        }
        if (best) {
          decided_.insert(best->anchor);
          decided_.insert(best->into);
          fragments_.erase(f);
          out.push_back(*best);
        }
        continue;
      }
      // No fragment: the classifier's second opinion, if commonsense or
      // experience prefers it; asked once per category the anchor has (a
      // bottle read as a bottle at first and as a spoon later is asked again).
      if (!knowledge_.affords && model_->participants.empty()) continue;
      if (const auto asked = asked_.find(x->anchor_id); asked != asked_.end() && asked->second == x->category) continue;
      asked_[x->anchor_id] = x->category;
      const double own = Affords(x->category, action, y->category);
      if (own >= kAffordsAt) continue;
      std::optional<std::pair<double, std::string>> better;
      // The alternative must also be closer kin to the partner than the
      // current category (commonsense's relatedness, or having acted with
      // it in training): a misread action alone relabels nothing.
      const auto related = [&](const std::string& c) {
        if (c == y->category) return 0.0;
        const double common = knowledge_.related ? knowledge_.related(c, y->category) : 0.0;
        return std::max(common, Experience(c, y->category));
      };
      const double own_related = related(x->category);
      for (const auto& [category, share] : x->category_distribution) {
        if (category == x->category || share < options_.min_alternative || ignored(category)) continue;
        const double a = Affords(category, action, y->category);
        if (a >= kAffordsAt && related(category) > own_related && (!better || a > better->first))
          better = std::pair{a, category};
      }
      if (!better) continue;
      decided_.insert(x->anchor_id);
      FeedbackDecision d;
      d.kind = FeedbackDecision::Kind::kRelabel;
      d.anchor = x->anchor_id;
      d.category = better->second;
      d.action = action;
      d.partner = y_id;
      d.score = better->first;
      d.alternative = own;
      out.push_back(d);
    }
  }
  return out;
}

}  // namespace anchoring::affordance
