// Training jobs: fitting an action model in the background while the daemon
// serves (issue "The service": POST /api/v1/models/train, GET /api/v1/jobs/{id}).
//
// A job gathers its labelled trajectories from a DataSource (the Engine's:
// the user's labelled episodes from the history, POST /api/v1/sentences, and
// the built-in data set of the simulated kitchen when it is cached), fits the
// model by the protocol of action_model_training.h (FitActionModel), saves it
// as MODELS_DIR/trained-JOB.json and hands it to OnModel (the Engine then
// recognises with it, when the request says activate).
//
// One job runs at a time, on the one worker thread this class owns; Start()
// while one runs answers kAborted naming it (HTTP 409), so a robot
// never fits two models on its two cores. Progress is the fit's epochs over
// its epoch budget, and the step says what is being done.
// Threads: every method is thread-safe; the destructor cancels the running
// job (the fit checks a stop token every epoch) and joins the worker.
#ifndef ANCHORING_PIPELINE_TRAINING_JOBS_H_
#define ANCHORING_PIPELINE_TRAINING_JOBS_H_

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stop_token>
#include <string>
#include <thread>
#include <vector>

#include "anchoring/core/status.h"
#include "anchoring/learning/experiment.h"
#include "anchoring/learning/model.h"

namespace anchoring::pipeline {

struct TrainRequest {
  std::string kind = "lstm";                          // lstm, hmm or crbm (learning::MakeModel)
  learning::Signals signals = learning::Signals::kPosVel;
  // learning::ProtocolOptions::late_starts; the built-in model's
  // (BuiltinActionModelOptions): online recognition takes pairs over
  // mid-action, and a job trained without them on one stir and one pour read
  // a stir taken over during its approach as pour (the API smoke test).
  std::vector<double> late_starts = {0.25, 0.5};
  bool builtin_data = true;  // add the built-in data set (the simulated kitchen) when it is cached
  bool labelled = true;      // add the user's labelled episodes
  bool activate = true;      // recognise with the new model once it is fitted
  int max_epochs = 0;        // 0: the model's own budget
};

/// The labelled trajectories a job trains on, and where they came from.
struct TrainingData {
  std::vector<learning::LabelledTrajectory> episodes;  // labels index `classes`
  std::vector<std::string> classes;
  int builtin = 0;   // how many came from the built-in data set
  int labelled = 0;  // how many from the user's labelled episodes
};

/// Fits `kind` on `data` by the paper's protocol (random 80/10/10 split of
/// the 36 rotations of each episode, early stopping on validation,
/// learning/experiment.h), reporting each epoch through `on_epoch`.
/// kInvalidArgument when there is nothing to train on or the kind is
/// unknown; kCancelled when `stop` is requested.
struct FittedActionModel {
  std::shared_ptr<const learning::LoadedModel> model;
  double test_accuracy = 0;  // per sample, on the held-out 10%
  std::int64_t test_samples = 0;
};
Result<FittedActionModel> FitActionModel(const TrainingData& data, const TrainRequest& request,
                                         const std::function<void(const learning::EpochReport&)>& on_epoch,
                                         std::stop_token stop);

enum class JobState { kQueued, kRunning, kSucceeded, kFailed, kCancelled };
const char* JobStateName(JobState state);  // "queued", "running", "succeeded", "failed", "cancelled"

struct JobInfo {
  std::uint64_t id = 0;
  JobState state = JobState::kQueued;
  TrainRequest request;
  double progress = 0;  // [0, 1]
  std::string step;     // "gathering data", "fitting lstm: epoch 3 of 100", ...
  std::chrono::system_clock::time_point created{};
  std::optional<std::chrono::system_clock::time_point> started, finished;
  std::string error;    // for kFailed
  // When it succeeded:
  std::string model_name;  // "trained-3"
  std::string model_path;
  int builtin_episodes = 0, labelled_episodes = 0;
  std::optional<double> test_accuracy;
  bool activated = false;
};

class TrainingJobs {
 public:
  using DataSource = std::function<Result<TrainingData>(const TrainRequest&, std::stop_token)>;
  using OnModel = std::function<void(std::shared_ptr<const learning::LoadedModel>, const JobInfo&)>;

  /// Saves models in `models_dir` (created when needed), numbering jobs after
  /// the trained-N.json files already there; `on_model` is called
  /// on the worker thread for each fitted model whose request says activate.
  TrainingJobs(std::filesystem::path models_dir, DataSource data, OnModel on_model);
  ~TrainingJobs();
  TrainingJobs(const TrainingJobs&) = delete;
  TrainingJobs& operator=(const TrainingJobs&) = delete;

  /// Queues a job and returns it. kInvalidArgument (field "kind") for an
  /// unknown model kind; kAborted (a conflict, HTTP 409) while another job is
  /// queued or running.
  Result<JobInfo> Start(TrainRequest request);
  /// Start()'s checks of the request alone (kind, max_epochs, some data asked for).
  static Status Validate(const TrainRequest& request);
  /// kNotFound for an id never given.
  Result<JobInfo> Find(std::uint64_t id) const;
  /// Every job, oldest first.
  std::vector<JobInfo> List() const;
  /// Blocks until job `id` is no longer queued or running, or `timeout`; its state then.
  Result<JobInfo> Wait(std::uint64_t id, std::chrono::milliseconds timeout) const;

 private:
  void Work(std::stop_token stop);
  void Run(std::uint64_t id, std::stop_token stop);
  void Update(std::uint64_t id, const std::function<void(JobInfo&)>& change);

  std::filesystem::path models_dir_;
  DataSource data_;
  OnModel on_model_;
  mutable std::mutex mutex_;  // guards jobs_, queue_, next_id_
  mutable std::condition_variable_any changed_;
  std::map<std::uint64_t, JobInfo> jobs_;
  std::deque<std::uint64_t> queue_;
  std::uint64_t next_id_ = 1;
  std::jthread worker_;  // last: joined first
};

}  // namespace anchoring::pipeline

#endif  // ANCHORING_PIPELINE_TRAINING_JOBS_H_
