// The sentence and question parsers (issue 8): verbs lemmatised and mapped
// by synonym to the action classes, noun phrases to categories with roles,
// and every failure naming the words it could not read.
#include "anchoring/language/parser.h"

#include <gtest/gtest.h>

namespace anchoring::language {
namespace {

std::vector<std::string> Categories(const ParsedSentence& s, std::size_t i) { return s.objects.at(i).categories; }

TEST(LanguageTest, VerbFormsLemmatiseToTheirLemma) {
  EXPECT_EQ(LemmatizeVerb("stirred"), "stir");
  EXPECT_EQ(LemmatizeVerb("stirring"), "stir");
  EXPECT_EQ(LemmatizeVerb("stirs"), "stir");
  EXPECT_EQ(LemmatizeVerb("slicing"), "slice");
  EXPECT_EQ(LemmatizeVerb("sliced"), "slice");
  EXPECT_EQ(LemmatizeVerb("cutting"), "cut");
  EXPECT_EQ(LemmatizeVerb("pouring"), "pour");
  EXPECT_EQ(LemmatizeVerb("placed"), "place");
  EXPECT_EQ(LemmatizeVerb("grates"), "grate");
  EXPECT_EQ(LemmatizeVerb("mixes"), "mix");
  EXPECT_EQ(LemmatizeVerb("emptied"), "empty");
}

TEST(LanguageTest, SynonymsMapToTheFiveActionClasses) {
  EXPECT_EQ(ActionOfVerb("cut"), "slice");
  EXPECT_EQ(ActionOfVerb("chopping"), "slice");
  EXPECT_EQ(ActionOfVerb("mixing"), "stir");
  EXPECT_EQ(ActionOfVerb("whisked"), "stir");
  EXPECT_EQ(ActionOfVerb("shredded"), "grate");
  EXPECT_EQ(ActionOfVerb("filling"), "pour");
  EXPECT_EQ(ActionOfVerb("placing"), "put");
  EXPECT_EQ(ActionOfVerb("put"), "put");
  EXPECT_EQ(ActionOfVerb("stir"), "stir");
  EXPECT_EQ(ActionOfVerb("eat"), std::nullopt);
  EXPECT_EQ(ActionOfVerb("stirr"), std::nullopt);
  EXPECT_EQ(ActionClasses(), (std::vector<std::string>{"pour", "put", "stir", "grate", "slice"}));
}

TEST(LanguageTest, NounPhrasesMapToCategoriesMostSpecificFirst) {
  EXPECT_EQ(SingularNoun("knives"), "knife");
  EXPECT_EQ(SingularNoun("mugs"), "mug");
  EXPECT_EQ(SingularNoun("dishes"), "dish");
  EXPECT_EQ(SingularNoun("cherries"), "cherry");
  EXPECT_EQ(SingularNoun("glass"), "glass");
  EXPECT_EQ(CategoriesOf("wooden spoon"), std::vector<std::string>{"wooden_spoon"});
  EXPECT_EQ(CategoriesOf("wooden spoons"), std::vector<std::string>{"wooden_spoon"});
  EXPECT_EQ(CategoriesOf("spoon"), (std::vector<std::string>{"wooden_spoon", "spoon"}));
  EXPECT_EQ(CategoriesOf("mug"), (std::vector<std::string>{"coffee_mug", "mug"}));
  EXPECT_EQ(CategoriesOf("cutting board"), std::vector<std::string>{"cutting_board"});
  EXPECT_EQ(CategoriesOf("bowls"), (std::vector<std::string>{"soup_bowl", "bowl", "mixing_bowl"}));
  EXPECT_TRUE(CategoriesOf("nematode").empty());
}

TEST(LanguageTest, TheBriefsSentenceIsASliceOfTheLemonWithTheKnife) {
  Result<ParsedSentence> s = ParseSentence("I am slicing the lemon with the knife");
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->verb, "slicing");
  EXPECT_EQ(s->action, "slice");
  ASSERT_EQ(s->objects.size(), 2u);
  EXPECT_EQ(s->objects[0].text, "lemon");
  EXPECT_EQ(s->objects[0].role, Role::kPatient);
  EXPECT_EQ(Categories(*s, 0), std::vector<std::string>{"lemon"});
  EXPECT_EQ(s->objects[1].text, "knife");
  EXPECT_EQ(s->objects[1].role, Role::kTool);
}

TEST(LanguageTest, AdjectivesPluralsAndPrepositionsGiveTheirRoles) {
  Result<ParsedSentence> s = ParseSentence("The robot is mixing the big red soup bowl using a wooden spoon.");
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->action, "stir");
  ASSERT_EQ(s->objects.size(), 2u);
  EXPECT_EQ(s->objects[0].text, "soup bowl");
  EXPECT_EQ(s->objects[0].role, Role::kPatient);
  EXPECT_EQ(s->objects[1].text, "wooden spoon");
  EXPECT_EQ(s->objects[1].role, Role::kTool);

