// Planner queries, questions and episode binding (planner.h).
#include "anchoring/pipeline/planner.h"

#include <algorithm>
#include <map>
#include <set>

#include "anchoring/pipeline/action_dataset.h"
#include "recognition_input.h"

namespace anchoring::pipeline {

namespace {

// A pair as the query sees it, from the live or finished snapshot or the history.
struct Pair {
  std::uint64_t action_id = 0;
  AnchorId mover, partner;
  std::string action;
  double probability = 0;
  std::string phase;
};

// How far back and ahead of `at` the history is read for the pairs that
// were going on then: an action longer than this is cut to it.
constexpr Duration kHistoryReach = std::chrono::hours(1);

std::string CategoryOf(const Engine& engine, const AnchorId& id) {
  Result<history::AnchorRecord> r = engine.FindAnchor(id);
  return r.ok() ? r->anchor.category : "";
}

// The pairs recognised as `action` at `at`: from the history's action
// events, or without a history from the snapshot.
Result<std::vector<Pair>> PairsAt(const Engine& engine, const std::string& action, Time at,
                                  const ActionsSnapshot& snapshot) {
  std::map<std::uint64_t, Pair> pairs;
  history::EventQuery q;
  q.from = at - kHistoryReach;
  q.to = at + kHistoryReach;
  q.kind = "action";
  q.limit = 100'000;
  Result<std::vector<history::EventRecord>> events = engine.Events(q);
  if (!events.ok() && events.status().code() != StatusCode::kFailedPrecondition) return events.status();
  if (events.ok()) {
    struct Span {
      std::optional<Time> start, end;
      Pair pair;
    };
    // Action ids restart with the daemon, so a pair is a span from its
    // start event: a later start with the same id begins another span.
    std::vector<Span> spans;
    std::map<std::uint64_t, std::size_t> open;  // action id -> its latest span
    for (const history::EventRecord& e : *events) {
      const auto& d = e.event.details;
      const auto field = [&](const char* key) {
        const auto it = d.find(key);
        return it == d.end() ? std::string() : it->second;
      };
      if (field("role") != "mover") continue;  // each phase is recorded for both anchors
      std::uint64_t id = 0;
      try {
        id = std::stoull(field("action_id"));
      } catch (...) {
        continue;
      }
      auto it = open.find(id);
      if (field("phase") == "start" || it == open.end()) {
        spans.emplace_back();
        it = open.insert_or_assign(id, spans.size() - 1).first;
      }
      Span& s = spans[it->second];
      if (!s.start) s.start = e.event.stamp;
      if (field("phase") == "end") s.end = e.event.stamp;
      if (e.event.stamp <= at) {
        s.pair = {id, e.event.anchor_id, AnchorId(field("with")), field("action"), 0.0, "history"};
        try {
          s.pair.probability = std::stod(field("probability"));
        } catch (...) {
        }
      }
    }
    for (const Span& s : spans)
      if (s.start && *s.start <= at && (!s.end || *s.end >= at) && s.pair.action == action) pairs[s.pair.action_id] = s.pair;
  }
  // Without a history, the engine's own memory: the finished actions (the
  // last 100) and the live ones, by their first sample's time (the history
  // knows a pair from the frame it was announced, up to a second later).
  if (!events.ok()) {
    for (const RecognizedAction& r : snapshot.finished)
      if (r.action == action && r.start <= at && r.end && *r.end >= at)
        pairs[r.action_id] = {r.action_id, r.a, r.b, r.action, r.probability, "finished"};
    for (const RecognizedAction& r : snapshot.live)
      if (r.action == action && r.start <= at) pairs[r.action_id] = {r.action_id, r.a, r.b, r.action, r.probability, "live"};
  }
  std::vector<Pair> out;
  for (auto& [id, p] : pairs) out.push_back(std::move(p));
  return out;
}

std::string ClassList() {
  std::string out;
  for (const std::string& c : ActionClasses()) out += (out.empty() ? "" : ", ") + c;
  return out;
}

}  // namespace

Result<QueryAnswer> QueryAction(const Engine& engine, const ActionQuery& query) {
  const std::optional<std::string> action = language::ActionOfVerb(query.action);
  if (!action)
    return InvalidArgumentError("unknown action '" + query.action + "' (one of " + ClassList() + ", or a synonym)")
        .WithDetail("field", "action")
        .WithDetail("words", query.action);
  static const std::set<std::string> kRoles = {"mover", "partner", "tool", "patient"};
  if (query.role && !kRoles.count(*query.role))
    return InvalidArgumentError("unknown role '" + *query.role + "' (one of mover, partner, tool, patient)")
        .WithDetail("field", "role");
  QueryAnswer answer;
  answer.action = *action;
  answer.role = query.role;
  answer.at = query.at;
  const std::shared_ptr<const ActionsSnapshot> snapshot = engine.actions();
  std::vector<Pair> pairs;
  if (query.at) {
    ANCHORING_ASSIGN_OR_RETURN(pairs, PairsAt(engine, *action, *query.at, *snapshot));
  } else {
    for (const RecognizedAction& r : snapshot->live)
      if (r.action == *action) pairs.push_back({r.action_id, r.a, r.b, r.action, r.probability, "live"});
  }
  // No network wait here: the answer comes from the cache or the offline
  // base at once; the service fetches upstream for the next ask.
  constexpr std::chrono::milliseconds kWait(0);
  for (const Pair& p : pairs) {
    QueryAnchor mover, partner;
    mover.anchor_id = p.mover;
    partner.anchor_id = p.partner;
    mover.recognition_role = "mover";
    partner.recognition_role = "partner";
    mover.with = p.partner;
    partner.with = p.mover;
    for (QueryAnchor* a : {&mover, &partner}) {
      a->category = CategoryOf(engine, a->anchor_id);
      a->action_id = p.action_id;
      a->phase = p.phase;
      a->probability = p.probability;
      if (!a->category.empty()) {
        auto affords = engine.Affords(a->category, *action, kWait);
        if (affords.ok()) a->affordance = std::move(*affords);
      }
    }
    std::optional<affordance::Sourced<affordance::RelatednessValue>> relatedness;
    if (!mover.category.empty() && !partner.category.empty()) {
      auto r = engine.ConceptNetRelatedness(mover.category, partner.category, kWait);
      if (r.ok()) relatedness = std::move(*r);
    }
    double score = p.probability;
    if (relatedness) score *= 0.5 + 0.5 * std::clamp(relatedness->value.value, 0.0, 1.0);
    const double mover_affords = mover.affordance ? mover.affordance->value.score : 0.0;
    const double partner_affords = partner.affordance ? partner.affordance->value.score : 0.0;
    const bool partner_is_tool = partner_affords > mover_affords;  // a tie leaves the mover the tool
    mover.role = partner_is_tool ? "patient" : "tool";
    partner.role = partner_is_tool ? "tool" : "patient";
    for (QueryAnchor* a : {&mover, &partner}) {
      a->relatedness = relatedness;
      a->score = score;
      if (!query.role || *query.role == a->role || *query.role == a->recognition_role)
        answer.anchors.push_back(std::move(*a));
    }
  }
  std::stable_sort(answer.anchors.begin(), answer.anchors.end(), [](const QueryAnchor& x, const QueryAnchor& y) {
    if (x.score != y.score) return x.score > y.score;
    return x.anchor_id.value() < y.anchor_id.value();
  });
  if (answer.anchors.empty())
    answer.reason = query.at ? "no pair of anchors was recognised as '" + *action + "' at " + FormatTime(*query.at)
                             : "no pair of anchors is recognised as '" + *action + "' now";
  return answer;
}

Result<AskAnswer> Ask(const Engine& engine, const std::string& text) {
  ANCHORING_ASSIGN_OR_RETURN(language::Question question, language::ParseQuestion(text, "question"));
  AskAnswer answer;
  answer.question = question;
  const bool moves = question.action == "pour" || question.action == "put";
  switch (question.kind) {
    case language::QuestionKind::kWhichIsActedOn:
    case language::QuestionKind::kWhichActs: {
      ActionQuery q;
      q.action = question.action;
      q.role = moves ? "mover" : question.kind == language::QuestionKind::kWhichActs ? "tool" : "patient";
      ANCHORING_ASSIGN_OR_RETURN(QueryAnswer query, QueryAction(engine, q));
      answer.reason = query.reason;
      answer.query = std::move(query);
      break;
    }
    case language::QuestionKind::kWhere: {
      const std::shared_ptr<const anchors::AnchorSet> set = engine.anchors();
      // The first candidate category that some anchor has: "mug" asks for
      // coffee_mug anchors, or else mug anchors.
      for (const std::string& category : question.object->categories) {
        for (const anchors::Anchor& a : set->anchors) {
          if (a.category != category) continue;
          history::AnchorRecord r;
          r.anchor = a;
          r.state = anchors::AnchorStateName(a.state);
          answer.where.push_back(std::move(r));
        }
        if (!answer.where.empty()) break;
      }
      if (answer.where.empty()) {
        std::string names;
        for (const std::string& c : question.object->categories) names += (names.empty() ? "" : " or ") + c;
        answer.reason = "no anchor is a " + names + " now";
      }
      break;
    }
    case language::QuestionKind::kDoing: {
      answer.doing = engine.actions()->live;
      if (answer.doing.empty()) answer.reason = "no action is recognised now";
      break;
    }
  }
  return answer;
}

Result<std::vector<history::EpisodeAnchor>> BindObjects(const language::ParsedSentence& sentence,
                                                        const std::vector<SeenAnchor>& seen) {
  std::vector<history::EpisodeAnchor> out;
  std::set<std::string> used;
  for (const language::ObjectPhrase& o : sentence.objects) {
    const SeenAnchor* best = nullptr;
    for (const std::string& category : o.categories) {
      for (const SeenAnchor& s : seen) {
        if (s.category != category || used.count(s.anchor_id.value())) continue;
        if (!best || s.path_m > best->path_m ||
            (s.path_m == best->path_m && s.anchor_id.value() < best->anchor_id.value()))
          best = &s;
      }
      if (best) break;
    }
    if (!best) {
      std::string names;
      for (const std::string& c : o.categories) names += (names.empty() ? "" : " or ") + c;
      return InvalidArgumentError("no anchor of category " + names + " ('" + o.text + "') was seen in the window")
          .WithDetail("field", "text")
          .WithDetail("words", o.text);
    }
    used.insert(best->anchor_id.value());
    out.push_back({best->anchor_id, language::RoleName(o.role), best->category, o.text, ""});
  }
  // Trajectory slots: the mover is the first of tool, source, patient, target.
  std::vector<std::size_t> order(out.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  const auto rank = [](const std::string& role) {
    return role == "tool" ? 0 : role == "source" ? 1 : role == "patient" ? 2 : 3;
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t x, std::size_t y) { return rank(out[x].role) < rank(out[y].role); });
  if (order.size() >= 1) out[order[0]].trajectory_slot = "mover";
  if (order.size() >= 2) out[order[1]].trajectory_slot = "partner";
  return out;
}

Result<learning::LabelledTrajectory> EpisodeTrajectory(const history::EpisodeRecord& episode,
                                                       const std::vector<history::PositionRecord>& mover,
                                                       const std::vector<history::PositionRecord>& partner,
                                                       const perception::TableFrame& table) {
  const std::vector<std::string>& classes = ActionClasses();
  const auto it = std::find(classes.begin(), classes.end(), episode.action);
  if (it == classes.end())
    return FailedPreconditionError("episode " + std::to_string(episode.episode_id) + " has an unknown action '" +
                                   episode.action + "'");
  int slots = 0;
  std::string categories[2];
  for (const history::EpisodeAnchor& a : episode.anchors) {
    slots += a.trajectory_slot == "mover" || a.trajectory_slot == "partner";
    if (a.trajectory_slot == "mover") categories[0] = a.category;
    if (a.trajectory_slot == "partner") categories[1] = a.category;
  }
  if (slots < 2)
    return FailedPreconditionError("episode " + std::to_string(episode.episode_id) +
                                   " does not name two anchors (a mover and a partner)")
        .WithDetail("episode_id", std::to_string(episode.episode_id));
  learning::LabelledTrajectory out;
  out.label = static_cast<int>(it - classes.begin());
  out.group = "episode-" + std::to_string(episode.episode_id);
  out.categories = {categories[0], categories[1]};
  // Both lists are oldest first: walk them together, keeping common stamps.
  std::size_t i = 0, j = 0;
  while (i < mover.size() && j < partner.size()) {
    if (mover[i].t < partner[j].t) {
      ++i;
    } else if (partner[j].t < mover[i].t) {
      ++j;
    } else {
      out.trajectory.t.push_back(ToSeconds(mover[i].t));
      out.trajectory.a.push_back(InTableFrame(table, mover[i].position));
      out.trajectory.b.push_back(InTableFrame(table, partner[j].position));
      ++i;
      ++j;
    }
  }
  if (out.trajectory.t.size() < 2)
    return FailedPreconditionError("episode " + std::to_string(episode.episode_id) + " has " +
                                   std::to_string(out.trajectory.t.size()) +
                                   " position samples of both anchors at the same time; training needs 2 or more")
        .WithDetail("episode_id", std::to_string(episode.episode_id));
  return out;
}

}  // namespace anchoring::pipeline
