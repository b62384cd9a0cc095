// GET /api/v1/actions and the 'action' events through the real server, over
// a real SQLite file: a whisk stirs beside a bowl for 3 s and then lies still;
// online recognition pairs them, announces the action and ends it.
#include "anchoring/server/server.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>

#include "anchoring/affordance/knowledge_base.h"
#include "served_engine.h"

namespace anchoring::server {
namespace {

using nlohmann::json;

// 90 frames at 10 Hz (camera frame, y down): a bowl at (0, 0, 1); a whisk
// beside it that circles 5 cm wide from t = 1 s to 4 s; a plate 1 m away.
class StirringDetections final : public sensor::FrameSource {
 public:
  Status Open() override { return OkStatus(); }
  Result<Frame> Next() override {
    if (next_ >= 90) return OutOfRangeError("end");
    Frame f;
    f.sequence = next_;
    const double t = next_ * 0.1;
    f.stamp = TimeFromSeconds(t);
    auto box = [](Eigen::Vector3f c, float half) { return AlignedBox3{c.array() - half, c.array() + half}; };
    const double u = std::clamp(t - 1.0, 0.0, 3.0);
    const Eigen::Vector3f whisk(static_cast<float>(0.12 + 0.05 * std::sin(5 * u)), -0.05f,
                                static_cast<float>(1.0 + 0.05 * std::cos(5 * u)));
    f.detections.push_back({"bowl", 1.0f, box({0, 0, 1}, 0.08f), "bowl_1"});
    f.detections.push_back({"whisk", 0.9f, box(whisk, 0.03f), "whisk_1"});
    f.detections.push_back({"plate", 0.9f, box({1.0f, 0, 1.2f}, 0.1f), "plate_1"});
    ++next_;
    return f;
  }
  std::string description() const override { return "stirring"; }

 private:
  int next_ = 0;
};

class ActionsApiTest : public ::testing::Test {
 protected:
  void SetUp() override { Start(false); }
  // With `conceptnet`, an offline base in which the whisk affords every
  // action (the model here is random) and the bowl none.
  void Start(bool conceptnet) {
    pipeline::EngineOptions options;
    options.playback = {*sensor::Rate::Parse("max"), false};
    options.db_path = served_.db();
    options.action_model = SmallActionModel();
    if (conceptnet) {
      const std::filesystem::path csv = std::filesystem::path(served_.db()).parent_path() / "whisk.csv";
      std::ofstream out(csv);
      out << "subject,subject_id,relation,object,object_id,surface_text,weight\n";
      for (const char* action : {"pour", "put", "stir", "grate", "slice"})
        out << "a whisk,/c/en/whisk,UsedFor," << action << ",/c/en/" << action << ",,1.0\n";
      out.close();
      auto kb = affordance::KnowledgeBase::Open(served_.db());
      ASSERT_TRUE(kb.ok() && (*kb)->Import(csv).ok());
      options.conceptnet_db = served_.db();
    }
    ASSERT_TRUE(served_.Start(std::make_unique<StirringDetections>(), options, clock_).ok());
  }

  json Get(const std::string& target, int want_status = 200) { return served_.Get(target, want_status).json(); }

