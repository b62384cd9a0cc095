#include "anchoring/pipeline/training_jobs.h"

#include <charconv>
#include <cstdio>

#include "anchoring/core/log.h"

namespace anchoring::pipeline {

Result<FittedActionModel> FitActionModel(const TrainingData& data, const TrainRequest& request,
                                         const std::function<void(const learning::EpochReport&)>& on_epoch,
                                         std::stop_token stop) {
  if (data.episodes.empty())
    return InvalidArgumentError("there is nothing to train on: no labelled episode and no built-in data set")
        .WithDetail("field", "episodes");
  if (data.classes.empty()) return InvalidArgumentError("the training data has no classes");
  learning::ProtocolOptions protocol;
  protocol.signals = request.signals;
  protocol.split = learning::Split::kRandom;
  protocol.late_starts = request.late_starts;
  ANCHORING_ASSIGN_OR_RETURN(learning::PreparedData prepared, learning::Prepare(data.episodes, protocol));
  ANCHORING_ASSIGN_OR_RETURN(std::unique_ptr<learning::ActionModel> model, learning::MakeModel(request.kind));
  learning::FitOptions fit;
  fit.stop = stop;
  if (request.max_epochs > 0) fit.max_epochs = request.max_epochs;
  fit.on_epoch = on_epoch;
  const int classes = static_cast<int>(data.classes.size());
  ANCHORING_RETURN_IF_ERROR(model->Fit(prepared.train, prepared.validation, classes, fit));
  FittedActionModel out;
  const learning::Scores scores = learning::Score(*model, prepared.test, classes);
  out.test_accuracy = scores.per_sample_accuracy;
  out.test_samples = scores.samples;
  auto loaded = std::make_shared<learning::LoadedModel>();
  loaded->model = std::move(model);
  loaded->classes = data.classes;
  loaded->preprocessing = prepared.preprocessing;
  loaded->participants = learning::CountParticipants(data.episodes, data.classes);
  out.model = std::move(loaded);
  return out;
}

const char* JobStateName(JobState state) {
  switch (state) {
    case JobState::kQueued: return "queued";
    case JobState::kRunning: return "running";
    case JobState::kSucceeded: return "succeeded";
    case JobState::kFailed: return "failed";
    case JobState::kCancelled: return "cancelled";
  }
  return "unknown";
}

TrainingJobs::TrainingJobs(std::filesystem::path models_dir, DataSource data, OnModel on_model)
    : models_dir_(std::move(models_dir)), data_(std::move(data)), on_model_(std::move(on_model)) {
  ANCHORING_THROW_UNLESS(static_cast<bool>(data_), "TrainingJobs needs a data source");
  // Job ids name the model files: continue after the trained-N.json already
  // there (a restarted daemon must not write over a model in use).
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(models_dir_, ec)) {
    const std::string stem = entry.path().stem().string();
    if (entry.path().extension() != ".json" || stem.rfind("trained-", 0) != 0) continue;
    std::uint64_t n = 0;
    const char* first = stem.data() + 8;
    const auto [end, err] = std::from_chars(first, stem.data() + stem.size(), n);
    if (err == std::errc() && end == stem.data() + stem.size() && n >= next_id_) next_id_ = n + 1;
  }
  worker_ = std::jthread([this](std::stop_token stop) { Work(stop); });
}

TrainingJobs::~TrainingJobs() {
  worker_.request_stop();
  changed_.notify_all();
  if (worker_.joinable()) worker_.join();
}

Status TrainingJobs::Validate(const TrainRequest& request) {
  if (Result<std::unique_ptr<learning::ActionModel>> probe = learning::MakeModel(request.kind); !probe.ok())
    return InvalidArgumentError("unknown model kind '" + request.kind + "'; use lstm, hmm or crbm")
        .WithDetail("field", "kind");
  if (request.max_epochs < 0)
    return InvalidArgumentError("max_epochs is " + std::to_string(request.max_epochs) + "; expected >= 0")
        .WithDetail("field", "max_epochs");
  if (!request.builtin_data && !request.labelled)
    return InvalidArgumentError("builtin_data and labelled are both false: there would be nothing to train on")
        .WithDetail("field", "labelled");
  return OkStatus();
}

Result<JobInfo> TrainingJobs::Start(TrainRequest request) {
  ANCHORING_RETURN_IF_ERROR(Validate(request));
  std::lock_guard lock(mutex_);
  for (const auto& [id, job] : jobs_)
    if (job.state == JobState::kQueued || job.state == JobState::kRunning)
      return AbortedError("training job " + std::to_string(id) + " is " + JobStateName(job.state) +
                                     "; one job runs at a time")
          .WithDetail("job_id", std::to_string(id));
  JobInfo job;
  job.id = next_id_++;
  job.request = std::move(request);
  job.created = std::chrono::system_clock::now();
  job.step = "queued";
  jobs_[job.id] = job;
  queue_.push_back(job.id);
  changed_.notify_all();
  return job;
}