  Result<ParsedSentence> pour = ParseSentence("pour the water from a mug into the bowl");
  ASSERT_TRUE(pour.ok()) << pour.status();
  EXPECT_EQ(pour->action, "pour");
  EXPECT_EQ(pour->substances, std::vector<std::string>{"water"});
  ASSERT_EQ(pour->objects.size(), 2u);
  EXPECT_EQ(pour->objects[0].role, Role::kSource);
  EXPECT_EQ(Categories(*pour, 0), (std::vector<std::string>{"coffee_mug", "mug"}));
  EXPECT_EQ(pour->objects[1].role, Role::kTarget);

  Result<ParsedSentence> put = ParseSentence("I'm putting the knives on the cutting board");
  ASSERT_TRUE(put.ok()) << put.status();
  EXPECT_EQ(put->action, "put");
  ASSERT_EQ(put->objects.size(), 2u);
  EXPECT_EQ(put->objects[0].text, "knives");
  EXPECT_EQ(Categories(*put, 0), (std::vector<std::string>{"knife", "cleaver"}));
  EXPECT_EQ(put->objects[1].text, "cutting board");
  EXPECT_EQ(put->objects[1].role, Role::kTarget);
}

TEST(LanguageTest, APassiveSubjectIsThePatientAndAnActiveOneTheTool) {
  Result<ParsedSentence> passive = ParseSentence("the cheese was grated with the grater");
  ASSERT_TRUE(passive.ok()) << passive.status();
  EXPECT_EQ(passive->action, "grate");
  ASSERT_EQ(passive->objects.size(), 2u);
  EXPECT_EQ(passive->objects[0].text, "cheese");
  EXPECT_EQ(passive->objects[0].role, Role::kPatient);
  EXPECT_EQ(passive->objects[1].role, Role::kTool);

  Result<ParsedSentence> active = ParseSentence("the knife cuts the orange");
  ASSERT_TRUE(active.ok()) << active.status();
  EXPECT_EQ(active->action, "slice");
  ASSERT_EQ(active->objects.size(), 2u);
  EXPECT_EQ(active->objects[0].text, "knife");
  EXPECT_EQ(active->objects[0].role, Role::kTool);
  EXPECT_EQ(active->objects[1].role, Role::kPatient);
}

TEST(LanguageTest, AWhiskAfterADeterminerIsANounNotTheVerb) {
  Result<ParsedSentence> s = ParseSentence("stirring the bowl with the whisk");
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->action, "stir");
  ASSERT_EQ(s->objects.size(), 2u);
  EXPECT_EQ(Categories(*s, 1), std::vector<std::string>{"whisk"});
}

TEST(LanguageTest, UnknownWordsAreNamedInOrder) {
  Result<ParsedSentence> s = ParseSentence("I am slicing the zorblax with the flimflam");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.status().message(), "cannot understand the words 'zorblax flimflam'");
  EXPECT_EQ(s.status().details(), (std::map<std::string, std::string>{{"field", "text"}, {"words", "zorblax flimflam"}}));
}

