// Engine: the one place that wires the stages (source -> perception ->
// anchoring -> history -> learning/affordance) and owns their threads.
//
// Inputs:  a FrameSource (opened here) and the Clock.
// Outputs: EngineStatus, a thread-safe summary of what the pipeline is doing,
//          for /api/v1/health and the once-a-second stats log line; the
//          anchors; the online action recognition (ActionsSnapshot).
// Threads: Start() runs the pipeline on one thread, the stats logger on
//          another, and the making of the action model (which may train it,
//          minutes at first start) on a third; Stop() ends all within a
//          second. The queries may be called from any thread.
#ifndef ANCHORING_PIPELINE_ENGINE_H_
#define ANCHORING_PIPELINE_ENGINE_H_

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stop_token>
#include <string>
#include <thread>

#include "anchoring/affordance/conceptnet.h"
#include "anchoring/affordance/feedback.h"
#include "anchoring/anchors/anchorer.h"
#include "anchoring/core/status.h"
#include "anchoring/core/time.h"
#include "anchoring/history/store.h"
#include "anchoring/learning/experiment.h"
#include "anchoring/learning/recognizer.h"
#include "anchoring/perception/description.h"
#include "anchoring/perception/perceiver.h"
#include "anchoring/pipeline/camera_view.h"
#include "anchoring/pipeline/training_jobs.h"
#include "anchoring/sensor/frame_source.h"

