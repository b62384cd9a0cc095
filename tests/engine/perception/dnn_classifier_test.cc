// The OpenCV DNN backend on a real ONNX file that the test writes itself (a
// 1000-class mean-colour network of 16 KB), with the real ILSVRC-2012 labels
// from ../shared/data/imagenet. It proves loading, each pre-processing step
// (resize, mean, BGR/RGB, centre crop) and top-k decoding; no model is downloaded.
#include "anchoring/perception/dnn_classifier.h"

#include <gtest/gtest.h>

#include <numeric>

#include "anchoring/testing/data.h"
#include "anchoring/testing/onnx_writer.h"

namespace anchoring::perception {
namespace {

constexpr int kLemon = 951;   // ILSVRC-2012 index, imagenet/SOURCES.md
constexpr int kOrange = 950;
constexpr int kClasses = 1000;

// Logits: lemon = 10 g - 10 b, orange = 10 r - 6 g, every other class 0, on
// channel means scaled to [0, 1] in the network's RGB order.
std::vector<float> Weights() {
  std::vector<float> w(kClasses * 3, 0.0f);
  w[kLemon * 3 + 1] = 10;
  w[kLemon * 3 + 2] = -10;
  w[kOrange * 3 + 0] = 10;
  w[kOrange * 3 + 1] = -6;
  return w;
}

struct Image {
  int width, height;
  std::vector<Rgb8> pixels;
  CropView view() const { return {width, height, pixels.data()}; }
};

Image Uniform(int w, int h, Rgb8 c) { return {w, h, std::vector<Rgb8>(w * h, c)}; }

const Rgb8 kYellow{255, 220, 0};
const Rgb8 kOrangeColour{255, 140, 0};
const Rgb8 kBlue{0, 0, 255};

class DnnClassifierTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto root = testing::SharedDataDir();
    if (!root || !std::filesystem::exists(*root / "imagenet/synset_words.txt"))
      GTEST_SKIP() << "shared data 'imagenet' is absent (../shared/data); skipping";
    labels_ = *root / "imagenet/synset_words.txt";
    dir_ = std::filesystem::temp_directory_path() / ("anchord_dnn_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    testing::WriteFile(dir_ / "colour.onnx",
                       testing::MeanColourClassifierOnnx(8, Weights(), std::vector<float>(kClasses, 0.0f)));
    testing::WriteFile(dir_ / "logits.onnx",
                       testing::MeanColourClassifierOnnx(8, Weights(), std::vector<float>(kClasses, 0.0f), false));
  }
  void TearDown() override {
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }

  DnnClassifierOptions Options(const char* model = "colour.onnx") const {
    DnnClassifierOptions o;
    o.model = dir_ / model;
    o.labels = labels_;
    o.input_width = o.input_height = 8;
    o.mean = {0, 0, 0};
    o.scale = 1.0 / 255;
    o.swap_rb = true;  // the network was "trained" on RGB
    o.top_k = 3;
    return o;
  }

  std::string Top(const Classifier& c, const Image& image) const {
    Result<std::vector<CategoryScore>> r = c.Classify({image.view()});
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() && !r->empty() ? r->front().category : "";
  }

  std::filesystem::path labels_, dir_;
};

TEST(LoadLabelsTest, ReadsBothImageNetListsAlike) {
  ANCHORING_SHARED_DATA_OR_SKIP(dir, "imagenet");
  Result<std::vector<std::string>> synsets = LoadLabels(dir / "synset_words.txt");
  Result<std::vector<std::string>> plain = LoadLabels(dir / "imagenet_classes.txt");
  ASSERT_TRUE(synsets.ok() && plain.ok());
  ASSERT_EQ(synsets->size(), 1000u);
  EXPECT_EQ(*synsets, *plain);
  EXPECT_EQ((*synsets)[504], "coffee_mug");
  EXPECT_EQ((*synsets)[kLemon], "lemon");
  EXPECT_EQ((*synsets)[910], "wooden_spoon");
}

TEST(LoadLabelsTest, MissingFileIsNotFound) {
  EXPECT_EQ(LoadLabels("/nonexistent/labels.txt").status().code(), StatusCode::kNotFound);
}