TEST(LanguageTest, AHugeTextIsNamedByItsFirstTwentyUnknownWords) {
  std::string text = "stir";
  for (int i = 0; i < 10000; ++i) text += " blah" + std::to_string(i);
  Result<ParsedSentence> s = ParseSentence(text);
  ASSERT_FALSE(s.ok());
  std::string want;
  for (int i = 0; i < 20; ++i) want += (i ? " blah" : "blah") + std::to_string(i);
  EXPECT_EQ(s.status().details().at("words"), want + " ...");
}

TEST(LanguageTest, NoActionVerbOrTwoOfThemFailNamingThem) {
  Result<ParsedSentence> none = ParseSentence("I am eating the lemon");
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.status().details().at("words"), "eating") << none.status();

  Result<ParsedSentence> no_verb = ParseSentence("the lemon and the knife");
  ASSERT_FALSE(no_verb.ok());
  EXPECT_EQ(no_verb.status().message(),
            "no action verb (pour, put, stir, grate, slice or a synonym) in 'the lemon and the knife'");
  EXPECT_EQ(no_verb.status().details().at("words"), "lemon knife");

  Result<ParsedSentence> two = ParseSentence("slice the lemon and stir the bowl");
  ASSERT_FALSE(two.ok());
  EXPECT_EQ(two.status().message(), "one action per text: 'slice' and 'stir'");
  EXPECT_EQ(two.status().details().at("words"), "slice stir");

  Result<ParsedSentence> empty = ParseSentence("  ?! ");
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.status().message(), "the text has no words");
}

TEST(LanguageTest, QuestionsAboutActionsWhereAndDoing) {
  Result<Question> q = ParseQuestion("Which anchor is being stirred?");
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->kind, QuestionKind::kWhichIsActedOn);
  EXPECT_EQ(q->action, "stir");

  q = ParseQuestion("what is being poured?");
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->kind, QuestionKind::kWhichIsActedOn);
  EXPECT_EQ(q->action, "pour");

  q = ParseQuestion("what is cutting?");
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->kind, QuestionKind::kWhichActs);
  EXPECT_EQ(q->action, "slice");

  // Found in review: the simple present asks for the actor too.
  q = ParseQuestion("what stirs?");
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->kind, QuestionKind::kWhichActs);
  q = ParseQuestion("which anchor is sliced?");
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->kind, QuestionKind::kWhichIsActedOn);

  q = ParseQuestion("which object is used to mix");
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->kind, QuestionKind::kWhichActs);
  EXPECT_EQ(q->action, "stir");

  q = ParseQuestion("Where is the mug?");
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->kind, QuestionKind::kWhere);
  ASSERT_TRUE(q->object.has_value());
  EXPECT_EQ(q->object->categories, (std::vector<std::string>{"coffee_mug", "mug"}));

  q = ParseQuestion("where are the wooden spoons");
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->object->categories, std::vector<std::string>{"wooden_spoon"});

  q = ParseQuestion("What is the person doing?");
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->kind, QuestionKind::kDoing);
  EXPECT_EQ(q->agent, "person");

  q = ParseQuestion("what is the robot doing");
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->agent, "robot");
}

TEST(LanguageTest, QuestionsItCannotReadNameTheWords) {
  Result<Question> q = ParseQuestion("which anchor is being frobnicated?");
  ASSERT_FALSE(q.ok());
  EXPECT_EQ(q.status().details(),
            (std::map<std::string, std::string>{{"field", "question"}, {"words", "frobnicated"}}));
  q = ParseQuestion("where is the nematode");
  ASSERT_FALSE(q.ok());
  EXPECT_EQ(q.status().details().at("words"), "nematode");
  q = ParseQuestion("how are you");
  ASSERT_FALSE(q.ok());
  EXPECT_EQ(q.status().message(), "cannot understand the question 'how are you'");
}

}  // namespace
}  // namespace anchoring::language