namespace anchoring::pipeline {

struct EngineOptions {
  sensor::PlaybackOptions playback;
  bool log_stats = true;  // one stats line per second on stderr
  anchors::AnchorerOptions anchorer;
  /// The SQLite history; empty keeps none (then the past-time queries answer
  /// kFailedPrecondition).
  std::string db_path;
  history::StoreOptions store;
  perception::PerceiverOptions perceiver;
  /// The category classifier; null leaves percepts without categories.
  std::shared_ptr<const perception::Classifier> classifier;
  /// Or a way to make one, called by Open() after the source opened (so that
  /// a missing camera fails at once, before a classifier trains or loads).
  std::function<Result<std::shared_ptr<const perception::Classifier>>()> make_classifier;
  /// The action model for online recognition, ready at once; or (when null)
  /// one made on its own thread after
  /// Start() (with the classifier above, and a stop token that Stop()
  /// requests); recognition begins when it returns. Empty: no recognition.
  std::function<Result<std::shared_ptr<const learning::LoadedModel>>(
      std::shared_ptr<const perception::Classifier> classifier, std::stop_token stop)>
      make_action_model;
  std::shared_ptr<const learning::LoadedModel> action_model;
  learning::RecognizerOptions recognizer;
  /// The up axis for recognition until perception finds a table (sources of
  /// detections never do): the plane through the camera with this normal;
  /// the default is a level camera's up, -y (y points down in the image).
  Eigen::Vector4f fallback_table_plane = Eigen::Vector4f(0, -1, 0, 0);
  /// The offline ConceptNet knowledge base (affordance/knowledge_base.h)
  /// and the cache of upstream answers, usually the history's own database
  /// file; empty keeps none.
  std::string conceptnet_db;
  /// The ConceptNet web API asked when the cache has no answer
  /// (affordance/conceptnet.h); empty, or conceptnet_offline, asks none.
  std::string conceptnet_url;
  bool conceptnet_offline = false;
  /// Client options other than the URL (timeouts, retries, breaker, rate).
  affordance::ConceptNetClientOptions conceptnet_client;
  /// Feedback of recognised actions into anchoring (paper §4.4,
  /// affordance/feedback.h): merges and relabels, with the ConceptNet base's
  /// affordance and relatedness when there is one. Needs action recognition.
  bool feedback = true;
  affordance::FeedbackOptions feedback_options;
  /// The action model's name in /api/v1/models ("builtin", a file's path).
  std::string action_model_name;
  /// Where training jobs save their models (training_jobs.h, POST
  /// /api/v1/models/train); empty: StartTraining answers kFailedPrecondition.
  std::string models_dir;
  /// The built-in data set (saved beside the built-in model by
  /// action_model_training.h), which a job adds to the labelled episodes
  /// when asked and when the file exists.
  std::string builtin_dataset;
};

/// The action model's state: none configured, being made (loaded or
/// trained), ready, or failed (with the reason).
enum class ActionModelState { kNone, kLoading, kReady, kFailed };
const char* ActionModelStateName(ActionModelState state);  // "none", "loading", "ready", "failed"

/// Online action recognition now (paper §4.3, learning/recognizer.h).
/// Times are the frames' stamps.
struct RecognizedAction {
  std::uint64_t action_id = 0;
  AnchorId a, b;  // a's motion started the pair
  Time start{}, last{};
  std::optional<Time> end;
  int samples = 0;
  int averaged = 0;  // the samples in `mean`: those taken while an anchor moved
  std::vector<std::pair<std::string, double>> current;  // the last sample's probability per class
  std::vector<std::pair<std::string, double>> mean;     // averaged over the samples so far
  std::string action;                                   // arg-max of mean; "" before the first sample
  double probability = 0;                               // its mean probability
  /// Whether each anchor's category affords the action, from the offline
  /// ConceptNet base (KnowledgeBase::Affords score); empty without a base,
  /// a category or an action. A first step of the paper's §4.4 feedback:
  /// it ranks the candidate pairs (a spoon stirs; a cup beside it does not).
  std::optional<double> mover_affords, partner_affords;
};
struct ActionsSnapshot {
  ActionModelState model_state = ActionModelState::kNone;
  std::string model_error;   // for kFailed
  std::string model_kind;    // "lstm", ... when ready
  std::string model_name;    // EngineOptions::action_model_name, or the training job's "trained-N"
  std::vector<std::string> classes;
  std::vector<RecognizedAction> live;      // by action_id
  std::vector<RecognizedAction> finished;  // the last ones, oldest first
  bool table_frame = false;  // false while no table has been seen: positions are then about the fallback up axis
};

/// What the source is doing.
enum class SourceState { kStarting, kRunning, kEnded, kFailed };
const char* SourceStateName(SourceState state);  // "starting", "running", "ended", "failed"

struct EngineStatus {
  std::string source;            // FrameSource::description()
  SourceState source_state = SourceState::kStarting;
  std::string source_error;      // why the source failed, for kFailed
  std::uint64_t frames_received = 0;
  double frame_rate = 0.0;       // frames per second over the last 2 s of arrivals
  int frame_width = 0;           // of the last frame
  int frame_height = 0;
  Time last_frame_stamp{};
  Time started{};
  std::size_t percepts = 0;        // in the last frame
  std::size_t anchors = 0;         // known now (active and lost)
  double perception_ms = 0.0;      // the last frame's
  double anchoring_ms = 0.0;
  std::string db_path;             // "" without history
  ActionModelState action_model = ActionModelState::kNone;
  std::size_t live_actions = 0;
  /// Seconds since the last frame arrived (steady clock, whatever the
  /// frames' stamps say); nullopt before the first. A camera that stopped
  /// sending shows here before its source reports a failure.
  std::optional<double> last_frame_age_s;
  /// The last table found, n . p + d = 0 in the camera frame, n pointing up
  /// (PerceptSet::table_plane); nullopt while none has been seen. Kept
  /// until a new one differs by more than kTableMovedRadians or kTableMovedM
  /// (TableMoved), so that a map drawn on it holds still through the
  /// fit's frame-to-frame noise.
  std::optional<Eigen::Vector4f> table_plane;
};

inline constexpr float kTableMovedRadians = 0.0175f;  // 1 degree
inline constexpr float kTableMovedM = 0.01f;
/// Whether two planes n . p + d = 0 (n need not be unit) differ by more than
/// kTableMovedRadians between the normals or kTableMovedM in distance from the camera.
bool TableMoved(const Eigen::Vector4f& before, const Eigen::Vector4f& after);

/// One frame's outcome, handed to subscribers (Engine::Subscribe) on the
/// pipeline thread after the frame is done: its anchor events (anchoring's,
/// the feedback's merges and relabels, and recognition's kAction ones, in
/// that order), the anchor space and the action recognition after it.
struct EngineEvent {
  std::uint64_t frame = 0;  // frames_received after this frame (1 for the first)
  Time stamp{};             // the frame's stamp
  std::vector<anchors::AnchorEvent> events;
  std::shared_ptr<const anchors::AnchorSet> anchors;
  std::shared_ptr<const ActionsSnapshot> actions;
  /// Anchors this frame removed (deleted, or merged into another), as they
  /// were when removed: they are no longer in `anchors`.
  std::vector<anchors::Anchor> removed;
  double perception_ms = 0.0;
  double anchoring_ms = 0.0;
};

/// Called on the pipeline thread once per frame. It must return quickly and
/// never block (copy what it needs and hand it to another thread); it must
/// not call Subscribe or Unsubscribe.
using EngineListener = std::function<void(const EngineEvent&)>;

class Engine {
 public:
  /// Opens the source and the history (restoring the anchors it recorded).
  /// Returns the source's Open() failure (kNotFound for a missing file or
  /// device, ...) or the store's, with its message for the user.
  static Result<std::unique_ptr<Engine>> Open(std::unique_ptr<sensor::FrameSource> source, EngineOptions options,
                                              Clock& clock);
  ~Engine();
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  /// Starts the pipeline and stats threads. Calling it twice is a programmer error.
  void Start();
  /// Stops both threads and joins them; idempotent.
  void Stop();
  /// Blocks until the source has ended or failed, or `timeout` passes; true if it did.
  bool WaitForSourceEnd(Duration timeout) const;

