#include "anchoring/pipeline/engine.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <tuple>

#include "anchoring/core/log.h"
#include "anchoring/pipeline/action_dataset.h"
#include "anchoring/pipeline/planner.h"
#include "apply_feedback.h"
#include "recognition_input.h"

namespace anchoring::pipeline {

namespace {
constexpr auto kRateWindow = std::chrono::seconds(2);
}

const char* ActionModelStateName(ActionModelState state) {
  switch (state) {
    case ActionModelState::kNone: return "none";
    case ActionModelState::kLoading: return "loading";
    case ActionModelState::kReady: return "ready";
    case ActionModelState::kFailed: return "failed";
  }
  return "unknown";
}

const char* SourceStateName(SourceState state) {
  switch (state) {
    case SourceState::kStarting: return "starting";
    case SourceState::kRunning: return "running";
    case SourceState::kEnded: return "ended";
    case SourceState::kFailed: return "failed";
  }
  return "unknown";
}

Result<std::unique_ptr<Engine>> Engine::Open(std::unique_ptr<sensor::FrameSource> source, EngineOptions options,
                                             Clock& clock) {
  ANCHORING_THROW_UNLESS(source != nullptr, "null source");
  ANCHORING_RETURN_IF_ERROR(source->Open());
  if (!options.classifier && options.make_classifier) {
    ANCHORING_ASSIGN_OR_RETURN(options.classifier, options.make_classifier());
  }
  std::unique_ptr<history::Store> store;
  if (!options.db_path.empty()) {
    ANCHORING_ASSIGN_OR_RETURN(store, history::Store::Open(options.db_path, options.store));
  }
  std::unique_ptr<affordance::ConceptNet> conceptnet;
  if (!options.conceptnet_db.empty()) {
    affordance::ConceptNetOptions cn;
    cn.db_path = options.conceptnet_db;
    cn.offline = options.conceptnet_offline || options.conceptnet_url.empty();
    cn.client = options.conceptnet_client;
    cn.client.base_url = options.conceptnet_url;
    ANCHORING_ASSIGN_OR_RETURN(conceptnet, affordance::ConceptNet::Open(cn));
  }
  auto engine = std::unique_ptr<Engine>(new Engine(std::move(source), options, clock, std::move(store)));
  engine->conceptnet_ = std::move(conceptnet);
  if (engine->store_) {
    // Continue where the last run stopped: same anchors (as lost until seen
    // again), same symbol counters.
    ANCHORING_ASSIGN_OR_RETURN(history::StoredState state, engine->store_->LoadState());
    LOG_INFO << "history " << options.db_path << ": " << state.anchors.size() << " anchors restored";
    engine->anchorer_.Restore(std::move(state.anchors), std::move(state.symbol_counters));
    engine->snapshot_ = engine->anchorer_.snapshot();
    engine->status_.anchors = engine->snapshot_->anchors.size();
  }
  return engine;
}

Engine::Engine(std::unique_ptr<sensor::FrameSource> source, EngineOptions options, Clock& clock,
               std::unique_ptr<history::Store> store)
    : options_(options),
      clock_(clock),
      player_(std::move(source), options.playback, clock),
      store_(std::move(store)),
      perceiver_(options.perceiver, options.classifier),
      anchorer_(options.anchorer),
      snapshot_(anchorer_.snapshot()) {
  status_.source = player_.source().description();
  status_.started = clock_.Now();
  status_.db_path = options.db_path;
  auto actions = std::make_shared<ActionsSnapshot>();
  actions->model_state = options.make_action_model ? ActionModelState::kLoading : ActionModelState::kNone;
  if (options.action_model) {
    actions->model_state = ActionModelState::kReady;
    actions->model_kind = options.action_model->model->kind();
    actions->model_name = options.action_model_name;
    actions->classes = options.action_model->classes;
    recognizer_ = std::make_unique<learning::ActionRecognizer>(options.action_model, options.recognizer);
  }
  status_.action_model = actions->model_state;
  actions_ = std::move(actions);
  if (!options_.models_dir.empty())
    training_ = std::make_unique<TrainingJobs>(
        options_.models_dir,
        [this](const TrainRequest& request, std::stop_token stop) { return GatherTrainingData(request, stop); },
        [this](std::shared_ptr<const learning::LoadedModel> model, const JobInfo& job) {
          AdoptActionModel(std::move(model), job.model_name);
        });
}

PerceptSet Engine::Perceive(const Frame& frame) {
  Result<PerceptSet> percepts = perceiver_.Perceive(frame);
  if (percepts.ok()) return std::move(percepts).value();
  // A malformed frame is logged and skipped: anchoring sees an empty frame,
  // so lifespans still run.
  LOG_WARNING << "frame " << frame.sequence << ": " << percepts.status();
  PerceptSet none;
  none.frame_sequence = frame.sequence;
  none.stamp = frame.stamp;
  none.new_scene = frame.new_scene;
  return none;
}

Engine::~Engine() { Stop(); }

void Engine::Start() {
  ANCHORING_THROW_UNLESS(!pipeline_thread_.joinable(), "Engine::Start called twice");
  pipeline_thread_ = std::jthread([this](std::stop_token stop) { Run(stop); });
  if (options_.log_stats) stats_thread_ = std::jthread([this](std::stop_token stop) { LogStats(stop); });
  if (options_.make_action_model && !options_.action_model)
    model_thread_ = std::jthread([this](std::stop_token stop) { MakeActionModel(stop); });
}

void Engine::Stop() {
  for (std::jthread* t : {&pipeline_thread_, &stats_thread_, &model_thread_})
    if (t->joinable()) t->request_stop();
  for (std::jthread* t : {&pipeline_thread_, &stats_thread_, &model_thread_})
    if (t->joinable()) t->join();
}

void Engine::MakeActionModel(std::stop_token stop) {
  Result<std::shared_ptr<const learning::LoadedModel>> model = options_.make_action_model(options_.classifier, stop);
  if (!model.ok() && model.status().code() == StatusCode::kCancelled) return;
  if (actions()->model_state != ActionModelState::kLoading) return;  // a newer model came first
  if (model.ok()) return AdoptActionModel(*model, options_.action_model_name);
  auto next = std::make_shared<ActionsSnapshot>();
  {
    std::lock_guard lock(actions_mutex_);
    *next = *actions_;
    next->model_state = ActionModelState::kFailed;
    next->model_error = model.status().ToString();
    LOG_ERROR << "action recognition is off: " << model.status();
    actions_ = next;
  }
  std::lock_guard lock(mutex_);
  status_.action_model = next->model_state;
}

void Engine::AdoptActionModel(std::shared_ptr<const learning::LoadedModel> model, const std::string& name) {
  {
    std::lock_guard lock(actions_mutex_);
    auto next = std::make_shared<ActionsSnapshot>(*actions_);
    next->model_state = ActionModelState::kReady;
    next->model_kind = model->model->kind();
    next->model_name = name;
    next->model_error.clear();
    next->classes = model->classes;
    pending_model_ = std::move(model);
    LOG_INFO << "action recognition: " << next->model_kind << " model " << name << " ready";
    actions_ = std::move(next);
  }
  std::lock_guard lock(mutex_);
  status_.action_model = ActionModelState::kReady;
}

Result<TrainingData> Engine::GatherTrainingData(const TrainRequest& request, std::stop_token stop) const {
  TrainingData data;
  data.classes = ActionClasses();
  if (request.builtin_data && !options_.builtin_dataset.empty() && std::filesystem::exists(options_.builtin_dataset)) {
    ANCHORING_ASSIGN_OR_RETURN(std::vector<ActionEpisode> builtin, LoadActionDataset(options_.builtin_dataset));
    ANCHORING_ASSIGN_OR_RETURN(std::vector<learning::LabelledTrajectory> labelled, Labelled(builtin));
    data.builtin = static_cast<int>(labelled.size());
    for (learning::LabelledTrajectory& l : labelled) data.episodes.push_back(std::move(l));
  }
  if (request.labelled && store_) {
    // The user's labelled episodes (POST /api/v1/sentences); one that names
    // fewer than two anchors, or whose anchors share no sample, is skipped.
    ANCHORING_ASSIGN_OR_RETURN(std::vector<history::EpisodeRecord> episodes, store_->Episodes({std::nullopt, 100'000}));
    for (const history::EpisodeRecord& e : episodes) {
      if (stop.stop_requested()) return CancelledError("training stopped");
      Result<learning::LabelledTrajectory> t = EpisodeTrajectories(e.episode_id);
      if (!t.ok()) {
        LOG_WARNING << "training: episode " << e.episode_id << " skipped: " << t.status();
        continue;
      }
      data.episodes.push_back(std::move(*t));
      ++data.labelled;
    }
  }
  if (stop.stop_requested()) return CancelledError("training stopped");
  return data;
}

Result<JobInfo> Engine::StartTraining(const TrainRequest& request) {
  if (!training_) return FailedPreconditionError("this daemon trains no models: it was started without a models folder");
  ANCHORING_RETURN_IF_ERROR(TrainingJobs::Validate(request));
  if (actions()->model_state == ActionModelState::kLoading)
    return AbortedError("the action model is still being made (see GET /api/v1/models); one fit at a time");
  // Nothing to train on is said at once, not by a job that fails.
  const bool builtin = request.builtin_data && !options_.builtin_dataset.empty() &&
                       std::filesystem::exists(options_.builtin_dataset);
  bool labelled = false;
  if (request.labelled && store_) {
    ANCHORING_ASSIGN_OR_RETURN(std::vector<history::EpisodeRecord> one, store_->Episodes({std::nullopt, 1}));
    labelled = !one.empty();
  }
  if (!builtin && !labelled)
    return FailedPreconditionError(
               "there is nothing to train on: no labelled episode (POST /api/v1/sentences)" +
               std::string(request.builtin_data ? " and the built-in data set is not cached (anchord models)"
                                                : " and builtin_data is false"))
        .WithDetail("field", request.labelled ? "labelled" : "builtin_data");
  return training_->Start(request);
}

Result<JobInfo> Engine::Job(std::uint64_t id) const {
  if (!training_) return NotFoundError("no training job " + std::to_string(id)).WithDetail("job_id", std::to_string(id));
  return training_->Find(id);
}

std::vector<JobInfo> Engine::Jobs() const { return training_ ? training_->List() : std::vector<JobInfo>{}; }

std::vector<Engine::ModelFile> Engine::ModelFiles() const {
  std::vector<ModelFile> out;
  std::error_code ec;
  if (options_.models_dir.empty()) return out;
  for (const auto& entry : std::filesystem::directory_iterator(options_.models_dir, ec)) {
    const std::filesystem::path& path = entry.path();
    if (path.extension() != ".json" || path.stem().extension() == ".dataset") continue;
    ModelFile file;
    file.name = path.stem().string();
    file.path = path.string();
    Result<learning::LoadedModel> loaded = learning::LoadModel(path);
    if (loaded.ok()) {
      file.kind = loaded->model->kind();
      file.classes = loaded->classes;
    } else {
      file.error = loaded.status().message();
    }
    out.push_back(std::move(file));
  }
  std::sort(out.begin(), out.end(), [](const ModelFile& a, const ModelFile& b) { return a.name < b.name; });
  return out;
}

namespace {

RecognizedAction ToRecognized(const learning::PairRecognition& p, const std::vector<std::string>& classes,
                              const std::function<std::optional<double>(const std::string&, const std::string&)>& affords) {
  RecognizedAction r;
  r.action_id = p.action_id;
  r.a = AnchorId(p.a);
  r.b = AnchorId(p.b);
  r.start = TimeFromSeconds(p.start);
  r.last = TimeFromSeconds(p.last);
  if (p.end) r.end = TimeFromSeconds(*p.end);
  r.samples = p.samples;
  r.averaged = p.averaged;
  for (Eigen::Index c = 0; c < p.mean.size() && c < static_cast<Eigen::Index>(classes.size()); ++c) {
    r.current.emplace_back(classes[c], p.current(c));
    r.mean.emplace_back(classes[c], p.mean(c));
  }
  if (const int label = p.label(); label >= 0 && label < static_cast<int>(classes.size())) {
    r.action = classes[label];
    r.probability = p.mean(label);
    r.mover_affords = affords(p.a, r.action);
    r.partner_affords = affords(p.b, r.action);
  }
  return r;
}

}  // namespace

// How often the pipeline asks again for an affordance that came from the
// offline base (upstream not answered yet): each ask costs the offline
// scoring on this thread (about 4 ms on the shared kitchen edges).
constexpr std::chrono::seconds kReaskAffordance{5};

std::optional<double> Engine::CategoryAffords(const std::string& anchor_id, const std::string& action) {
  if (!conceptnet_ || action.empty()) return std::nullopt;
  const auto category = category_of_.find(anchor_id);
  if (category == category_of_.end() || category->second.empty()) return std::nullopt;
  const auto key = std::make_pair(category->second, action);
  const auto now = std::chrono::steady_clock::now();
  auto known = affords_.find(key);
  if (known != affords_.end() && (known->second.final || now - known->second.asked < kReaskAffordance))
    return known->second.score;
  // Wait 0: the pipeline thread never blocks on the network; the service
  // fetches in the background and a later frame reads its cache.
  KnownAffordance k;
  k.asked = now;
  if (Result<affordance::Sourced<affordance::Affordance>> a = Affords(category->second, action, std::chrono::milliseconds(0));
      a.ok()) {
    k.score = a->value.score;
    k.final = a->source == affordance::Source::kUpstream || a->source == affordance::Source::kCache ||
              conceptnet_->health().offline;
  } else {
    k.final = conceptnet_->health().offline;  // an empty base stays empty until a restart
  }
  affords_[key] = k;
  return k.score;
}

std::vector<anchors::AnchorDelta> Engine::RepairAnchors(const PerceptSet& percepts) {
  if (!recognizer_ || !options_.feedback) return {};
  if (!feedback_) {
    // The pipeline thread never waits for upstream; AnchorFeedback keeps each answer.
    affordance::CommonSense knowledge = conceptnet_ ? affordance::CommonSenseOf(*conceptnet_) : affordance::CommonSense{};
    affordance::FeedbackOptions options = options_.feedback_options;
    options.recognizer = options_.recognizer;
    feedback_ = std::make_unique<affordance::AnchorFeedback>(recognizer_->model_ptr(), std::move(knowledge), options);
  }
  const perception::TableFrame table = table_ ? *table_ : perception::TableFrame::FromPlane(options_.fallback_table_plane);
  const auto to_table = [&table](const Eigen::Vector3f& p) { return InTableFrame(table, p); };
  const std::vector<affordance::FeedbackDecision> decisions =
      feedback_->Update(*anchorer_.snapshot(), recognizer_->live(), percepts.stamp, to_table);
  for (const affordance::FeedbackDecision& d : decisions)
    LOG_INFO << "feedback: " << affordance::FeedbackDecisionName(d.kind) << " " << d.anchor
             << (d.kind == affordance::FeedbackDecision::Kind::kMerge ? " into " + d.into.value() : "") << " as "
             << d.category << " (" << d.action << " with " << d.partner << ", score " << d.score << " against "
             << d.alternative << ")";
  return ApplyFeedback(anchorer_, decisions, percepts.stamp);
}

std::vector<anchors::AnchorEvent> Engine::RecognizeActions(const PerceptSet& percepts, const anchors::AnchorSet& set) {
  if (percepts.table_plane) table_ = perception::TableFrame::FromPlane(*percepts.table_plane);
  // A new model (the first, or a training job's): the recogniser and the
  // feedback start again with it; the old recogniser's live pairs end now
  // (their end events go to the history like any other), and action ids
  // continue after its last.
  std::vector<learning::RecognizerEvent> ended;
  std::vector<std::string> ended_classes;
  {
    std::lock_guard lock(actions_mutex_);
    published_table_ = table_;  // for table_frame() on other threads
    if (pending_model_) {
      auto next = std::make_unique<learning::ActionRecognizer>(pending_model_, options_.recognizer);
      if (recognizer_) {
        ended = next->ContinueFrom(*recognizer_, ToSeconds(percepts.stamp));
        ended_classes = recognizer_->model().classes;
      }
      recognizer_ = std::move(next);
      feedback_.reset();
      pending_model_.reset();
    }
  }
  if (!recognizer_) return {};
  // A new scene: its live pairs end, and where an anchor is found again is
  // not a motion (ActionRecognizer::Restart).
  std::vector<learning::RecognizerEvent> events;
  if (percepts.new_scene) events = recognizer_->Restart(ToSeconds(percepts.stamp));
  const perception::TableFrame table = table_ ? *table_ : perception::TableFrame::FromPlane(options_.fallback_table_plane);
  const std::vector<learning::ObjectPosition> objects = RecognitionInput(set, percepts.stamp, table);
  for (const learning::ObjectPosition& o : objects) category_of_[o.id] = o.category;
  for (learning::RecognizerEvent& e : recognizer_->Update(ToSeconds(percepts.stamp), objects)) events.push_back(std::move(e));
  const std::vector<std::string>& classes = recognizer_->model().classes;
  const auto affords = [this](const std::string& id, const std::string& action) { return CategoryAffords(id, action); };
  std::vector<anchors::AnchorEvent> out;
  const auto record = [&](const learning::RecognizerEvent& e, const std::vector<std::string>& names) {
    const RecognizedAction r = ToRecognized(e.pair, names, affords);
    char probability[16];
    std::snprintf(probability, sizeof probability, "%.3f", r.probability);
    for (const auto& [id, other, role] : {std::tuple(r.a, r.b, "mover"), std::tuple(r.b, r.a, "partner")}) {
      anchors::AnchorEvent event;
      event.kind = anchors::EventKind::kAction;
      event.anchor_id = id;
      event.stamp = percepts.stamp;
      event.details = {{"phase", learning::RecognizerEventName(e.kind)}, {"action", r.action},
                       {"probability", probability}, {"with", other.value()}, {"role", role},
                       {"action_id", std::to_string(r.action_id)}};
      out.push_back(std::move(event));
    }
    LOG_INFO << "action " << learning::RecognizerEventName(e.kind) << ": " << r.action << " (" << probability
             << ") " << r.a.value() << " with " << r.b.value();
  };
  for (const learning::RecognizerEvent& e : ended) record(e, ended_classes);
  for (const learning::RecognizerEvent& e : events) record(e, classes);
  // A new snapshot while anything is live or something just ended.
  std::lock_guard lock(actions_mutex_);
  if (events.empty() && ended.empty() && recognizer_->live().empty() && actions_->live.empty() &&
      actions_->table_frame == table_.has_value())
    return out;
  auto next = std::make_shared<ActionsSnapshot>(*actions_);
  next->table_frame = table_.has_value();
  next->live.clear();
  for (const learning::PairRecognition& p : recognizer_->live()) next->live.push_back(ToRecognized(p, classes, affords));
  next->finished.clear();
  for (const learning::PairRecognition& p : recognizer_->finished()) next->finished.push_back(ToRecognized(p, classes, affords));
  actions_ = std::move(next);
  return out;
}

bool Engine::WaitForSourceEnd(Duration timeout) const {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] {
    return status_.source_state == SourceState::kEnded || status_.source_state == SourceState::kFailed;
  });
}

void Engine::Run(std::stop_token stop) {
  {
    std::lock_guard lock(mutex_);
    status_.source_state = SourceState::kRunning;
  }
  while (!stop.stop_requested()) {
    Result<Frame> frame = player_.Next(stop);
    if (!frame.ok()) {
      const Status status = frame.status();
      if (status.code() == StatusCode::kCancelled) break;
      std::lock_guard lock(mutex_);
      if (status.code() == StatusCode::kOutOfRange) {
        status_.source_state = SourceState::kEnded;
        LOG_INFO << "source ended after " << status_.frames_received << " frames: " << status_.source;
      } else {
        status_.source_state = SourceState::kFailed;
        status_.source_error = status.ToString();
        LOG_ERROR << "source failed: " << status;
      }
      changed_.notify_all();
      break;
    }
    // The stages, in order, on this thread: perception, anchoring, history.
    const auto t0 = std::chrono::steady_clock::now();
    const PerceptSet percepts = Perceive(*frame);
    const auto t1 = std::chrono::steady_clock::now();
    anchors::AnchorDelta delta = anchorer_.Update(percepts);
    std::shared_ptr<const anchors::AnchorSet> snapshot = anchorer_.snapshot();
    const auto t2 = std::chrono::steady_clock::now();
    for (anchors::AnchorEvent& e : RecognizeActions(percepts, *snapshot)) delta.events.push_back(std::move(e));
    std::vector<anchors::AnchorDelta> repairs = RepairAnchors(percepts);
    if (!repairs.empty()) snapshot = anchorer_.snapshot();
    std::shared_ptr<CameraView> camera = MakeCameraView(*frame, percepts, delta, repairs, *snapshot);
    // Copied for the subscribers before the store takes the deltas.
    EngineEvent published;
    bool publish = false;
    {
      std::lock_guard lock(listeners_mutex_);
      publish = !listeners_.empty();
    }
    if (publish) {
      published.stamp = percepts.stamp;
      published.events = delta.events;
      auto removed = [&](const anchors::AnchorDelta& d) {
        for (const anchors::AnchorEvent& e : d.events)
          if (e.kind == anchors::EventKind::kDelete || e.kind == anchors::EventKind::kMerge)
            for (const anchors::Anchor& a : d.changed)
              if (a.anchor_id == e.anchor_id) published.removed.push_back(a);
      };
      removed(delta);
      for (const anchors::AnchorDelta& d : repairs) {
        published.events.insert(published.events.end(), d.events.begin(), d.events.end());
        removed(d);
      }
      // Recognition's events were appended to delta's after anchoring's; keep
      // them last, after the repairs.
      std::stable_partition(published.events.begin(), published.events.end(),
                            [](const anchors::AnchorEvent& e) { return e.kind != anchors::EventKind::kAction; });
      published.anchors = snapshot;
      published.actions = actions();
    }
    if (store_) {
      store_->Append(std::move(delta));
      for (anchors::AnchorDelta& d : repairs) store_->Append(std::move(d));
    }
    {
      std::lock_guard lock(snapshot_mutex_);
      snapshot_ = snapshot;
    }
    std::unique_lock lock(mutex_);
    if (percepts.table_plane && (!status_.table_plane || TableMoved(*status_.table_plane, *percepts.table_plane)))
      status_.table_plane = percepts.table_plane;
    status_.percepts = percepts.percepts.size();
    status_.anchors = snapshot->anchors.size();
    status_.live_actions = actions()->live.size();
    status_.perception_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    status_.anchoring_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
    ++status_.frames_received;
    status_.frame_width = frame->width;
    status_.frame_height = frame->height;
    status_.last_frame_stamp = frame->stamp;
    const auto now = std::chrono::steady_clock::now();
    arrivals_.push_back(now);
    while (!arrivals_.empty() && now - arrivals_.front() > kRateWindow) arrivals_.pop_front();
    changed_.notify_all();
    camera->frame = status_.frames_received;
    if (publish) {
      published.frame = status_.frames_received;
      published.perception_ms = status_.perception_ms;
      published.anchoring_ms = status_.anchoring_ms;
    }
    lock.unlock();
    {
      std::lock_guard camera_lock(snapshot_mutex_);
      camera_ = std::move(camera);
    }
    if (publish) Publish(std::move(published));
  }
}

void Engine::Publish(EngineEvent event) {
  std::lock_guard lock(listeners_mutex_);
  for (const auto& [id, listener] : listeners_) {
    try {
      listener(event);
    } catch (const std::exception& e) {
      LOG_ERROR << "engine listener " << id << " threw: " << e.what();
    }
  }
}

std::uint64_t Engine::Subscribe(EngineListener listener) {
  ANCHORING_THROW_UNLESS(listener != nullptr, "null listener");
  std::lock_guard lock(listeners_mutex_);
  const std::uint64_t id = next_listener_++;
  listeners_.emplace(id, std::move(listener));
  return id;
}

void Engine::Unsubscribe(std::uint64_t id) {
  std::lock_guard lock(listeners_mutex_);
  listeners_.erase(id);
}

double Engine::FrameRateLocked() const {
  if (arrivals_.size() < 2) return 0.0;
  const auto now = std::chrono::steady_clock::now();
  if (now - arrivals_.back() > kRateWindow) return 0.0;
  const double span = std::chrono::duration<double>(arrivals_.back() - arrivals_.front()).count();
  return span > 0 ? (arrivals_.size() - 1) / span : 0.0;
}

bool TableMoved(const Eigen::Vector4f& before, const Eigen::Vector4f& after) {
  const float nb = before.head<3>().norm(), na = after.head<3>().norm();
  if (!(nb > 0) || !(na > 0)) return true;
  const float cos_angle = before.head<3>().dot(after.head<3>()) / (nb * na);
  return cos_angle < std::cos(kTableMovedRadians) || std::abs(before.w() / nb - after.w() / na) > kTableMovedM;
}

EngineStatus Engine::status() const {
  std::lock_guard lock(mutex_);
  EngineStatus copy = status_;
  copy.frame_rate = FrameRateLocked();
  if (!arrivals_.empty())
    copy.last_frame_age_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - arrivals_.back()).count();
  return copy;
}

std::shared_ptr<const CameraView> Engine::camera() const {
  std::lock_guard lock(snapshot_mutex_);
  return camera_;
}


std::shared_ptr<const anchors::AnchorSet> Engine::anchors() const {
  std::lock_guard lock(snapshot_mutex_);
  return snapshot_;
}

std::shared_ptr<const ActionsSnapshot> Engine::actions() const {
  std::lock_guard lock(actions_mutex_);
  return actions_;
}

namespace {
Status NoHistory() {
  return FailedPreconditionError("anchord keeps no history in this run (start it with --db)");
}
}  // namespace

Result<history::AnchorRecord> Engine::FindAnchor(const AnchorId& id) const {
  const std::shared_ptr<const anchors::AnchorSet> set = anchors();
  if (const anchors::Anchor* a = set->Find(id)) {
    history::AnchorRecord r;
    r.anchor = *a;
    r.state = anchors::AnchorStateName(a->state);
    return r;
  }
  if (store_) return store_->FindAnchor(id);
  return NotFoundError("anchor '" + id.value() + "' does not exist").WithDetail("anchor_id", id.value());
}

Result<std::vector<history::AnchorRecord>> Engine::AnchorsAt(Time t, const std::optional<std::string>& category) const {
  if (!store_) return NoHistory();
  return store_->AnchorsAt(t, category);
}

Result<std::vector<history::PositionRecord>> Engine::History(const AnchorId& id, Time from, Time to,
                                                             std::size_t limit) const {
  if (!store_) return NoHistory();
  return store_->History(id, from, to, limit);
}

Result<std::vector<history::EventRecord>> Engine::Events(const history::EventQuery& query) const {
  if (!store_) return NoHistory();
  return store_->Events(query);
}

Status Engine::FlushHistory() { return store_ ? store_->Flush() : OkStatus(); }

Status Engine::ConceptNetReady() const {
  if (!conceptnet_)
    return FailedPreconditionError("anchord keeps no ConceptNet knowledge base in this run (start it with --db)");
  return OkStatus();
}

Result<affordance::Sourced<affordance::Affordance>> Engine::Affords(const std::string& concept_term,
                                                                    const std::string& action,
                                                                    std::chrono::milliseconds wait) const {
  ANCHORING_RETURN_IF_ERROR(ConceptNetReady());
  return conceptnet_->Affords(concept_term, action, wait);
}

Result<affordance::Sourced<std::vector<affordance::Edge>>> Engine::ConceptNetQuery(const affordance::EdgeQuery& query,
                                                                                   std::chrono::milliseconds wait) const {
  ANCHORING_RETURN_IF_ERROR(ConceptNetReady());
  return conceptnet_->Query(query, wait);
}

Result<affordance::Sourced<affordance::RelatednessValue>> Engine::ConceptNetRelatedness(
    const std::string& a, const std::string& b, std::chrono::milliseconds wait) const {
  ANCHORING_RETURN_IF_ERROR(ConceptNetReady());
  return conceptnet_->Relatedness(a, b, wait);
}

Result<affordance::Sourced<std::string>> Engine::ConceptNetUri(const std::string& language, const std::string& text,
                                                               std::chrono::milliseconds wait) const {
  ANCHORING_RETURN_IF_ERROR(ConceptNetReady());
  return conceptnet_->Uri(language, text, wait);
}

std::optional<affordance::ConceptNetHealth> Engine::ConceptNetHealth() const {
  if (!conceptnet_) return std::nullopt;
  return conceptnet_->health();
}

void Engine::LogStats(std::stop_token stop) {
  SystemClock wall;
  Time next = wall.Now();
  while (true) {
    next += std::chrono::seconds(1);
    if (!wall.SleepUntil(next, stop)) return;
    const EngineStatus s = status();
    char line[256];
    std::snprintf(line, sizeof line,
                  "stats: frames=%llu rate=%.1fHz size=%dx%d source=%s percepts=%zu anchors=%zu "
                  "perception=%.1fms anchoring=%.2fms",
                  static_cast<unsigned long long>(s.frames_received), s.frame_rate, s.frame_width, s.frame_height,
                  SourceStateName(s.source_state), s.percepts, s.anchors, s.perception_ms, s.anchoring_ms);
    LOG_INFO << line;
  }
}

perception::TableFrame Engine::table_frame() const {
  std::lock_guard lock(actions_mutex_);
  return published_table_ ? *published_table_ : perception::TableFrame::FromPlane(options_.fallback_table_plane);
}

Result<history::EpisodeRecord> Engine::LabelEpisode(const std::string& text, Time from, Time to) {
  ANCHORING_ASSIGN_OR_RETURN(language::ParsedSentence sentence, language::ParseSentence(text, "text"));
  if (!store_) return NoHistory();
  if (from > to)
    return InvalidArgumentError("from (" + FormatTime(from) + ") is after to (" + FormatTime(to) + ")")
        .WithDetail("field", "from");
  // The window may end within the last commit interval: wait for the writer
  // (this thread only; the pipeline keeps appending). A past writer error is
  // the history's, not this request's.
  store_->Flush().ok();
  // The anchors seen in the window: those existing at either end, and those
  // acquired inside it; each with its samples in the window.
  std::map<std::string, std::string> categories;  // anchor_id -> category
  for (Time t : {from, to}) {
    ANCHORING_ASSIGN_OR_RETURN(std::vector<history::AnchorRecord> at, store_->AnchorsAt(t));
    for (const history::AnchorRecord& r : at) categories[r.anchor.anchor_id.value()] = r.anchor.category;
  }
  history::EventQuery acquired;
  acquired.from = from;
  acquired.to = to;
  acquired.kind = "acquire";
  acquired.limit = 10'000;
  ANCHORING_ASSIGN_OR_RETURN(std::vector<history::EventRecord> events, store_->Events(acquired));
  for (const history::EventRecord& e : events) {
    if (categories.count(e.event.anchor_id.value())) continue;
    Result<history::AnchorRecord> r = store_->FindAnchor(e.event.anchor_id);
    if (r.ok()) categories[e.event.anchor_id.value()] = r->anchor.category;
  }
  std::vector<SeenAnchor> seen;
  for (const auto& [id, category] : categories) {
    ANCHORING_ASSIGN_OR_RETURN(std::vector<history::PositionRecord> samples,
                               store_->History(AnchorId(id), from, to, 1'000'000));
    if (samples.empty()) continue;
    SeenAnchor s{AnchorId(id), category, samples.size(), 0.0};
    for (std::size_t i = 1; i < samples.size(); ++i) s.path_m += (samples[i].position - samples[i - 1].position).norm();
    seen.push_back(std::move(s));
  }
  ANCHORING_ASSIGN_OR_RETURN(std::vector<history::EpisodeAnchor> bound, BindObjects(sentence, seen));
  history::EpisodeRecord episode;
  episode.action = sentence.action;
  episode.from = from;
  episode.to = to;
  episode.source = "sentence";
  episode.text = text;
  episode.created = clock_.Now();
  episode.anchors = std::move(bound);
  return store_->AppendEpisode(std::move(episode));
}

Result<std::vector<history::EpisodeRecord>> Engine::Episodes(const history::EpisodeQuery& query) const {
  if (!store_) return NoHistory();
  return store_->Episodes(query);
}

Result<history::EpisodeRecord> Engine::FindEpisode(std::int64_t episode_id) const {
  if (!store_) return NoHistory();
  return store_->FindEpisode(episode_id);
}

Result<learning::LabelledTrajectory> Engine::EpisodeTrajectories(std::int64_t episode_id) const {
  ANCHORING_ASSIGN_OR_RETURN(history::EpisodeRecord episode, FindEpisode(episode_id));
  std::vector<history::PositionRecord> samples[2];
  for (const history::EpisodeAnchor& a : episode.anchors) {
    const int slot = a.trajectory_slot == "mover" ? 0 : a.trajectory_slot == "partner" ? 1 : -1;
    if (slot < 0) continue;
    ANCHORING_ASSIGN_OR_RETURN(samples[slot], store_->History(a.anchor_id, episode.from, episode.to, 1'000'000));
  }
  return EpisodeTrajectory(episode, samples[0], samples[1], table_frame());
}

}  // namespace anchoring::pipeline
