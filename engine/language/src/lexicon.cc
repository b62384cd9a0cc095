// The lexicon: every table the parsers use, in one file (README.md repeats
// it). Lookups are on lowercase ASCII words.
#include "lexicon.h"

#include <map>
#include <set>

namespace anchoring::language {

namespace {

// Irregular or doubled forms that the suffix rules below would get wrong.
const std::map<std::string, std::string>& IrregularVerbs() {
  static const std::map<std::string, std::string> kTable = {
      {"put", "put"},       {"puts", "put"},      {"putting", "put"},   {"cut", "cut"},
      {"cuts", "cut"},      {"cutting", "cut"},   {"set", "set"},       {"sets", "set"},
      {"setting", "set"},   {"laid", "lay"},      {"left", "leave"},    {"shredded", "shred"},
      {"shredding", "shred"}, {"chopped", "chop"}, {"chopping", "chop"}, {"stirred", "stir"},
      {"stirring", "stir"}, {"ground", "grind"},  {"dropped", "drop"},  {"dropping", "drop"},
      {"emptied", "empty"}, {"empties", "empty"}, {"did", "do"},        {"done", "do"},
      {"doing", "do"},      {"does", "do"},       {"used", "use"},      {"using", "use"},
  };
  return kTable;
}

// Verb lemma -> action class (pour, put, stir, grate, slice).
const std::map<std::string, std::string>& ActionSynonyms() {
  static const std::map<std::string, std::string> kTable = {
      {"pour", "pour"},    {"fill", "pour"},    {"empty", "pour"},   {"decant", "pour"},  {"tip", "pour"},
      {"put", "put"},      {"place", "put"},    {"set", "put"},      {"move", "put"},     {"lay", "put"},
      {"drop", "put"},     {"leave", "put"},    {"position", "put"}, {"stir", "stir"},    {"mix", "stir"},
      {"whisk", "stir"},   {"blend", "stir"},   {"beat", "stir"},    {"grate", "grate"},  {"shred", "grate"},
      {"rasp", "grate"},   {"grind", "grate"},  {"slice", "slice"},  {"cut", "slice"},    {"chop", "slice"},
      {"dice", "slice"},   {"carve", "slice"},  {"halve", "slice"},
  };
  return kTable;
}

// Noun phrase (singular, lowercase, words joined by spaces) -> candidate
// categories, most specific first. The simulator's twelve categories
// (sim::Categories), the detections' plain names and the ImageNet labels of
// the classifier's kitchen objects.
const std::map<std::string, std::vector<std::string>>& NounCategories() {
  static const std::map<std::string, std::vector<std::string>> kTable = {
      {"coffee mug", {"coffee_mug"}},
      {"mug", {"coffee_mug", "mug"}},
      {"beer bottle", {"beer_bottle"}},
      {"bottle", {"beer_bottle", "bottle", "water_bottle", "wine_bottle"}},
      {"water bottle", {"water_bottle"}},
      {"wine bottle", {"wine_bottle"}},
      {"wooden spoon", {"wooden_spoon"}},
      {"spoon", {"wooden_spoon", "spoon"}},
      {"ladle", {"ladle"}},
      {"soup bowl", {"soup_bowl"}},
      {"mixing bowl", {"mixing_bowl"}},
      {"bowl", {"soup_bowl", "bowl", "mixing_bowl"}},
      {"knife", {"knife", "cleaver"}},
      {"cleaver", {"cleaver"}},
      {"lemon", {"lemon"}},
      {"orange", {"orange"}},
      {"grater", {"grater"}},
      {"cheese", {"cheese"}},
      {"cutting board", {"cutting_board"}},
      {"chopping board", {"cutting_board"}},
      {"board", {"cutting_board"}},
      {"cup", {"cup", "coffee_mug", "measuring_cup"}},
      {"measuring cup", {"measuring_cup"}},
      {"glass", {"glass", "cup"}},
      {"plate", {"plate"}},
      {"dish", {"plate"}},
      {"whisk", {"whisk"}},
      {"spatula", {"spatula"}},
      {"fork", {"fork"}},
      {"pan", {"frying_pan", "pan"}},
      {"frying pan", {"frying_pan"}},
      {"pot", {"pot"}},
      {"wok", {"wok"}},
      {"teapot", {"teapot"}},
      {"jug", {"water_jug", "jug", "pitcher"}},
      {"pitcher", {"pitcher", "water_jug"}},
      {"strainer", {"strainer"}},
      {"towel", {"towel", "paper_towel", "dishrag"}},
      {"sponge", {"sponge"}},
      {"apple", {"apple", "granny_smith"}},
      {"banana", {"banana"}},
      {"cucumber", {"cucumber"}},
      {"pepper", {"bell_pepper"}},
      {"bell pepper", {"bell_pepper"}},
      {"carrot", {"carrot"}},
      {"potato", {"potato"}},
      {"tomato", {"tomato"}},
      {"onion", {"onion"}},
      {"mushroom", {"mushroom"}},
      {"bread", {"french_loaf", "bread"}},
      {"loaf", {"french_loaf", "bread"}},
  };
  return kTable;
}

// Plurals that the suffix rules get wrong.
const std::map<std::string, std::string>& IrregularNouns() {
  static const std::map<std::string, std::string> kTable = {
      {"knives", "knife"},    {"loaves", "loaf"},      {"potatoes", "potato"}, {"tomatoes", "tomato"},
      {"glasses", "glass"},   {"dishes", "dish"},      {"peaches", "peach"},   {"grater", "grater"},
      {"cheese", "cheese"},   {"ladles", "ladle"},     {"sponges", "sponge"},  {"oranges", "orange"},
  };
  return kTable;
}

bool In(const std::set<std::string>& set, const std::string& word) { return set.count(word) > 0; }

}  // namespace

const std::vector<std::string>& ActionClasses() {
  static const std::vector<std::string> kClasses = {"pour", "put", "stir", "grate", "slice"};
  return kClasses;
}

std::string LemmatizeVerb(const std::string& word) {
  if (const auto it = IrregularVerbs().find(word); it != IrregularVerbs().end()) return it->second;
  const auto& synonyms = ActionSynonyms();
  auto known = [&](const std::string& w) { return synonyms.count(w) > 0; };
  if (known(word)) return word;
  auto ends = [&](const char* suffix) {
    const std::string s(suffix);
    return word.size() > s.size() + 1 && word.compare(word.size() - s.size(), s.size(), s) == 0;
  };
  // Try the stem, the stem + 'e' (slicing -> slice) and the undoubled stem
  // (stirring -> stir), first the one the verb table knows.
  for (const char* suffix : {"ing", "ed", "es", "s"}) {
    if (!ends(suffix)) continue;
    const std::string stem = word.substr(0, word.size() - std::string(suffix).size());
    std::vector<std::string> candidates = {stem, stem + "e"};
    if (stem.size() >= 2 && stem[stem.size() - 1] == stem[stem.size() - 2]) candidates.push_back(stem.substr(0, stem.size() - 1));
    if (stem.size() >= 2 && stem.back() == 'i') candidates.push_back(stem.substr(0, stem.size() - 1) + "y");  // emptied
    for (const std::string& c : candidates)
      if (known(c)) return c;
  }
  return word;
}

std::optional<std::string> ActionOfVerb(const std::string& word) {
  const auto it = ActionSynonyms().find(LemmatizeVerb(word));
  if (it == ActionSynonyms().end()) return std::nullopt;
  return it->second;
}

std::string SingularNoun(const std::string& word) {
  if (const auto it = IrregularNouns().find(word); it != IrregularNouns().end()) return it->second;
  if (NounCategories().count(word)) return word;
  auto ends = [&](const std::string& s) {
    return word.size() > s.size() && word.compare(word.size() - s.size(), s.size(), s) == 0;
  };
  if (ends("ies")) return word.substr(0, word.size() - 3) + "y";
  if (ends("ches") || ends("shes") || ends("xes") || ends("sses")) return word.substr(0, word.size() - 2);
  if (ends("s") && !ends("ss")) return word.substr(0, word.size() - 1);
  return word;
}

std::vector<std::string> CategoriesOf(const std::string& phrase) {
  // Singularise the head (the last word): "wooden spoons" -> "wooden spoon".
  const std::size_t space = phrase.rfind(' ');
  const std::string head = space == std::string::npos ? phrase : phrase.substr(space + 1);
  const std::string key = (space == std::string::npos ? "" : phrase.substr(0, space + 1)) + SingularNoun(head);
  const auto it = NounCategories().find(key);
  if (it == NounCategories().end()) return {};
  return it->second;
}

const char* RoleName(Role role) {
  switch (role) {
    case Role::kPatient: return "patient";
    case Role::kTool: return "tool";
    case Role::kTarget: return "target";
    case Role::kSource: return "source";
  }
  return "patient";
}

bool IsDeterminer(const std::string& w) {
  static const std::set<std::string> kWords = {"the", "a", "an", "this", "that", "these", "those", "my", "your",
                                               "his", "her", "our", "their", "its", "some", "one", "another"};
  return In(kWords, w);
}

bool IsFiller(const std::string& w) {
  static const std::set<std::string> kWords = {
      // subjects and agents
      "i", "we", "you", "he", "she", "they", "it", "someone", "somebody", "person", "robot", "human", "user", "me",
      // auxiliaries (with the tokeniser's split contractions: "i'm" -> "i", "m")
      "am", "is", "are", "was", "were", "be", "been", "being", "m", "re", "s", "ve", "have", "has", "had", "will",
      "just", "now", "currently", "then", "slowly", "quickly", "carefully", "gently", "again", "and", "by", "also",
      "please", "up", "down", "all", "both", "here", "there"};
  return In(kWords, w) || IsDeterminer(w);
}

bool IsAdjective(const std::string& w) {
  static const std::set<std::string> kWords = {
      "big",   "small",  "large", "little", "tiny", "tall",  "short", "long", "red",   "green", "blue",
      "yellow", "white", "black", "brown",  "grey", "gray",  "pink",  "purple", "metal", "plastic", "ceramic",
      "steel", "wooden", "clean",  "dirty", "empty",  "full", "sharp", "blunt", "old",   "new",   "other", "left",
      "right", "first",  "second", "whole", "half", "fresh", "ripe",  "hot",   "cold"};
  return In(kWords, w);
}

bool IsSubstance(const std::string& w) {
  static const std::set<std::string> kWords = {"water", "milk", "juice", "coffee", "tea", "soup", "sauce",
                                               "batter", "dough", "oil", "wine", "beer", "sugar", "salt",
                                               "flour", "cream", "egg", "food", "ingredient", "content"};
  return In(kWords, w);
}

std::optional<Role> RoleOfPreposition(const std::string& w) {
  static const std::map<std::string, Role> kTable = {
      {"with", Role::kTool},    {"using", Role::kTool},    {"into", Role::kTarget}, {"onto", Role::kTarget},
      {"on", Role::kTarget},    {"in", Role::kTarget},     {"over", Role::kTarget}, {"to", Role::kTarget},
      {"inside", Role::kTarget}, {"beside", Role::kTarget}, {"next", Role::kTarget}, {"from", Role::kSource},
      {"out", Role::kSource},   {"of", Role::kSource},
  };
  const auto it = kTable.find(w);
  if (it == kTable.end()) return std::nullopt;
  return it->second;
}

std::optional<std::string> AgentOf(const std::string& w) {
  static const std::map<std::string, std::string> kTable = {
      {"person", "person"}, {"human", "person"}, {"user", "person"}, {"man", "person"}, {"woman", "person"},
      {"i", "person"},      {"robot", "robot"},  {"you", "robot"},
  };
  const auto it = kTable.find(w);
  if (it == kTable.end()) return std::nullopt;
  return it->second;
}

}  // namespace anchoring::language
