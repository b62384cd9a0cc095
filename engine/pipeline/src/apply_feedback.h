// Applies AnchorFeedback's decisions (affordance/feedback.h) to the Anchorer:
// a merge, then a relabel when the survivor's category is not the chosen
// one (either way the category is then decided: Anchor::category_decided); a
// relabel. Shared by the Engine and the anchoring evaluation, so that
// both repair anchors in one way. Returns the deltas, in order (their merge
// and relabel events go to the history); a decision that the Anchorer
// refuses (the anchors changed since) is skipped and logged.
#ifndef ANCHORING_PIPELINE_SRC_APPLY_FEEDBACK_H_
#define ANCHORING_PIPELINE_SRC_APPLY_FEEDBACK_H_

#include <cstdio>
#include <vector>

#include "anchoring/affordance/feedback.h"
#include "anchoring/anchors/anchorer.h"
#include "anchoring/core/log.h"

namespace anchoring::pipeline {

inline std::vector<anchors::AnchorDelta> ApplyFeedback(anchors::Anchorer& anchorer,
                                                       const std::vector<affordance::FeedbackDecision>& decisions,
                                                       Time stamp) {
  std::vector<anchors::AnchorDelta> out;
  for (const affordance::FeedbackDecision& d : decisions) {
    char score[64];
    std::snprintf(score, sizeof score, "%.3f", d.score);
    const std::map<std::string, std::string> details = {
        {"action", d.action}, {"partner", d.partner}, {"score", score}};
    AnchorId relabel = d.anchor;
    if (d.kind == affordance::FeedbackDecision::Kind::kMerge) {
      Result<anchors::AnchorDelta> merged = anchorer.Merge(d.anchor, d.into, stamp, details, d.category);
      if (!merged.ok()) {
        LOG_WARNING << "feedback: merge of " << d.anchor << " into " << d.into << " refused: " << merged.status();
        continue;
      }
      out.push_back(std::move(merged).value());
      relabel = d.into;
    }
    const anchors::Anchor* a = anchorer.snapshot()->Find(relabel);
    if (!a || d.category.empty() || a->category == d.category) continue;
    Result<anchors::AnchorDelta> relabelled = anchorer.Relabel(relabel, d.category, stamp, details);
    if (relabelled.ok()) {
      out.push_back(std::move(relabelled).value());
    } else {
      LOG_WARNING << "feedback: relabel of " << relabel << " refused: " << relabelled.status();
    }
  }
  return out;
}

}  // namespace anchoring::pipeline

#endif  // ANCHORING_PIPELINE_SRC_APPLY_FEEDBACK_H_