Result<JobInfo> TrainingJobs::Find(std::uint64_t id) const {
  std::lock_guard lock(mutex_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return NotFoundError("no training job " + std::to_string(id)).WithDetail("job_id", std::to_string(id));
  return it->second;
}

std::vector<JobInfo> TrainingJobs::List() const {
  std::lock_guard lock(mutex_);
  std::vector<JobInfo> out;
  for (const auto& [id, job] : jobs_) out.push_back(job);
  return out;
}

Result<JobInfo> TrainingJobs::Wait(std::uint64_t id, std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return NotFoundError("no training job " + std::to_string(id)).WithDetail("job_id", std::to_string(id));
  changed_.wait_for(lock, timeout, [&] {
    const JobState s = jobs_.at(id).state;
    return s != JobState::kQueued && s != JobState::kRunning;
  });
  return jobs_.at(id);
}

void TrainingJobs::Update(std::uint64_t id, const std::function<void(JobInfo&)>& change) {
  std::lock_guard lock(mutex_);
  change(jobs_.at(id));
  changed_.notify_all();
}

void TrainingJobs::Work(std::stop_token stop) {
  while (!stop.stop_requested()) {
    std::uint64_t id = 0;
    {
      std::unique_lock lock(mutex_);
      changed_.wait(lock, stop, [&] { return !queue_.empty(); });
      if (stop.stop_requested()) break;
      id = queue_.front();
      queue_.pop_front();
    }
    Run(id, stop);
  }
  // Jobs left in the queue at shutdown never ran.
  std::lock_guard lock(mutex_);
  for (std::uint64_t id : queue_) {
    jobs_.at(id).state = JobState::kCancelled;
    jobs_.at(id).step = "the daemon stopped before the job ran";
  }
  queue_.clear();
  changed_.notify_all();
}

void TrainingJobs::Run(std::uint64_t id, std::stop_token stop) {
  TrainRequest request;
  Update(id, [&](JobInfo& job) {
    job.state = JobState::kRunning;
    job.started = std::chrono::system_clock::now();
    job.step = "gathering the labelled episodes";
    request = job.request;
  });
  auto fail = [&](const Status& status) {
    const bool cancelled = status.code() == StatusCode::kCancelled;
    Update(id, [&](JobInfo& job) {
      job.state = cancelled ? JobState::kCancelled : JobState::kFailed;
      job.finished = std::chrono::system_clock::now();
      job.error = status.message();
      job.step = cancelled ? "cancelled" : "failed";
    });
    if (cancelled) LOG_INFO << "training job " << id << " cancelled";
    else LOG_WARNING << "training job " << id << " failed: " << status;
  };
  Result<TrainingData> data = data_(request, stop);
  if (!data.ok()) return fail(data.status());
  Update(id, [&](JobInfo& job) {
    job.builtin_episodes = data->builtin;
    job.labelled_episodes = data->labelled;
    job.step = "fitting " + request.kind + " on " + std::to_string(data->episodes.size()) + " episodes";
  });
  LOG_INFO << "training job " << id << ": " << request.kind << " on " << data->labelled << " labelled and "
           << data->builtin << " built-in episodes";
  Result<FittedActionModel> fitted = FitActionModel(
      *data, request,
      [&](const learning::EpochReport& r) {
        Update(id, [&](JobInfo& job) {
          job.progress = r.max_epochs > 0 ? std::min(0.99, static_cast<double>(r.epoch) / r.max_epochs) : 0;
          char step[120];
          std::snprintf(step, sizeof step, "fitting %s: epoch %d of at most %d, validation %.1f%%", request.kind.c_str(),
                        r.epoch, r.max_epochs, 100 * r.validation_accuracy);
          job.step = step;
        });
      },
      stop);
  if (!fitted.ok()) return fail(fitted.status());
  const std::string name = "trained-" + std::to_string(id);
  const std::filesystem::path path = models_dir_ / (name + ".json");
  std::error_code ec;
  std::filesystem::create_directories(models_dir_, ec);
  if (Status saved = learning::SaveModel(*fitted->model->model, fitted->model->classes, fitted->model->preprocessing, path,
                                          fitted->model->participants);
      !saved.ok())
    return fail(saved);
  // The model is live before the job says succeeded, so that a client that
  // polls the job sees the new recognition as soon as it sees success.
  const bool activate = request.activate && static_cast<bool>(on_model_);
  JobInfo done;
  Update(id, [&](JobInfo& job) {
    job.model_name = name;
    job.model_path = path.string();
    if (fitted->test_samples > 0) job.test_accuracy = fitted->test_accuracy;
    job.activated = activate;
    done = job;
  });
  if (activate) on_model_(fitted->model, done);
  Update(id, [&](JobInfo& job) {
    job.state = JobState::kSucceeded;
    job.finished = std::chrono::system_clock::now();
    job.progress = 1;
    job.step = "done";
  });
  LOG_INFO << "training job " << id << ": " << name << " saved to " << path.string();
}

}  // namespace anchoring::pipeline
