// Training jobs (issue "The service": POST /api/v1/models/train): one job at a
// time on a worker thread, progress, the saved model, activation, failures.
#include "anchoring/pipeline/training_jobs.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

namespace anchoring::pipeline {
namespace {

namespace fs = std::filesystem;

// Two motions a user might label: "stir" (a circles inside b) and "pour"
// (a rises beside b and comes back), 4 s at 10 Hz, with a little noise.
learning::LabelledTrajectory Motion(int label, int seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.f, 0.002f);
  learning::LabelledTrajectory out;
  out.label = label;
  out.group = "episode-" + std::to_string(seed);
  const Eigen::Vector3f b(0.1f * (seed % 3), 0.05f * (seed % 2), 0.f);
  for (int i = 0; i < 40; ++i) {
    const double t = i / 10.0;
    Eigen::Vector3f a;
    if (label == 0) {
      a = b + Eigen::Vector3f(0.04f * std::cos(3 * t), 0.04f * std::sin(3 * t), 0.05f);
    } else {
      const float lift = static_cast<float>(std::sin(M_PI * t / 4));
      a = b + Eigen::Vector3f(0.12f - 0.06f * lift, 0.f, 0.02f + 0.15f * lift);
    }
    out.trajectory.t.push_back(t);
    out.trajectory.a.push_back(a + Eigen::Vector3f(noise(rng), noise(rng), noise(rng)));
    out.trajectory.b.push_back(b + Eigen::Vector3f(noise(rng), noise(rng), noise(rng)));
  }
  return out;
}

TrainingData TwoActions(int per_class) {
  TrainingData data;
  data.classes = {"stir", "pour"};
  for (int i = 0; i < per_class; ++i) {
    data.episodes.push_back(Motion(0, 2 * i + 1));
    data.episodes.push_back(Motion(1, 2 * i + 2));
  }
  data.labelled = 2 * per_class;
  return data;
}

class TrainingJobsTest : public ::testing::Test {
 protected:
  fs::path dir_ = fs::temp_directory_path() / ("anchord_training_jobs_" + std::to_string(::getpid()));
  void SetUp() override { fs::remove_all(dir_); }
  void TearDown() override { fs::remove_all(dir_); }
};

TEST_F(TrainingJobsTest, FitsSavesAndActivatesAModelThatTellsTheActionsApart) {
  std::shared_ptr<const learning::LoadedModel> activated;
  std::atomic<int> activations = 0;
  TrainingJobs jobs(
      dir_, [](const TrainRequest&, std::stop_token) -> Result<TrainingData> { return TwoActions(3); },
      [&](std::shared_ptr<const learning::LoadedModel> model, const JobInfo& job) {
        EXPECT_EQ(job.model_name, "trained-1");
        activated = std::move(model);
        ++activations;
      });
  TrainRequest request;
  request.kind = "lstm";
  request.max_epochs = 30;
  Result<JobInfo> started = jobs.Start(request);
  ASSERT_TRUE(started.ok()) << started.status();
  EXPECT_EQ(started->id, 1u);
  Result<JobInfo> done = jobs.Wait(started->id, std::chrono::seconds(120));
  ASSERT_TRUE(done.ok());
  ASSERT_EQ(done->state, JobState::kSucceeded) << done->error;
  EXPECT_EQ(done->progress, 1.0);
  EXPECT_EQ(done->labelled_episodes, 6);
  EXPECT_EQ(done->builtin_episodes, 0);
  EXPECT_TRUE(done->activated);
  EXPECT_EQ(activations.load(), 1);
  ASSERT_TRUE(done->test_accuracy.has_value());
  EXPECT_GT(*done->test_accuracy, 0.9);
  ASSERT_TRUE(fs::exists(dir_ / "trained-1.json"));
  EXPECT_EQ(done->model_path, (dir_ / "trained-1.json").string());

  // The saved model is the activated one, and it tells unseen motions apart.
  Result<learning::LoadedModel> loaded = learning::LoadModel(dir_ / "trained-1.json");
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->classes, (std::vector<std::string>{"stir", "pour"}));
  ASSERT_NE(activated, nullptr);
  for (int label : {0, 1}) {
    Result<Eigen::MatrixXf> x = learning::Features(Motion(label, 101 + label).trajectory, loaded->preprocessing);
    ASSERT_TRUE(x.ok()) << x.status();
    const Eigen::MatrixXf p = loaded->model->Predict(learning::Normalise(*x, loaded->preprocessing));
    Eigen::Index best;
    p.colwise().mean().maxCoeff(&best);
    EXPECT_EQ(best, label) << "class " << label << " read as " << best;
  }
}