  EngineStatus status() const;

  // Queries for the server; thread-safe.

  /// The anchor space now: an immutable snapshot, replaced after each frame.
  std::shared_ptr<const anchors::AnchorSet> anchors() const;
  /// The online action recognition now: an immutable snapshot.
  std::shared_ptr<const ActionsSnapshot> actions() const;
  /// The last frame's image and boxes; null before the first frame. Set
  /// before the frame's listeners are called (so they may read it).
  std::shared_ptr<const CameraView> camera() const;
  /// One anchor: from the live snapshot, else (deleted ones) from the history.
  /// kNotFound when no anchor ever had that id.
  Result<history::AnchorRecord> FindAnchor(const AnchorId& id) const;
  /// The anchor space at a past time (history). kFailedPrecondition without a store.
  Result<std::vector<history::AnchorRecord>> AnchorsAt(Time t, const std::optional<std::string>& category) const;
  /// One anchor's position samples in [from, to] (history), oldest first.
  Result<std::vector<history::PositionRecord>> History(const AnchorId& id, Time from, Time to,
                                                       std::size_t limit) const;
  Result<std::vector<history::EventRecord>> Events(const history::EventQuery& query) const;
  /// Waits until the history has committed everything so far.
  Status FlushHistory();

  // ConceptNet (paper §4.4): upstream, its cache or the offline base, the
  // answer saying which (affordance/conceptnet.h); a caller waits at most
  // `wait` for upstream. kFailedPrecondition without a database;
  // kUnavailable when nothing answered and the offline base is empty.
  Result<affordance::Sourced<affordance::Affordance>> Affords(
      const std::string& concept_term, const std::string& action,
      std::chrono::milliseconds wait = affordance::ConceptNet::kProxyWait) const;
  Result<affordance::Sourced<std::vector<affordance::Edge>>> ConceptNetQuery(
      const affordance::EdgeQuery& query, std::chrono::milliseconds wait = affordance::ConceptNet::kProxyWait) const;
  Result<affordance::Sourced<affordance::RelatednessValue>> ConceptNetRelatedness(
      const std::string& a, const std::string& b,
      std::chrono::milliseconds wait = affordance::ConceptNet::kProxyWait) const;
  Result<affordance::Sourced<std::string>> ConceptNetUri(
      const std::string& language, const std::string& text,
      std::chrono::milliseconds wait = affordance::ConceptNet::kProxyWait) const;
  /// The service's counters; nullopt without a database.
  std::optional<affordance::ConceptNetHealth> ConceptNetHealth() const;

  // Labelled episodes (issue 8; planner.h binds and converts). Thread-safe;
  // they read and write the history on the caller's thread (the store's own
  // connection), never on the pipeline thread, which they do not wait for.

  /// Labels [from, to] with a sentence: parses it (language/parser.h),
  /// binds its objects to the anchors seen in the window (BindObjects) and
  /// stores the episode. kInvalidArgument with details field "text" and
  /// words for words it does not know or a category no anchor in the window
  /// has; kInvalidArgument naming "from" when from > to; kFailedPrecondition
  /// without a history; the store's errors (kUnavailable when busy).
  Result<history::EpisodeRecord> LabelEpisode(const std::string& text, Time from, Time to);
  /// The stored episodes, newest first. kFailedPrecondition without a history.
  Result<std::vector<history::EpisodeRecord>> Episodes(const history::EpisodeQuery& query) const;
  /// kNotFound for an unknown id; kFailedPrecondition without a history.
  Result<history::EpisodeRecord> FindEpisode(std::int64_t episode_id) const;
  /// The episode as a learning trajectory pair (EpisodeTrajectory) in the
  /// table frame of table_frame(); kNotFound, kFailedPrecondition as there.
  Result<learning::LabelledTrajectory> EpisodeTrajectories(std::int64_t episode_id) const;
  /// The table frame recognition uses: the last table seen, else the fallback plane's.
  perception::TableFrame table_frame() const;
  // Subscriptions (the server's WebSocket stream); thread-safe.

  /// Adds a listener for every frame from the next one on; returns its id
  /// for Unsubscribe. The engine knows nothing of who listens.
  std::uint64_t Subscribe(EngineListener listener);
  /// Removes a listener. When it returns, the listener is not running and
  /// will not be called again. Unknown ids are ignored.
  void Unsubscribe(std::uint64_t id);

