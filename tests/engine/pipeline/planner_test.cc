// The planner's pure parts (issue 8): a parsed sentence bound to the anchors
// seen in a window, and a stored episode turned into a learning trajectory.
#include "anchoring/pipeline/planner.h"

#include <gtest/gtest.h>

namespace anchoring::pipeline {
namespace {

language::ParsedSentence Parse(const std::string& text) {
  Result<language::ParsedSentence> s = language::ParseSentence(text);
  EXPECT_TRUE(s.ok()) << s.status();
  return s.ok() ? *s : language::ParsedSentence{};
}

TEST(PlannerTest, ObjectsBindByCategoryToTheAnchorThatMovedMost) {
  const std::vector<SeenAnchor> seen = {{AnchorId("knife-1"), "knife", 30, 0.01},
                                        {AnchorId("knife-2"), "knife", 30, 0.40},
                                        {AnchorId("lemon-1"), "lemon", 30, 0.0},
                                        {AnchorId("plate-1"), "plate", 30, 0.0}};
  Result<std::vector<history::EpisodeAnchor>> bound = BindObjects(Parse("I am slicing the lemon with the knife"), seen);
  ASSERT_TRUE(bound.ok()) << bound.status();
  ASSERT_EQ(bound->size(), 2u);
  EXPECT_EQ((*bound)[0].anchor_id, AnchorId("lemon-1"));
  EXPECT_EQ((*bound)[0].role, "patient");
  EXPECT_EQ((*bound)[0].category, "lemon");
  EXPECT_EQ((*bound)[0].phrase, "lemon");
  EXPECT_EQ((*bound)[0].trajectory_slot, "partner");
  EXPECT_EQ((*bound)[1].anchor_id, AnchorId("knife-2")) << "the knife that moved";
  EXPECT_EQ((*bound)[1].role, "tool");
  EXPECT_EQ((*bound)[1].trajectory_slot, "mover");
}

TEST(PlannerTest, ACandidateCategoryIsTriedInOrderAndTwoObjectsNeverShareAnAnchor) {
  // "bowl" is soup_bowl first, then bowl (the detections' name).
  const std::vector<SeenAnchor> seen = {{AnchorId("bowl-1"), "bowl", 10, 0.0}, {AnchorId("cup-1"), "cup", 10, 0.2},
                                        {AnchorId("cup-2"), "cup", 10, 0.0}};
  Result<std::vector<history::EpisodeAnchor>> bound = BindObjects(Parse("pour the cup into the bowl"), seen);
  ASSERT_TRUE(bound.ok()) << bound.status();
  EXPECT_EQ((*bound)[0].anchor_id, AnchorId("cup-1"));
  EXPECT_EQ((*bound)[0].trajectory_slot, "mover") << "what is poured moves";
  EXPECT_EQ((*bound)[1].anchor_id, AnchorId("bowl-1"));
  EXPECT_EQ((*bound)[1].category, "bowl");
  EXPECT_EQ((*bound)[1].role, "target");

  Result<std::vector<history::EpisodeAnchor>> two = BindObjects(Parse("put the cup into the cup"), seen);
  ASSERT_TRUE(two.ok()) << two.status();
  EXPECT_EQ((*two)[0].anchor_id, AnchorId("cup-1"));
  EXPECT_EQ((*two)[1].anchor_id, AnchorId("cup-2"));
}

TEST(PlannerTest, ACategoryNotSeenInTheWindowFailsNamingThePhrase) {
  const std::vector<SeenAnchor> seen = {{AnchorId("knife-1"), "knife", 10, 0.1}};
  Result<std::vector<history::EpisodeAnchor>> bound = BindObjects(Parse("slice the lemon with the knife"), seen);
  ASSERT_FALSE(bound.ok());
  EXPECT_EQ(bound.status().message(), "no anchor of category lemon ('lemon') was seen in the window");
  EXPECT_EQ(bound.status().details(), (std::map<std::string, std::string>{{"field", "text"}, {"words", "lemon"}}));
}

TEST(PlannerTest, AnEpisodeBecomesATrajectoryPairAtTheCommonStampsInTheTableFrame) {
  history::EpisodeRecord e;
  e.episode_id = 7;
  e.action = "slice";
  e.anchors = {{AnchorId("lemon-1"), "patient", "lemon", "lemon", "partner"},
               {AnchorId("knife-1"), "tool", "knife", "knife", "mover"}};
  const std::vector<history::PositionRecord> knife = {{TimeFromSeconds(1.0), {0.1f, 0, 1}},
                                                      {TimeFromSeconds(1.1), {0.2f, 0, 1}},
                                                      {TimeFromSeconds(1.2), {0.3f, 0, 1}}};
  const std::vector<history::PositionRecord> lemon = {{TimeFromSeconds(1.1), {0, 0, 1}}, {TimeFromSeconds(1.2), {0, 0, 1}}};
  // The camera's level frame: up is -y, so camera y = -0.5 is 0.5 above the origin.
  const perception::TableFrame table = perception::TableFrame::FromPlane({0, -1, 0, 0});
  Result<learning::LabelledTrajectory> t = EpisodeTrajectory(e, knife, lemon, table);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(t->label, 4) << "slice is the fifth class";
  EXPECT_EQ(t->group, "episode-7");
  ASSERT_EQ(t->trajectory.t.size(), 2u) << "1.0 s has no lemon sample";
  EXPECT_DOUBLE_EQ(t->trajectory.t[0], 1.1);
  ASSERT_EQ(t->trajectory.a.size(), 2u);
  EXPECT_NEAR((t->trajectory.a[1] - t->trajectory.b[1]).norm(), 0.3f, 1e-5f) << "the knife is 30 cm from the lemon";
  EXPECT_NEAR(t->trajectory.a[0].z(), t->trajectory.b[0].z(), 1e-6f) << "both at the same height";

  // One anchor, or no common stamps: nothing to train on.
  history::EpisodeRecord one = e;
  one.anchors.pop_back();
  EXPECT_EQ(EpisodeTrajectory(one, knife, lemon, table).status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(EpisodeTrajectory(e, knife, {}, table).status().message(),
            "episode 7 has 0 position samples of both anchors at the same time; training needs 2 or more");
}

}  // namespace
}  // namespace anchoring::pipeline
