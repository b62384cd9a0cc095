// Model files (learning/model.h): every kind survives a save and load with
// identical predictions; malformed files are refused with a reason.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "anchoring/learning/crbm.h"
#include "anchoring/learning/experiment.h"
#include "anchoring/learning/hmm.h"
#include "anchoring/learning/lstm.h"
#include "anchoring/learning/model.h"

namespace anchoring::learning {
namespace {

// A fresh directory under the system's temporary one, removed afterwards.
class TempDir {
 public:
  TempDir() {
    path_ = std::filesystem::temp_directory_path() /
            ("anchord-model-test-" + std::to_string(std::random_device{}()) + "-" +
             std::to_string(reinterpret_cast<std::uintptr_t>(this)));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// Two classes: a slow and a fast sine in 2 dimensions.
std::vector<Sequence> Toy(int n, std::uint64_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.1f);
  std::vector<Sequence> out;
  for (int i = 0; i < n; ++i) {
    Sequence s;
    s.label = i % 2;
    s.x.resize(30, 2);
    for (int t = 0; t < 30; ++t) {
      const float w = s.label ? 1.2f : 0.3f;
      s.x(t, 0) = std::sin(w * t) + noise(rng);
      s.x(t, 1) = std::cos(w * t) + noise(rng);
    }
    out.push_back(std::move(s));
  }
  return out;
}

class ModelFileTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ModelFileTest, SavedAndLoadedModelPredictsIdentically) {
  Result<std::unique_ptr<ActionModel>> model = MakeModel(GetParam());
  ASSERT_TRUE(model.ok()) << model.status();
  FitOptions fit;
  fit.max_epochs = 3;
  ASSERT_TRUE((*model)->Fit(Toy(8, 1), Toy(4, 2), 2, fit).ok());
  Preprocessing p;
  p.signals = Signals::kPos;
  p.mean = Eigen::VectorXf::Constant(2, 0.5f);
  p.stddev = Eigen::VectorXf::Constant(2, 2.0f);
  TempDir dir;
  const std::filesystem::path path = dir.path() / "model.json";
  ASSERT_TRUE(SaveModel(**model, {"slow", "fast"}, p, path).ok());
  Result<LoadedModel> loaded = LoadModel(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->model->kind(), GetParam());
  EXPECT_EQ(loaded->classes, (std::vector<std::string>{"slow", "fast"}));
  EXPECT_EQ(loaded->preprocessing.signals, Signals::kPos);
  EXPECT_EQ(loaded->preprocessing.stddev, p.stddev);
  const Eigen::MatrixXf x = Toy(1, 9)[0].x;
  const Eigen::MatrixXf a = (*model)->Predict(x), b = loaded->model->Predict(x);
  ASSERT_EQ(a.rows(), 30);
  EXPECT_EQ(a, b);
}

INSTANTIATE_TEST_SUITE_P(Kinds, ModelFileTest, ::testing::Values("hmm", "crbm", "lstm"));

// What took part in each action comes from the training episodes, travels in
// the model file, and a file without it still loads (with none).
TEST(ModelFileTest, ParticipantsAreCountedSavedAndLoaded) {
  std::vector<LabelledTrajectory> episodes(5);
  episodes[0] = {{}, 0, "stir-1", {"wooden_spoon", "soup_bowl"}};
  episodes[1] = {{}, 0, "stir-2", {"soup_bowl", "wooden_spoon"}};  // either order: one pair
  episodes[2] = {{}, 0, "stir-3", {"cup", "soup_bowl"}};
  episodes[3] = {{}, 1, "put-1", {"cup", "plate"}};
  episodes[4] = {{}, 1, "put-2", {"cup", ""}};  // does not name both: not counted
  const Participants participants = CountParticipants(episodes, {"stir", "put"});
  EXPECT_EQ(participants, (Participants{{"stir", {{{"soup_bowl", "wooden_spoon"}, 2.0 / 3}, {{"cup", "soup_bowl"}, 1.0 / 3}}},
                                        {"put", {{{"cup", "plate"}, 1.0}}}}));
  EXPECT_DOUBLE_EQ(TookPartWith(participants, "stir", "wooden_spoon", "soup_bowl"), 2.0 / 3);
  EXPECT_DOUBLE_EQ(TookPartWith(participants, "stir", "soup_bowl", "wooden_spoon"), 2.0 / 3);
  EXPECT_DOUBLE_EQ(TookPartWith(participants, "stir", "cup", "wooden_spoon"), 0.0);
  // Bayes with the categories as evidence: cup and plate only ever put, so a
  // reading of 0.3 put against 0.7 stir turns to put (0.3 x 1.1 against 0.7 x
  // 0.1); a pair never seen acting leaves the reading as it is.
  const Eigen::VectorXf reading = Eigen::Vector2f(0.7f, 0.3f);
  const Eigen::VectorXf weighed = WithExperience(participants, {"stir", "put"}, "plate", "cup", reading);
  EXPECT_NEAR(weighed[1], 0.33 / (0.33 + 0.07), 1e-5);
  EXPECT_NEAR(weighed.sum(), 1.0, 1e-5);
  EXPECT_TRUE(WithExperience(participants, {"stir", "put"}, "knife", "lemon", reading).isApprox(reading));
  EXPECT_TRUE(WithExperience({}, {"stir", "put"}, "plate", "cup", reading).isApprox(reading));

  Result<std::unique_ptr<ActionModel>> model = MakeModel("hmm");
  ASSERT_TRUE(model.ok());
  FitOptions fit;
  fit.max_epochs = 2;
  ASSERT_TRUE((*model)->Fit(Toy(8, 1), Toy(4, 2), 2, fit).ok());
  Preprocessing p;
  p.signals = Signals::kPos;
  p.mean = Eigen::VectorXf::Zero(2);
  p.stddev = Eigen::VectorXf::Ones(2);
  TempDir dir;
  const std::filesystem::path with = dir.path() / "with.json", without = dir.path() / "without.json";
  ASSERT_TRUE(SaveModel(**model, {"stir", "put"}, p, with, participants).ok());
  ASSERT_TRUE(SaveModel(**model, {"stir", "put"}, p, without).ok());
  Result<LoadedModel> loaded = LoadModel(with);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->participants, participants);
  loaded = LoadModel(without);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_TRUE(loaded->participants.empty());