  // Training (training_jobs.h): a job fits a model on the labelled episodes
  // and, when asked, the built-in data set, saves it in models_dir, and (when
  // request.activate) the recogniser continues with it (its live pairs start
  // again). kFailedPrecondition without models_dir; kAborted while a job runs.
  Result<JobInfo> StartTraining(const TrainRequest& request);
  Result<JobInfo> Job(std::uint64_t id) const;
  std::vector<JobInfo> Jobs() const;
  /// The model files in models_dir (*.json), by name.
  struct ModelFile {
    std::string name;  // the file's stem: "builtin_actions-v4", "trained-3"
    std::string path;
    std::string kind;  // from the file; "" when it is unreadable
    std::vector<std::string> classes;
    std::string error;  // why it is unreadable
  };
  std::vector<ModelFile> ModelFiles() const;

 private:
  Engine(std::unique_ptr<sensor::FrameSource> source, EngineOptions options, Clock& clock,
         std::unique_ptr<history::Store> store);
  /// Frame -> percepts: detections directly, organized frames through perception.
  PerceptSet Perceive(const Frame& frame);
  void Run(std::stop_token stop);
  void LogStats(std::stop_token stop);
  void MakeActionModel(std::stop_token stop);
  /// After anchoring: feeds the recogniser; returns its events as anchor
  /// events (kAction) for the history.
  std::vector<anchors::AnchorEvent> RecognizeActions(const PerceptSet& percepts, const anchors::AnchorSet& set);
  double FrameRateLocked() const;

  EngineOptions options_;
  Clock& clock_;
  sensor::Player player_;
  std::unique_ptr<history::Store> store_;  // null without history
  std::unique_ptr<affordance::ConceptNet> conceptnet_;  // null without a database
  Status ConceptNetReady() const;
  perception::Perceiver perceiver_;        // pipeline thread only
  anchors::Anchorer anchorer_;             // pipeline thread only
  mutable std::mutex snapshot_mutex_;      // guards snapshot_ and camera_ (the pointers, not their values)
  std::shared_ptr<const anchors::AnchorSet> snapshot_;
  std::shared_ptr<const CameraView> camera_;
  mutable std::mutex mutex_;  // guards status_ and arrivals_
  mutable std::condition_variable_any changed_;
  EngineStatus status_;
  std::deque<std::chrono::steady_clock::time_point> arrivals_;
  // Action recognition: the model arrives from model_thread_ (guarded by
  // actions_mutex_), the recogniser lives on the pipeline thread.
  mutable std::mutex actions_mutex_;  // guards actions_, pending_model_ and published_table_
  std::shared_ptr<const ActionsSnapshot> actions_;
  std::shared_ptr<const learning::LoadedModel> pending_model_;
  std::optional<perception::TableFrame> published_table_;  // table_ for other threads
  std::unique_ptr<learning::ActionRecognizer> recognizer_;  // pipeline thread only
  std::unique_ptr<affordance::AnchorFeedback> feedback_;    // pipeline thread only; made with recognizer_
  /// After recognition: the feedback's merges and relabels, applied to the anchorer.
  std::vector<anchors::AnchorDelta> RepairAnchors(const PerceptSet& percepts);
  std::optional<perception::TableFrame> table_;             // pipeline thread only: the last table seen
  // Pipeline thread only: each recognised anchor's last category, and the
  // service's answer per (category, action): kept when it came from
  // upstream or the cache, asked again (wait 0) at most every 5 s while
  // it came from the offline base or a stale entry.
  std::map<std::string, std::string> category_of_;
  struct KnownAffordance {
    std::optional<double> score;
    bool final = false;
    std::chrono::steady_clock::time_point asked;
  };
  std::map<std::pair<std::string, std::string>, KnownAffordance> affords_;
  std::optional<double> CategoryAffords(const std::string& anchor_id, const std::string& action);
  // Held while the pipeline thread calls the listeners, so that Unsubscribe
  // waits for a call in progress (listeners are quick by contract).
  std::mutex listeners_mutex_;
  std::map<std::uint64_t, EngineListener> listeners_;
  std::uint64_t next_listener_ = 1;
  void Publish(EngineEvent event);

  /// Hands a model to the pipeline thread, which recognises with it from the next frame.
  void AdoptActionModel(std::shared_ptr<const learning::LoadedModel> model, const std::string& name);
  std::unique_ptr<TrainingJobs> training_;  // null without models_dir
  Result<TrainingData> GatherTrainingData(const TrainRequest& request, std::stop_token stop) const;
  std::jthread pipeline_thread_;
  std::jthread stats_thread_;
  std::jthread model_thread_;
};

}  // namespace anchoring::pipeline

#endif  // ANCHORING_PIPELINE_ENGINE_H_
