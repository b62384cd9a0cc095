// Online action recognition (paper §3.3, §4.3 "while they happen"): it
// watches the live anchors, pairs each anchor that starts moving with the
// anchors near it, and runs a fitted ActionModel one sample at a time on each
// pair, exactly as the model was trained: positions resampled to the model's
// rate, moved so the pair's start is the origin, velocity and acceleration
// from the resampled samples, normalised with the model's own statistics.
//
// Decisions (the paper segments its episodes by hand; online, we choose):
// - An anchor moves when it is more than `move_threshold_m` from any of its
//   positions in the last `move_window_s` (a circling spoon comes back near
//   where it was, but not everywhere). Its pair starts at the oldest sample
//   of that window, so the onset of the motion is in the pair's first samples.
// - Its partners are the other anchors (not of an ignored category, such as
//   the hand) within `pair_radius_m` of it then, nearest first, while fewer
//   than `max_pairs` pairs are live.
// - A pair ends when neither anchor has moved for `end_after_still_s`, or one
//   of them has been absent from the input that long, or at a new scene
//   (Restart).
// - The pair's action is the arg-max of its per-sample probabilities averaged
//   over the samples so far (the paper's action averaging, §4.3), leaving out
//   the samples taken while neither anchor moved: the still tail before a
//   pair ends is not part of the action, and the models never saw one in
//   training. It is announced once `min_samples` samples are in.
//
// Inputs:  Update(t, objects) per frame, t in seconds, increasing; positions
//          in a frame whose z axis is up (the table frame), metres.
// Outputs: the pairs' start / change / end events; live() and finished().
// Not thread-safe: one thread calls Update; copy what others need.
#ifndef ANCHORING_LEARNING_RECOGNIZER_H_
#define ANCHORING_LEARNING_RECOGNIZER_H_

#include <Eigen/Core>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "anchoring/learning/model.h"

namespace anchoring::learning {

struct RecognizerOptions {
  double move_threshold_m = 0.03;
  double move_window_s = 1.0;
  double pair_radius_m = 0.45;
  double end_after_still_s = 2.0;
  std::size_t max_pairs = 8;
  int min_samples = 5;  // half a second at 10 Hz
  std::vector<std::string> ignored_categories = {"hand"};
  std::size_t keep_finished = 100;
};

/// One anchor in one frame.
struct ObjectPosition {
  std::string id;
  std::string category;
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  // table frame
};

/// What the recogniser says about one pair of anchors.
struct PairRecognition {
  std::uint64_t action_id = 0;  // from 1, in the order pairs started
  std::string a, b;             // a is the anchor whose motion started the pair
  double start = 0, last = 0;   // seconds: the first sample, the last input
  std::optional<double> end;    // set when the pair has ended
  int samples = 0;              // model samples so far
  int averaged = 0;             // of those, the ones in `mean` (taken while an anchor moved)
  Eigen::VectorXf current;      // the last sample's class probabilities
  Eigen::VectorXf mean;         // their average over the `averaged` samples
  int label() const;            // arg-max of mean; -1 before the first sample
};

struct RecognizerEvent {
  enum class Kind { kStart, kChange, kEnd };
  Kind kind = Kind::kStart;
  PairRecognition pair;  // as it is at the event
};
const char* RecognizerEventName(RecognizerEvent::Kind kind);  // "start", "change", "end"

/// The recogniser's motion rule in batch form, for data sets cut as the
/// recogniser cuts them: whether one anchor moves at each of its samples
/// (t increasing, seconds).
std::vector<bool> MovingSamples(const std::vector<double>& t, const std::vector<Eigen::Vector3f>& positions,
                                const RecognizerOptions& options = {});

class ActionRecognizer {
 public:
  /// `model` must be fitted; its preprocessing gives signals, rate and the
  /// normalisation.
  ActionRecognizer(std::shared_ptr<const LoadedModel> model, RecognizerOptions options = {});

  /// One frame: the anchors seen now. Returns what started, changed or ended.
  std::vector<RecognizerEvent> Update(double t, const std::vector<ObjectPosition>& objects);

  /// Takes over from the recogniser this one replaces (a new model): ends
  /// its live pairs at `t` (their kEnd events are returned, with the old
  /// model's classes), keeps its finished pairs when both models have the
  /// same classes, and numbers new pairs after its last, so that action ids
  /// stay unique across the swap.
  std::vector<RecognizerEvent> ContinueFrom(ActionRecognizer& previous, double t);

  /// A new scene (Frame::new_scene): ends the live pairs at `t` (their kEnd
  /// events are returned) and forgets where every anchor was, so that an
  /// anchor found elsewhere in the new scene has not moved there.
  std::vector<RecognizerEvent> Restart(double t);

  std::vector<PairRecognition> live() const;
  const std::deque<PairRecognition>& finished() const { return finished_; }
  const LoadedModel& model() const { return *model_; }
  const std::shared_ptr<const LoadedModel>& model_ptr() const { return model_; }

 private:
  struct Track {  // one anchor's recent positions
    std::string category;
    std::deque<std::pair<double, Eigen::Vector3f>> samples;  // the last few seconds
    double last_seen = 0;
    double last_moved = -1e300;
  };
  struct Pair {
    PairRecognition out;
    std::unique_ptr<OnlineState> state;
    Eigen::Vector3f origin = Eigen::Vector3f::Zero();
    double prev_t = 0;                  // the last input, interpolated from
    Eigen::Vector3f prev_a, prev_b;
    double next_sample = 0;             // the time of the next model sample
    std::optional<Eigen::Matrix<float, 6, 1>> prev_pos, prev_vel;
    int announced = -1;                 // the label last announced
    bool moving = true;                 // an anchor moved within move_window_s (samples count in the mean)
  };
  void Feed(Pair& pair, double t, const Eigen::Vector3f& a, const Eigen::Vector3f& b);
  void Sample(Pair& pair, const Eigen::Matrix<float, 6, 1>& pos);
  bool Ignored(const std::string& category) const;

  std::shared_ptr<const LoadedModel> model_;
  RecognizerOptions options_;
  std::map<std::string, Track> tracks_;
  std::vector<Pair> pairs_;
  std::deque<PairRecognition> finished_;
  std::uint64_t next_id_ = 1;
};

}  // namespace anchoring::learning

#endif  // ANCHORING_LEARNING_RECOGNIZER_H_