  FakeClock clock_{TimeFromSeconds(1'800'000'000.0)};
  ServedEngine served_{"api_actions"};
};

TEST_F(ActionsApiTest, TheStirIsRecognisedOnTheWhiskAndTheBowlAndEnds) {
  const json body = Get("/api/v1/actions");
  EXPECT_EQ(body["model"]["state"], "ready");
  EXPECT_EQ(body["model"]["kind"], "lstm");
  EXPECT_EQ(body["model"]["classes"].size(), 5u);
  EXPECT_FALSE(body["table_frame"].get<bool>()) << "detections carry no table: the fallback up axis";
  EXPECT_TRUE(body["live"].empty()) << body.dump();
  ASSERT_EQ(body["finished"].size(), 1u) << body.dump();
  const json& a = body["finished"][0];
  EXPECT_EQ(a["anchors"], json({"whisk-1", "bowl-1"})) << "the plate is 1 m away: no partner";
  const std::vector<std::string> classes = body["model"]["classes"];
  EXPECT_NE(std::find(classes.begin(), classes.end(), a["action"].get<std::string>()), classes.end());
  EXPECT_NEAR(a["mean"][a["action"].get<std::string>()].get<double>(), a["probability"].get<double>(), 1e-3);
  // It started within the second before the motion was noticed (t = 1 s
  // plus the 3 cm threshold), and ended 2 s after the whisk's last 3 cm move
  // within a 1 s window (it stops at 4 s).
  const double start = a["start"].get<double>(), end = a["end"].get<double>();
  EXPECT_GT(end - start, 4.0);
  EXPECT_LT(end - start, 7.0);
  EXPECT_GE(a["samples"].get<int>(), 40);
  double sum = 0;
  for (const auto& [name, p] : a["mean"].items()) sum += p.get<double>();
  EXPECT_NEAR(sum, 1.0, 1e-3);
  EXPECT_EQ(a["affords"], json({{"mover", nullptr}, {"partner", nullptr}})) << "no ConceptNet base in this run";

  // The history has each phase for both anchors.
  const json events = Get("/api/v1/events?kind=action")["events"];
  std::map<std::string, std::set<std::string>> phases;  // anchor -> phases
  for (const json& e : events) {
    EXPECT_EQ(e["kind"], "action");
    EXPECT_EQ(e["details"]["action_id"], std::to_string(a["action_id"].get<int>()));
    phases[e["anchor_id"]].insert(e["details"]["phase"]);
    EXPECT_EQ(e["details"]["with"], e["anchor_id"] == "whisk-1" ? "bowl-1" : "whisk-1");
    EXPECT_EQ(e["details"]["role"], e["anchor_id"] == "whisk-1" ? "mover" : "partner");
  }
  EXPECT_TRUE(phases["whisk-1"].count("start") && phases["whisk-1"].count("end")) << events.dump();
  EXPECT_TRUE(phases["bowl-1"].count("start") && phases["bowl-1"].count("end")) << events.dump();
  EXPECT_FALSE(phases.count("plate-1"));
}

TEST_F(ActionsApiTest, AnAnchorFilterKeepsItsActionsAndBadInputIsA400NamingTheField) {
  EXPECT_EQ(Get("/api/v1/actions?anchor_id=bowl-1")["finished"].size(), 1u);
  EXPECT_EQ(Get("/api/v1/actions?anchor_id=plate-1")["finished"].size(), 0u);
  const json bad = Get("/api/v1/actions?anchor_id=Not%20An%20Id", 400);
  EXPECT_EQ(bad["error"]["details"]["field"], "anchor_id") << bad.dump();
  const json unknown = Get("/api/v1/actions?pair=1", 400);
  EXPECT_EQ(unknown["error"]["details"]["field"], "pair") << unknown.dump();
  const json kind = Get("/api/v1/events?kind=stirring", 400);
  EXPECT_NE(kind["error"]["message"].get<std::string>().find("action"), std::string::npos) << kind.dump();
}

class ActionsWithConceptNetTest : public ActionsApiTest {
 protected:
  void SetUp() override { Start(true); }
};

TEST_F(ActionsWithConceptNetTest, EachPairSaysWhetherItsAnchorsAffordTheAction) {
  const json body = Get("/api/v1/actions");
  ASSERT_EQ(body["finished"].size(), 1u) << body.dump();
  const json& affords = body["finished"][0]["affords"];
  EXPECT_NEAR(affords["mover"].get<double>(), 1 - std::exp(-1.0), 1e-3) << "one UsedFor edge of weight 1: " << affords;
  EXPECT_EQ(affords["partner"].get<double>(), 0.0) << "the bowl has no edge";
}

}  // namespace
}  // namespace anchoring::server
