// The language module: English about what happens on the table, as values.
//
// The paper labelled its recorded scenarios with a user's sentence ("I am
// slicing the lemon with the knife") and kept the anchors whose category
// labels matched the sentence's vocabulary (§4.1, done by hand there); this
// module does the reading, pipeline/planner.h the matching.
//
// Two parsers, both pure functions (no I/O, no state; thread-safe):
//   ParseSentence  "I am slicing the lemon with the knife" -> the action
//                  class (slice) and the objects with their roles and
//                  candidate categories, for labelling an episode;
//   ParseQuestion  "which anchor is being stirred?", "where is the mug?",
//                  "what is the person doing?" -> a Question.
//
// The lexicon (lexicon.cc, also in README.md) is small and written down:
//   verbs    lemmatised (stirred, stirring, stirs -> stir; cutting -> cut)
//            then mapped by synonym to one of the action classes
//            (pipeline::ActionClasses: pour, put, stir, grate, slice);
//            mix/whisk/blend/beat -> stir, cut/chop/dice/carve -> slice,
//            shred/rasp -> grate, fill/empty/decant -> pour,
//            place/set/move/lay/drop/leave -> put;
//   nouns    plurals singularised (knives -> knife, cherries -> cherry),
//            then phrases of up to three words mapped to object categories,
//            most specific first: "wooden spoon" -> wooden_spoon, "spoon" ->
//            wooden_spoon or spoon, "mug" -> coffee_mug or mug; the
//            simulator's twelve categories, the detections' and the
//            classifier's kitchen labels; adjectives of colour, size and
//            state are accepted and dropped;
//   roles    by preposition: "with"/"using" X -> tool; "into"/"onto"/"on"/
//            "in"/"over"/"to" X -> target; "from"/"out of" X -> source; the
//            direct object (or the subject of a passive, "the lemon was
//            sliced") -> patient;
//   fillers  subjects (I, we, you, the person, the robot, ...), auxiliaries,
//            determiners and a few adverbs are skipped; substances (water,
//            milk, soup, ...) are accepted but name no anchor.
// Any other word makes the parse fail with kInvalidArgument whose details
// are {"field": <the caller's field>, "words": "w1 w2"} (the unknown words,
// in order, space-separated, the first 20 then " ..."); the message names
// them too.
#ifndef ANCHORING_LANGUAGE_PARSER_H_
#define ANCHORING_LANGUAGE_PARSER_H_

#include <optional>
#include <string>
#include <vector>

#include "anchoring/core/status.h"

namespace anchoring::language {

/// The action classes the lexicon maps verbs to, in the models' order:
/// pour, put, stir, grate, slice (equal to pipeline::ActionClasses()).
const std::vector<std::string>& ActionClasses();

/// The lemma of an English verb form: "stirred", "stirring", "stirs" ->
/// "stir"; "cutting" -> "cut"; "placed" -> "place"; unknown forms lowercased.
std::string LemmatizeVerb(const std::string& word);
/// The action class of a verb form, through its lemma and the synonym
/// table: "mixing" -> "stir", "cut" -> "slice"; nullopt for other verbs.
std::optional<std::string> ActionOfVerb(const std::string& word);
/// The singular of a noun: "knives" -> "knife", "boxes" -> "box", "mugs" -> "mug".
std::string SingularNoun(const std::string& word);
/// The candidate categories of a noun phrase without determiners, most
/// specific first: "wooden spoon" -> {wooden_spoon}; "spoons" ->
/// {wooden_spoon, spoon}; an empty list when it names no object.
std::vector<std::string> CategoriesOf(const std::string& phrase);

/// The roles an object can take in a sentence.
enum class Role { kPatient, kTool, kTarget, kSource };
const char* RoleName(Role role);  // "patient", "tool", "target", "source"

struct ObjectPhrase {
  std::string text;                     // as written, without determiners: "wooden spoon"
  std::vector<std::string> categories;  // candidates, most specific first
  Role role = Role::kPatient;
};

struct ParsedSentence {
  std::string verb;                   // as written: "slicing"
  std::string action;                 // one of ActionClasses()
  std::vector<ObjectPhrase> objects;  // in the order written
  std::vector<std::string> substances;  // accepted nouns that name no anchor ("water")
};

/// Parses a sentence about one action. kInvalidArgument (details field,
/// words) for words outside the lexicon, for no action verb ("words" then
/// holds the sentence's words that are not fillers), for two action verbs,
/// and for an empty text; `field` is the request's field name.
Result<ParsedSentence> ParseSentence(const std::string& text, const std::string& field = "text");

/// What a question asks.
enum class QuestionKind {
  kWhichIsActedOn,  // "which anchor is being stirred?", "what is being poured?"
  kWhichActs,       // "what is stirring?", "which anchor is used to stir?"
  kWhere,           // "where is the mug?"
  kDoing,           // "what is the person doing?", "what is happening?"
};
const char* QuestionKindName(QuestionKind kind);  // "acted_on", "acts", "where", "doing"

struct Question {
  QuestionKind kind = QuestionKind::kDoing;
  std::string action;                 // kWhichIsActedOn, kWhichActs: one of ActionClasses()
  std::optional<ObjectPhrase> object; // kWhere: the object asked about
  std::string agent;                  // kDoing: "person", "robot" or "" (what is happening)
};

/// Parses one question. kInvalidArgument (details field, words) for words
/// outside the lexicon or a question of no known form.
Result<Question> ParseQuestion(const std::string& text, const std::string& field = "question");

}  // namespace anchoring::language

#endif  // ANCHORING_LANGUAGE_PARSER_H_