// Top-k: k scores, most probable first, probabilities summing to at most 1.
TEST_F(DnnClassifierTest, DecodesTopKWithTheLabels) {
  Result<std::unique_ptr<Classifier>> c = LoadDnnClassifier(Options());
  ASSERT_TRUE(c.ok()) << c.status();
  Result<std::vector<CategoryScore>> r = (*c)->Classify({Uniform(40, 30, kYellow).view()});  // resized to 8x8
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->size(), 3u);
  EXPECT_EQ((*r)[0].category, "lemon");
  EXPECT_GT((*r)[0].probability, 0.5f);
  EXPECT_GE((*r)[0].probability, (*r)[1].probability);
  EXPECT_GE((*r)[1].probability, (*r)[2].probability);
  EXPECT_LE((*r)[0].probability + (*r)[1].probability + (*r)[2].probability, 1.0f + 1e-5f);
  EXPECT_EQ(Top(**c, Uniform(17, 23, kOrangeColour)), "orange");
  EXPECT_EQ((*c)->name(), "dnn:colour.onnx");
}

// swap_rb decides what the network sees: without it a yellow crop reaches the
// network as cyan-blue and is no lemon.
TEST_F(DnnClassifierTest, SwapsRedAndBlueOnlyWhenAsked) {
  DnnClassifierOptions o = Options();
  o.swap_rb = false;
  auto c = LoadDnnClassifier(o);
  ASSERT_TRUE(c.ok());
  EXPECT_NE(Top(**c, Uniform(8, 8, kYellow)), "lemon");
}

// The mean is subtracted per channel: grey minus a blue mean reads as yellowish.
TEST_F(DnnClassifierTest, SubtractsTheMean) {
  const Image grey = Uniform(8, 8, Rgb8{128, 128, 128});
  auto plain = LoadDnnClassifier(Options());
  DnnClassifierOptions o = Options();
  o.mean = {0, 0, 128};  // in the blob's (RGB) order
  auto shifted = LoadDnnClassifier(o);
  ASSERT_TRUE(plain.ok() && shifted.ok());
  EXPECT_NE(Top(**plain, grey), "lemon");
  EXPECT_EQ(Top(**shifted, grey), "lemon");
}

// centre_crop keeps the middle square of a wide crop: a yellow object between
// blue borders is a lemon only when cropped.
TEST_F(DnnClassifierTest, CentreCropKeepsTheMiddle) {
  Image wide = Uniform(60, 20, kBlue);
  for (int v = 0; v < 20; ++v)
    for (int u = 20; u < 40; ++u) wide.pixels[v * 60 + u] = kYellow;
  auto stretched = LoadDnnClassifier(Options());
  DnnClassifierOptions o = Options();
  o.center_crop = true;
  auto cropped = LoadDnnClassifier(o);
  ASSERT_TRUE(stretched.ok() && cropped.ok());
  EXPECT_NE(Top(**stretched, wide), "lemon");
  EXPECT_EQ(Top(**cropped, wide), "lemon");
}

// A network that outputs logits gets a softmax, so scores are probabilities.
TEST_F(DnnClassifierTest, SoftmaxesLogits) {
  auto c = LoadDnnClassifier(Options("logits.onnx"));
  ASSERT_TRUE(c.ok()) << c.status();
  auto r = (*c)->Classify({Uniform(8, 8, kYellow).view()});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->front().category, "lemon");
  EXPECT_GT(r->front().probability, 0.5f);
  EXPECT_LE(r->front().probability, 1.0f);
}

TEST_F(DnnClassifierTest, BadFilesAreClearErrors) {
  DnnClassifierOptions missing = Options("nope.onnx");
  EXPECT_EQ(LoadDnnClassifier(missing).status().code(), StatusCode::kNotFound);

  testing::WriteFile(dir_ / "garbage.onnx", "this is not a protobuf");
  EXPECT_EQ(LoadDnnClassifier(Options("garbage.onnx")).status().code(), StatusCode::kInvalidArgument);

  testing::WriteFile(dir_ / "ten.onnx", testing::MeanColourClassifierOnnx(8, std::vector<float>(30, 0.0f),
                                                                         std::vector<float>(10, 0.0f)));
  const Status mismatch = LoadDnnClassifier(Options("ten.onnx")).status();
  EXPECT_EQ(mismatch.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(mismatch.message().find("10 outputs"), std::string::npos) << mismatch;

  auto c = LoadDnnClassifier(Options());
  ASSERT_TRUE(c.ok());
  EXPECT_EQ((*c)->Classify({}).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace anchoring::perception
