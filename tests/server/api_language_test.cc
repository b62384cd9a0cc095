// Issue 8, planner queries and sentence labelling through the real server
// over a real SQLite file: GET /api/v1/query, POST /api/v1/ask, POST
// /api/v1/sentences and GET /api/v1/episodes[/{id}]. A whisk stirs beside a
// bowl from t = 1 s until the source ends at 6 s (so the action is still
// live), a coffee mug and a plate stand apart. The action model is random
// (the plumbing is under test, not the model), so the tests read which
// class it recognised and ask about that one.
#include "anchoring/server/server.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "anchoring/affordance/knowledge_base.h"
#include "served_engine.h"

namespace anchoring::server {
namespace {

using nlohmann::json;

constexpr double kStart = 1'800'000'000.0;  // the FakeClock's start: frame 0's stamp after rebasing

class StirringUntilTheEnd final : public sensor::FrameSource {
 public:
  Status Open() override { return OkStatus(); }
  Result<Frame> Next() override {
    if (next_ >= 60) return OutOfRangeError("end");
    Frame f;
    f.sequence = next_;
    const double t = next_ * 0.1;
    f.stamp = TimeFromSeconds(t);
    auto box = [](Eigen::Vector3f c, float half) { return AlignedBox3{c.array() - half, c.array() + half}; };
    const double u = std::max(t - 1.0, 0.0);
    const Eigen::Vector3f whisk(static_cast<float>(0.12 + 0.05 * std::sin(5 * u)), -0.05f,
                                static_cast<float>(1.0 + 0.05 * std::cos(5 * u)));
    f.detections.push_back({"bowl", 1.0f, box({0, 0, 1}, 0.08f), "bowl_1"});
    f.detections.push_back({"whisk", 0.9f, box(whisk, 0.03f), "whisk_1"});
    f.detections.push_back({"coffee_mug", 0.9f, box({-0.6f, 0, 1.1f}, 0.05f), "mug_1"});
    f.detections.push_back({"plate", 0.9f, box({1.0f, 0, 1.2f}, 0.1f), "plate_1"});
    ++next_;
    return f;
  }
  std::string description() const override { return "stirring until the end"; }

 private:
  int next_ = 0;
};

// The participle of each class, for "which anchor is being ...?".
std::string Participle(const std::string& action) {
  if (action == "put") return "put";
  if (action == "pour") return "poured";
  if (action == "stir") return "stirred";
  if (action == "grate") return "grated";
  return "sliced";
}

class LanguageApiTest : public ::testing::Test {
 protected:
  void SetUp() override { Start(true); }
  // With `history`, a database and the ConceptNet base below; else neither.
  void Start(bool history) {
    pipeline::EngineOptions options;
    options.playback = {*sensor::Rate::Parse("max"), false};
    options.action_model = SmallActionModel();
    if (history) {
      StartWithHistory(options);
    } else {
      ASSERT_TRUE(served_.Start(std::make_unique<StirringUntilTheEnd>(), options, clock_).ok());
    }
    const json actions = Get("/api/v1/actions");
    ASSERT_EQ(actions["live"].size(), 1u) << actions.dump();
    live_ = actions["live"][0];
    action_ = live_["action"].get<std::string>();
  }
  void StartWithHistory(pipeline::EngineOptions& options) {
    options.db_path = served_.db();
    options.models_dir = (std::filesystem::path(served_.db()).parent_path() / "models").string();
    std::filesystem::create_directories(options.models_dir);
    // An offline ConceptNet base in which the whisk affords every action and the bowl none.
    const std::filesystem::path csv = std::filesystem::path(served_.db()).parent_path() / "whisk.csv";
    std::ofstream out(csv);
    out << "subject,subject_id,relation,object,object_id,surface_text,weight\n";
    for (const char* action : {"pour", "put", "stir", "grate", "slice"})
      out << "a whisk,/c/en/whisk,UsedFor," << action << ",/c/en/" << action << ",,1.0\n";
    out.close();
    auto kb = affordance::KnowledgeBase::Open(served_.db());
    ASSERT_TRUE(kb.ok() && (*kb)->Import(csv).ok());
    options.conceptnet_db = served_.db();
    ASSERT_TRUE(served_.Start(std::make_unique<StirringUntilTheEnd>(), options, clock_).ok());
  }