TEST_F(TrainingJobsTest, RefusesASecondJobWhileOneRuns) {
  std::atomic<bool> release = false, entered = false;
  TrainingJobs jobs(
      dir_,
      [&](const TrainRequest&, std::stop_token stop) -> Result<TrainingData> {
        entered = true;
        while (!release && !stop.stop_requested()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
        return TwoActions(2);
      },
      nullptr);
  TrainRequest request;
  request.kind = "hmm";
  ASSERT_TRUE(jobs.Start(request).ok());
  while (!entered) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_EQ(jobs.Find(1)->state, JobState::kRunning);
  Result<JobInfo> second = jobs.Start(request);
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), StatusCode::kAborted);
  EXPECT_EQ(second.status().message(), "training job 1 is running; one job runs at a time");
  release = true;
  Result<JobInfo> done = jobs.Wait(1, std::chrono::seconds(120));
  ASSERT_TRUE(done.ok());
  EXPECT_EQ(done->state, JobState::kSucceeded) << done->error;
  EXPECT_FALSE(done->activated);  // no OnModel given
  ASSERT_EQ(jobs.List().size(), 1u);
  EXPECT_TRUE(jobs.Start(request).ok()) << "a new job once the first ended";
}

TEST_F(TrainingJobsTest, BadRequestsAndFailedDataAreReported) {
  TrainingJobs jobs(
      dir_, [](const TrainRequest&, std::stop_token) -> Result<TrainingData> { return TrainingData{}; }, nullptr);
  TrainRequest bad;
  bad.kind = "svm";
  Result<JobInfo> r = jobs.Start(bad);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(r.status().message(), "unknown model kind 'svm'; use lstm, hmm or crbm");
  EXPECT_TRUE(jobs.List().empty());

  Result<JobInfo> empty = jobs.Start(TrainRequest{});
  ASSERT_TRUE(empty.ok());
  Result<JobInfo> done = jobs.Wait(empty->id, std::chrono::seconds(10));
  ASSERT_TRUE(done.ok());
  EXPECT_EQ(done->state, JobState::kFailed);
  EXPECT_EQ(done->error, "there is nothing to train on: no labelled episode and no built-in data set");
  EXPECT_FALSE(fs::exists(dir_ / "trained-1.json"));
  EXPECT_EQ(jobs.Find(7).status().code(), StatusCode::kNotFound);
}

TEST_F(TrainingJobsTest, JobsNumberAfterTheModelsAlreadySaved) {
  fs::create_directories(dir_);
  std::ofstream(dir_ / "trained-4.json") << "{}";
  std::ofstream(dir_ / "trained-x.json") << "{}";
  TrainingJobs jobs(
      dir_, [](const TrainRequest&, std::stop_token) -> Result<TrainingData> { return TrainingData{}; }, nullptr);
  Result<JobInfo> job = jobs.Start(TrainRequest{});
  ASSERT_TRUE(job.ok()) << job.status();
  EXPECT_EQ(job->id, 5u) << "a restarted daemon must not write over trained-4.json";
}

TEST_F(TrainingJobsTest, StoppingTheDaemonCancelsTheRunningJob) {
  std::atomic<bool> entered = false, saw_stop = false;
  auto jobs = std::make_unique<TrainingJobs>(
      dir_,
      [&](const TrainRequest&, std::stop_token stop) -> Result<TrainingData> {
        entered = true;
        while (!stop.stop_requested()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
        saw_stop = true;
        return CancelledError("stopped while gathering");
      },
      nullptr);
  ASSERT_TRUE(jobs->Start(TrainRequest{}).ok());
  while (!entered) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  jobs.reset();  // requests the stop and joins (a job that ignored it would hang here)
  EXPECT_TRUE(saw_stop);
}

}  // namespace
}  // namespace anchoring::pipeline