  // A share outside [0, 1] is a damaged file, and the message says where.
  std::ifstream in(with);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string key = "[\"cup\",\"plate\",";
  const std::size_t at = text.find(key);
  ASSERT_NE(at, std::string::npos) << text.substr(0, 200);
  text.replace(at + key.size(), text.find(']', at) - at - key.size(), "1.5");
  std::ofstream(with, std::ios::trunc) << text;
  const Result<LoadedModel> damaged = LoadModel(with);
  EXPECT_EQ(damaged.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(damaged.status().message().find("participants.put.cup+plate"), std::string::npos)
      << damaged.status().message();
}

TEST(ModelSizeTest, ASizeReachesTheModelAndAForeignOneIsRefused) {
  auto lstm = MakeModel("lstm", {.hidden = 7});
  ASSERT_TRUE(lstm.ok()) << lstm.status();
  EXPECT_EQ(dynamic_cast<const LstmModel&>(**lstm).options().hidden, 7);
  auto crbm = MakeModel("crbm", {.hidden = 40, .order = 5});
  ASSERT_TRUE(crbm.ok()) << crbm.status();
  EXPECT_EQ(dynamic_cast<const CrbmModel&>(**crbm).options().hidden_units, 40);
  EXPECT_EQ(dynamic_cast<const CrbmModel&>(**crbm).options().order, 5);
  auto hmm = MakeModel("hmm", {.components = 3});
  ASSERT_TRUE(hmm.ok()) << hmm.status();
  FitOptions fit;
  fit.max_epochs = 3;
  ASSERT_TRUE((*hmm)->Fit(Toy(8, 1), Toy(4, 2), 2, fit).ok());
  ASSERT_EQ(dynamic_cast<const HmmModel&>(**hmm).candidates().size(), 1u) << "only the size asked is tried";
  EXPECT_EQ(dynamic_cast<const HmmModel&>(**hmm).gmm().components(), 3);
  EXPECT_EQ(MakeModel("lstm", {.order = 5}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(MakeModel("hmm", {.hidden = 5}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(MakeModel("crbm", {.hidden = -1}).status().code(), StatusCode::kInvalidArgument);
}

TEST(ModelFileTest, RefusesMissingMalformedAndForeignFiles) {
  TempDir dir;
  EXPECT_EQ(LoadModel(dir.path() / "none.json").status().code(), StatusCode::kNotFound);
  const std::filesystem::path path = dir.path() / "m.json";
  auto write = [&](const std::string& text) { std::ofstream(path) << text; };
  write("{not json");
  EXPECT_EQ(LoadModel(path).status().code(), StatusCode::kDataLoss);
  write(R"({"format": "something-else", "version": 1})");
  EXPECT_EQ(LoadModel(path).status().message(),
            "model: " + path.string() + ": not an anchord action model (format)");
  write(R"({"format": "anchord-action-model", "version": 2})");
  EXPECT_EQ(LoadModel(path).status().message(), "model: " + path.string() + ": unsupported version (expected 1)");
  EXPECT_EQ(MakeModel("svm").status().message(), "model: unknown kind 'svm' (expected hmm, crbm or lstm)");
}

}  // namespace
}  // namespace anchoring::learning