  static json Strip(json body) {
    if (body.contains("error")) body["error"].erase("request_id");
    return body;
  }
  json Get(const std::string& target, int want_status = 200) { return Strip(served_.Get(target, want_status).json()); }
  json Post(const std::string& target, const std::string& body, int want_status) {
    return Strip(served_.Send("POST", target, body, want_status).json());
  }
  static json Error(int code, const char* status, const std::string& message, json details) {
    return {{"error", {{"code", code}, {"status", status}, {"message", message}, {"details", details}}}};
  }

  FakeClock clock_{TimeFromSeconds(kStart)};
  ServedEngine served_{"api_language"};
  json live_;
  std::string action_;
};

TEST_F(LanguageApiTest, TheQueryAnswersTheLivePairWithRolesAndEvidence) {
  const json body = Get("/api/v1/query?action=" + action_);
  EXPECT_EQ(body["action"], action_);
  EXPECT_EQ(body["role"], nullptr);
  EXPECT_EQ(body["at"], nullptr);
  EXPECT_EQ(body["reason"], nullptr);
  ASSERT_EQ(body["anchors"].size(), 2u) << body.dump();
  // Equal scores: ordered by anchor id.
  const json& bowl = body["anchors"][0];
  const json& whisk = body["anchors"][1];
  EXPECT_EQ(bowl["anchor_id"], "bowl-1");
  EXPECT_EQ(whisk["anchor_id"], "whisk-1");
  EXPECT_EQ(whisk["role"], "tool") << "the whisk affords the action";
  EXPECT_EQ(bowl["role"], "patient");
  EXPECT_EQ(whisk["evidence"]["recognition_role"], "mover");
  EXPECT_EQ(bowl["evidence"]["recognition_role"], "partner");
  EXPECT_EQ(whisk["with"], "bowl-1");
  EXPECT_EQ(whisk["phase"], "live");
  EXPECT_EQ(whisk["action_id"], live_["action_id"]);
  EXPECT_EQ(whisk["evidence"]["probability"], live_["probability"]);
  const json& affordance = whisk["evidence"]["affordance"];
  EXPECT_EQ(affordance["concept"], "/c/en/whisk");
  EXPECT_EQ(affordance["affords"], true);
  EXPECT_EQ(affordance["score"], std::round((1 - std::exp(-1.0)) * 1e4) / 1e4) << "one UsedFor edge of weight 1";
  EXPECT_EQ(affordance["source"], "offline");
  ASSERT_EQ(affordance["edges"].size(), 1u);
  EXPECT_EQ(affordance["edges"][0]["rel"]["label"], "UsedFor");
  EXPECT_EQ(affordance["edges"][0]["end"]["term"], "/c/en/" + action_);
  EXPECT_EQ(bowl["evidence"]["affordance"]["score"], 0.0);
  EXPECT_EQ(bowl["evidence"]["affordance"]["edges"], json::array());
  // The graph relatedness of whisk and bowl (no shared neighbour here) is 0:
  // the score is half the probability.
  const json& relatedness = whisk["evidence"]["relatedness"];
  EXPECT_EQ(relatedness["measure"], "graph");
  EXPECT_EQ(relatedness["source"], "offline");
  EXPECT_NEAR(whisk["score"].get<double>(),
              live_["probability"].get<double>() * (0.5 + 0.5 * std::max(0.0, relatedness["value"].get<double>())),
              1e-4);
  EXPECT_EQ(bowl["score"], whisk["score"]);

  // One role, by what it does or by recognition.
  const json patient = Get("/api/v1/query?action=" + action_ + "&role=patient");
  ASSERT_EQ(patient["anchors"].size(), 1u);
  EXPECT_EQ(patient["anchors"][0]["anchor_id"], "bowl-1");
  const json mover = Get("/api/v1/query?action=" + action_ + "&role=mover");
  ASSERT_EQ(mover["anchors"].size(), 1u);
  EXPECT_EQ(mover["anchors"][0]["anchor_id"], "whisk-1");
}

TEST_F(LanguageApiTest, APastTimeAnswersFromTheHistoryAndAnotherActionIsEmptyWithAReason) {
  // At the pair's last action event it was recognised as the live action
  // (the history's action events); before the whisk moved, nothing was.
  const json events = Get("/api/v1/events?kind=action&anchor_id=whisk-1")["events"];
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back()["details"]["action"], action_);
  char at[32];
  std::snprintf(at, sizeof at, "%.6f", events.back()["t"].get<double>());
  const json past = Get("/api/v1/query?action=" + action_ + "&at=" + at);
  ASSERT_EQ(past["anchors"].size(), 2u) << past.dump();
  EXPECT_EQ(past["anchors"][1]["anchor_id"], "whisk-1");
  EXPECT_EQ(past["anchors"][1]["phase"], "history");
  EXPECT_EQ(past["anchors"][1]["role"], "tool");
  const json before = Get("/api/v1/query?action=" + action_ + "&at=" + std::to_string(kStart + 0.2));
  EXPECT_EQ(before["anchors"], json::array());
  EXPECT_EQ(before["reason"], "no pair of anchors was recognised as '" + action_ + "' at " +
                                  FormatTime(TimeFromSeconds(kStart + 0.2)));
  const std::string other = action_ == "grate" ? "pour" : "grate";
  const json none = Get("/api/v1/query?action=" + other);
  EXPECT_EQ(none, json({{"action", other}, {"role", nullptr}, {"at", nullptr}, {"anchors", json::array()},
                        {"reason", "no pair of anchors is recognised as '" + other + "' now"}}));
  // A synonym names its class.
  EXPECT_EQ(Get("/api/v1/query?action=mixing")["action"], "stir");
}

TEST_F(LanguageApiTest, BadQueriesNameTheField) {
  EXPECT_EQ(Get("/api/v1/query?action=frobnicate", 422),
            Error(422, "INVALID_ARGUMENT",
                  "unknown action 'frobnicate' (one of pour, put, stir, grate, slice, or a synonym)",
                  {{"field", "action"}, {"words", "frobnicate"}}));
  EXPECT_EQ(Get("/api/v1/query", 400),
            Error(400, "INVALID_ARGUMENT", "query parameter 'action' is required (pour, put, stir, grate or slice)",
                  {{"field", "action"}}));
  EXPECT_EQ(Get("/api/v1/query?action=stir&role=spectator", 400)["error"]["details"], json({{"field", "role"}}));
  EXPECT_EQ(Get("/api/v1/query?action=stir&at=yesterday", 400)["error"]["details"], json({{"field", "at"}}));
  EXPECT_EQ(Get("/api/v1/query?action=stir&who=me", 400)["error"]["details"], json({{"field", "who"}}));
}

TEST_F(LanguageApiTest, AskAnswersTheFourKindsOfQuestion) {
  const json acted_on = Post("/api/v1/ask", json{{"question", "Which anchor is being " + Participle(action_) + "?"}}.dump(), 200);
  EXPECT_EQ(acted_on["kind"], "acted_on");
  EXPECT_EQ(acted_on["action"], action_);
  const bool moves = action_ == "pour" || action_ == "put";
  EXPECT_EQ(acted_on["role"], moves ? "mover" : "patient");
  ASSERT_EQ(acted_on["anchors"].size(), 1u) << acted_on.dump();
  EXPECT_EQ(acted_on["anchors"][0]["anchor_id"], moves ? "whisk-1" : "bowl-1");
  EXPECT_EQ(acted_on["reason"], nullptr);

  const json where = Post("/api/v1/ask", R"({"question": "where is the mug?"})", 200);
  EXPECT_EQ(where["kind"], "where");
  EXPECT_EQ(where["object"], "mug");
  EXPECT_EQ(where["categories"], json({"coffee_mug", "mug"}));
  ASSERT_EQ(where["anchors"].size(), 1u);
  EXPECT_EQ(where["anchors"][0]["anchor_id"], "coffee-mug-1");
  EXPECT_NEAR(where["anchors"][0]["position"]["x"].get<double>(), -0.6, 1e-3);
  EXPECT_NEAR(where["anchors"][0]["position"]["z"].get<double>(), 1.1, 1e-3);

  const json nowhere = Post("/api/v1/ask", R"({"question": "where are the knives"})", 200);
  EXPECT_EQ(nowhere["anchors"], json::array());
  EXPECT_EQ(nowhere["reason"], "no anchor is a knife or cleaver now");

  for (const char* agent : {"person", "robot"}) {
    const json doing = Post("/api/v1/ask", json{{"question", std::string("What is the ") + agent + " doing?"}}.dump(), 200);
    EXPECT_EQ(doing["kind"], "doing");
    EXPECT_EQ(doing["agent"], agent);
    ASSERT_EQ(doing["actions"].size(), 1u);
    EXPECT_EQ(doing["actions"][0]["action_id"], live_["action_id"]);
    EXPECT_EQ(doing["actions"][0]["anchors"], json({"whisk-1", "bowl-1"}));
  }
}

TEST_F(LanguageApiTest, AskRejectsWhatItCannotReadAndBadBodies) {
  EXPECT_EQ(Post("/api/v1/ask", R"({"question": "which anchor is being frobnicated?"})", 422),
            Error(422, "INVALID_ARGUMENT", "cannot understand the words 'frobnicated'",
                  {{"field", "question"}, {"words", "frobnicated"}}));
  EXPECT_EQ(Post("/api/v1/ask", R"({"question": "how are you"})", 422)["error"]["message"],
            "cannot understand the question 'how are you'");
  EXPECT_EQ(Post("/api/v1/ask", R"({"question": 42})", 400),
            Error(400, "INVALID_ARGUMENT", "member 'question' must be a string, not number", {{"field", "question"}}));
  EXPECT_EQ(Post("/api/v1/ask", R"({"question": "where is the mug", "tone": "polite"})", 400),
            Error(400, "INVALID_ARGUMENT", "unknown member 'tone' (known: question)", {{"field", "tone"}}));
  // A repeated member: the router's strict-JSON check answers before the handler's.
  EXPECT_EQ(Post("/api/v1/ask", R"({"question": "where is the mug", "question": "x"})", 400)["error"]["details"],
            json({{"field", "body"}}));
  EXPECT_EQ(Post("/api/v1/ask", R"({"question": "where is)", 400)["error"]["details"]["field"], "body");
  EXPECT_EQ(Post("/api/v1/ask", R"(["where is the mug"])", 400),
            Error(400, "INVALID_ARGUMENT", "the body must be a JSON object, not array", {{"field", "body"}}));
  EXPECT_EQ(Post("/api/v1/ask", "{\"question\": \"where is the \xff\"}", 400)["error"]["details"]["field"], "body")
      << "invalid UTF-8";
  EXPECT_EQ(Post("/api/v1/ask", "{}", 400)["error"]["details"], json({{"field", "question"}}));
  // And the daemon still serves.
  EXPECT_EQ(Get("/api/v1/health")["status"], "ok");
}

TEST_F(LanguageApiTest, ASentenceLabelsTheWindowAsAnEpisodeForTraining) {
  const std::string body = json{{"text", "I am stirring the bowl with the whisk"},
                                {"from", kStart + 0.75},
                                {"to", FormatTime(TimeFromSeconds(kStart + 5.25))}}
                               .dump();
  client::Response created = served_.Send("POST", "/api/v1/sentences", body, 201);
  EXPECT_EQ(created.headers["location"], "/api/v1/episodes/1");
  json episode = created.json();
  const json want = {{"episode_id", 1},
                     {"action", "stir"},
                     {"from", kStart + 0.75},
                     {"to", kStart + 5.25},
                     {"source", "sentence"},
                     {"text", "I am stirring the bowl with the whisk"},
                     {"created", kStart},
                     {"anchors",
                      {{{"anchor_id", "bowl-1"}, {"role", "patient"}, {"category", "bowl"}, {"phrase", "bowl"},
                        {"trajectory_slot", "partner"}},
                       {{"anchor_id", "whisk-1"}, {"role", "tool"}, {"category", "whisk"}, {"phrase", "whisk"},
                        {"trajectory_slot", "mover"}}}}};
  EXPECT_EQ(episode, want);
  EXPECT_EQ(Get("/api/v1/episodes/1"), want);
  EXPECT_EQ(Get("/api/v1/episodes"), json({{"episodes", {want}}}));
  EXPECT_EQ(Get("/api/v1/episodes?action=stir&limit=1"), json({{"episodes", {want}}}));
  EXPECT_EQ(Get("/api/v1/episodes?action=slice"), json({{"episodes", json::array()}}));
  EXPECT_EQ(Get("/api/v1/episodes/99", 404),
            Error(404, "NOT_FOUND", "episode 99 does not exist", {{"episode_id", "99"}}));
  EXPECT_EQ(Get("/api/v1/episodes/abc", 400)["error"]["details"], json({{"field", "episode_id"}}));
  EXPECT_EQ(Get("/api/v1/episodes?limit=0", 400)["error"]["details"], json({{"field", "limit"}}));
  EXPECT_EQ(Get("/api/v1/episodes?action=juggle", 422)["error"]["details"],
            json({{"field", "action"}, {"words", "juggle"}}));
  EXPECT_EQ(Get("/api/v1/episodes?action=mixing")["episodes"].size(), 1u) << "a synonym names its class";

  // The episode is a trajectory pair for training: the whisk (a) and the
  // bowl (b) at each of the 45 frames from 0.8 s to 5.2 s, labelled stir.
  Result<learning::LabelledTrajectory> t = served_.engine().EpisodeTrajectories(1);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(t->label, 2);
  EXPECT_EQ(t->group, "episode-1");
  EXPECT_EQ(t->trajectory.t.size(), 45u);
  EXPECT_NEAR(t->trajectory.t.front(), kStart + 0.8, 1e-3);
  // The bowl stands still; the whisk circles 5 cm around (0.12, 1) at 5 cm
  // above the bowl's centre (y = -0.05, up is -y without a table).
  EXPECT_NEAR((t->trajectory.b.front() - t->trajectory.b.back()).norm(), 0.0f, 1e-4f);
  EXPECT_NEAR(t->trajectory.a.front().z() - t->trajectory.b.front().z(), 0.05f, 1e-3f);
  EXPECT_EQ(served_.engine().EpisodeTrajectories(99).status().code(), StatusCode::kNotFound);

  // A training job takes it: one labelled episode, no built-in data set.
  pipeline::TrainRequest request;
  request.builtin_data = false;
  request.activate = false;
  request.max_epochs = 1;
  Result<pipeline::JobInfo> job = served_.engine().StartTraining(request);
  ASSERT_TRUE(job.ok()) << job.status();
  Result<pipeline::JobInfo> info = job;
  for (int i = 0; i < 600 && info.ok() && (info->state == pipeline::JobState::kQueued ||
                                           info->state == pipeline::JobState::kRunning); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // a poll, not a timing assertion
    info = served_.engine().Job(job->id);
  }
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(pipeline::JobStateName(info->state), std::string("succeeded")) << info->error;
  EXPECT_EQ(info->labelled_episodes, 1);
  EXPECT_EQ(info->builtin_episodes, 0);
}

TEST_F(LanguageApiTest, BadSentencesAre4xxNamingTheFieldOrTheWords) {
  const auto sentence = [](const std::string& text, double from = kStart + 1, double to = kStart + 5) {
    return json{{"text", text}, {"from", from}, {"to", to}}.dump();
  };
  EXPECT_EQ(Post("/api/v1/sentences", sentence("I am eating the bowl"), 422),
            Error(422, "INVALID_ARGUMENT", "cannot understand the words 'eating'", {{"field", "text"}, {"words", "eating"}}));
  EXPECT_EQ(Post("/api/v1/sentences", sentence("stir the zorblax with the whisk"), 422)["error"]["details"],
            json({{"field", "text"}, {"words", "zorblax"}}));
  EXPECT_EQ(Post("/api/v1/sentences", sentence("slice the lemon with the whisk"), 422),
            Error(422, "INVALID_ARGUMENT", "no anchor of category lemon ('lemon') was seen in the window",
                  {{"field", "text"}, {"words", "lemon"}}));
  // The plate was seen, but not in a window before the first frame.
  EXPECT_EQ(Post("/api/v1/sentences", sentence("put the plate", kStart - 10, kStart - 5), 422)["error"]["details"],
            json({{"field", "text"}, {"words", "plate"}}));
  EXPECT_EQ(Post("/api/v1/sentences", sentence("stir the bowl", kStart + 5, kStart + 1), 400),
            Error(400, "INVALID_ARGUMENT",
                  "from (" + FormatTime(TimeFromSeconds(kStart + 5)) + ") is after to (" +
                      FormatTime(TimeFromSeconds(kStart + 1)) + ")",
                  {{"field", "from"}}));
  EXPECT_EQ(Post("/api/v1/sentences", R"({"text": 5, "from": 1, "to": 2})", 400)["error"]["details"],
            json({{"field", "text"}}));
  EXPECT_EQ(Post("/api/v1/sentences", R"({"text": "stir the bowl", "from": true, "to": 2})", 400),
            Error(400, "INVALID_ARGUMENT", "member 'from' must be a time (seconds or ISO 8601), not boolean",
                  {{"field", "from"}}));
  EXPECT_EQ(Post("/api/v1/sentences", R"({"text": "stir the bowl", "from": "noon", "to": 2})", 400)["error"]["details"],
            json({{"field", "from"}}));
  EXPECT_EQ(Post("/api/v1/sentences", R"({"text": "stir the bowl", "from": 1})", 400),
            Error(400, "INVALID_ARGUMENT", "member 'to' is required", {{"field", "to"}}));
  EXPECT_EQ(Post("/api/v1/sentences", R"({"text": "stir the bowl", "from": 1, "to": 2, "colour": "red"})", 400),
            Error(400, "INVALID_ARGUMENT", "unknown member 'colour' (known: text, from, to)", {{"field", "colour"}}));
  EXPECT_EQ(Post("/api/v1/sentences", R"({"text": "stir the bowl",)", 400)["error"]["details"]["field"], "body");
  // Nothing was stored.
  EXPECT_EQ(Get("/api/v1/episodes"), json({{"episodes", json::array()}}));
}

class LanguageWithoutHistoryTest : public LanguageApiTest {
 protected:
  void SetUp() override { Start(false); }
};

// Without ConceptNet the mover is the tool and the score the probability;
// without a history a past time is answered from the engine's own actions,
// and labelling is refused.
TEST_F(LanguageWithoutHistoryTest, QueriesUseTheSnapshotAndSentencesNeedAHistory) {
  const json body = Get("/api/v1/query?action=" + action_);
  ASSERT_EQ(body["anchors"].size(), 2u) << body.dump();
  const json& whisk = body["anchors"][1];
  EXPECT_EQ(whisk["anchor_id"], "whisk-1");
  EXPECT_EQ(whisk["role"], "tool") << "a tie: the mover";
  EXPECT_EQ(whisk["score"], live_["probability"]);
  EXPECT_EQ(whisk["evidence"]["affordance"], nullptr);
  EXPECT_EQ(whisk["evidence"]["relatedness"], nullptr);
  char at[32];
  std::snprintf(at, sizeof at, "%.6f", live_["last"].get<double>());
  const json past = Get("/api/v1/query?action=" + action_ + "&at=" + at);
  ASSERT_EQ(past["anchors"].size(), 2u) << past.dump();
  EXPECT_EQ(past["anchors"][0]["phase"], "live");

  const json refused = Error(400, "FAILED_PRECONDITION", "anchord keeps no history in this run (start it with --db)",
                             json::object());
  EXPECT_EQ(Post("/api/v1/sentences",
                 json{{"text", "stir the bowl with the whisk"}, {"from", kStart}, {"to", kStart + 5}}.dump(), 400),
            refused);
  EXPECT_EQ(Get("/api/v1/episodes", 400), refused);
  EXPECT_EQ(Get("/api/v1/episodes/1", 400), refused);
}

}  // namespace
}  // namespace anchoring::server
