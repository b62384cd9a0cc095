// The sentence and question parsers: tokenise, find the action verb, read
// the noun phrases around it. A small deterministic grammar over the
// lexicon (lexicon.cc); see parser.h for what each accepts.
#include "anchoring/language/parser.h"

#include <cctype>

#include "lexicon.h"

namespace anchoring::language {

namespace {

// Lowercase words of [a-z0-9] (and any non-ASCII byte, so that such a word
// is kept whole and reported as unknown); everything else separates words.
std::vector<std::string> Tokenize(const std::string& text) {
  std::vector<std::string> words;
  std::string word;
  for (char c : text) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (std::isalnum(u) || u >= 0x80) {
      word.push_back(u < 0x80 ? static_cast<char>(std::tolower(u)) : c);
    } else if (!word.empty()) {
      words.push_back(std::move(word));
      word.clear();
    }
  }
  if (!word.empty()) words.push_back(std::move(word));
  return words;
}

std::string Join(const std::vector<std::string>& words) {
  std::string out;
  for (const std::string& w : words) out += (out.empty() ? "" : " ") + w;
  return out;
}

// At most kShownWords words, then " ...": an error never echoes a huge body.
constexpr std::size_t kShownWords = 20;
std::string Shown(const std::vector<std::string>& words) {
  if (words.size() <= kShownWords) return Join(words);
  return Join(std::vector<std::string>(words.begin(), words.begin() + kShownWords)) + " ...";
}

Status Unparsed(const std::string& what, const std::vector<std::string>& words, const std::string& field) {
  return InvalidArgumentError("cannot understand " + what + " '" + Shown(words) + "'")
      .WithDetail("field", field)
      .WithDetail("words", Shown(words));
}

// Reads the longest noun phrase at words[i...] (determiners and adjectives
// dropped; at most three content words): its categories and the words it
// took. Advances i past it; nullopt (i unchanged) when no phrase starts here.
std::optional<ObjectPhrase> ReadObject(const std::vector<std::string>& words, std::size_t& i) {
  std::size_t j = i;
  while (j < words.size() && IsDeterminer(words[j])) ++j;
  std::vector<std::string> content;  // adjectives kept for "wooden spoon", "cutting board"
  std::size_t k = j;
  while (k < words.size() && content.size() < 4 && !IsFiller(words[k]) && !RoleOfPreposition(words[k])) {
    // A verb form ends the phrase, unless it is a noun after a determiner
    // or adjective ("the whisk").
    if (ActionOfVerb(words[k]) &&
        !(k > 0 && (IsDeterminer(words[k - 1]) || IsAdjective(words[k - 1])) && !CategoriesOf(words[k]).empty()))
      break;
    content.push_back(words[k]);
    ++k;
  }
  // "cutting board", "mixing bowl": a verb form inside a known phrase.
  if (k < words.size() && ActionOfVerb(words[k]) && k + 1 < words.size() &&
      !CategoriesOf(words[k] + " " + words[k + 1]).empty()) {
    content.push_back(words[k]);
    content.push_back(words[k + 1]);
    k += 2;
  }
  // The longest suffix of the content words that names a category, the
  // words before it being adjectives: "big wooden spoon" -> "wooden spoon".
  for (std::size_t start = 0; start < content.size(); ++start) {
    for (std::size_t end = content.size(); end > start; --end) {
      std::vector<std::string> phrase(content.begin() + start, content.begin() + end);
      std::vector<std::string> categories = CategoriesOf(Join(phrase));
      if (categories.empty()) continue;
      bool adjectives = true;
      for (std::size_t a = 0; a < start; ++a) adjectives &= IsAdjective(content[a]);
      if (!adjectives) continue;
      i = j + end;
      return ObjectPhrase{Join(phrase), std::move(categories), Role::kPatient};
    }
  }
  return std::nullopt;
}

bool IsBeForm(const std::string& w) {
  return w == "is" || w == "are" || w == "was" || w == "were" || w == "be" || w == "been" || w == "being" || w == "s";
}

// A past participle or simple past: stirred, cut, put, set, ground.
bool IsParticiple(const std::string& w) {
  return (w.size() > 2 && w.compare(w.size() - 2, 2, "ed") == 0) || w == "cut" || w == "put" || w == "set" ||
         w == "laid" || w == "left" || w == "ground";
}

}  // namespace

Result<ParsedSentence> ParseSentence(const std::string& text, const std::string& field) {
  const std::vector<std::string> words = Tokenize(text);
  if (words.empty())
    return InvalidArgumentError("the " + field + " has no words").WithDetail("field", field).WithDetail("words", "");
  ParsedSentence out;
  std::vector<std::string> unknown;
  std::vector<ObjectPhrase> before;  // noun phrases before the verb
  bool preposition = false;          // a preposition gives the next phrase its role:
  Role preposition_role = Role::kPatient;
  bool passive = false, verb_found = false;
  std::string second_verb;
  for (std::size_t i = 0; i < words.size();) {
    const std::string& w = words[i];
    // A verb, unless a determiner or adjective makes it a noun ("the whisk").
    const bool after_noun_word = i > 0 && (IsDeterminer(words[i - 1]) || IsAdjective(words[i - 1]));
    if (const auto action = ActionOfVerb(w); action && !after_noun_word &&
                                              !(i + 1 < words.size() && !CategoriesOf(w + " " + words[i + 1]).empty())) {
      if (verb_found) {
        if (second_verb.empty()) second_verb = w;
      } else {
        verb_found = true;
        out.verb = w;
        out.action = *action;
        passive = i > 0 && IsBeForm(words[i - 1]) && IsParticiple(w) && !before.empty();
      }
      preposition = false;  // "use the knife to slice the lemon": the lemon is the patient
      ++i;
      continue;
    }
    if (const auto role = RoleOfPreposition(w)) {
      preposition = true;
      preposition_role = *role;
      ++i;
      continue;
    }
    if (w == "use" || w == "uses" || w == "used") {  // "use the knife to ..."
      preposition = true;
      preposition_role = Role::kTool;
      ++i;
      continue;
    }
    if (std::optional<ObjectPhrase> object = ReadObject(words, i)) {
      if (!verb_found && !preposition) {
        before.push_back(std::move(*object));
      } else {
        object->role = preposition ? preposition_role : Role::kPatient;
        out.objects.push_back(std::move(*object));
      }
      preposition = false;
      continue;
    }
    if (IsSubstance(SingularNoun(w))) {
      out.substances.push_back(SingularNoun(w));
      preposition = false;
      ++i;
      continue;
    }
    if (!IsFiller(w) && !IsAdjective(w)) unknown.push_back(w);
    ++i;
  }
  if (!unknown.empty()) return Unparsed("the words", unknown, field);
  if (!verb_found) {
    std::vector<std::string> content;
    for (const std::string& w : words)
      if (!IsFiller(w)) content.push_back(w);
    return InvalidArgumentError("no action verb (pour, put, stir, grate, slice or a synonym) in '" + Shown(words) + "'")
        .WithDetail("field", field)
        .WithDetail("words", Shown(content));
  }
  if (!second_verb.empty())
    return InvalidArgumentError("one action per " + field + ": '" + out.verb + "' and '" + second_verb + "'")
        .WithDetail("field", field)
        .WithDetail("words", out.verb + " " + second_verb);
  // Phrases before the verb: the patient of a passive ("the lemon was
  // sliced"), else the instrument as subject ("the knife slices the lemon").
  for (ObjectPhrase& o : before) o.role = passive ? Role::kPatient : Role::kTool;
  out.objects.insert(out.objects.begin(), std::make_move_iterator(before.begin()), std::make_move_iterator(before.end()));
  return out;
}

const char* QuestionKindName(QuestionKind kind) {
  switch (kind) {
    case QuestionKind::kWhichIsActedOn: return "acted_on";
    case QuestionKind::kWhichActs: return "acts";
    case QuestionKind::kWhere: return "where";
    case QuestionKind::kDoing: return "doing";
  }
  return "doing";
}

Result<Question> ParseQuestion(const std::string& text, const std::string& field) {
  const std::vector<std::string> words = Tokenize(text);
  if (words.empty())
    return InvalidArgumentError("the " + field + " has no words").WithDetail("field", field).WithDetail("words", "");
  Question q;
  std::vector<std::string> unknown;
  const std::string& first = words[0];
  if (first == "where") {
    q.kind = QuestionKind::kWhere;
    for (std::size_t i = 1; i < words.size();) {
      if (!q.object) {
        if (std::optional<ObjectPhrase> o = ReadObject(words, i)) {
          q.object = std::move(*o);
          continue;
        }
      }
      if (!IsBeForm(words[i]) && !IsDeterminer(words[i]) && words[i] != "now") unknown.push_back(words[i]);
      ++i;
    }
    if (!unknown.empty()) return Unparsed("the words", unknown, field);
    if (!q.object) return Unparsed("the question", words, field);
    return q;
  }
  if (first != "what" && first != "which" && first != "who") return Unparsed("the question", words, field);
  bool doing = false, being = false, trailing_with = false, used = false;
  std::optional<std::string> verb;
  for (std::size_t i = 1; i < words.size(); ++i) {
    const std::string& w = words[i];
    if (w == "doing" || w == "happening" || w == "do" || w == "does") {
      doing = true;
    } else if (const auto agent = AgentOf(w)) {
      q.agent = *agent;
    } else if (w == "being") {
      being = true;
    } else if (w == "used" || w == "use") {
      used = true;
    } else if (w == "with" || w == "using") {
      trailing_with = i + 1 == words.size();
      if (!trailing_with) unknown.push_back(w);
    } else if (const auto action = ActionOfVerb(w); action && !verb) {
      verb = w;
      q.action = *action;
    } else if (w == "anchor" || w == "anchors" || w == "object" || w == "objects" || w == "thing" ||
               w == "things" || w == "one" || w == "item" || w == "to" || IsBeForm(w) || IsDeterminer(w) ||
               w == "now" || w == "currently" || w == "right") {
      // the question's frame: "which anchor is ...", "what is the ..."
    } else {
      unknown.push_back(w);
    }
  }
  if (!unknown.empty()) return Unparsed("the words", unknown, field);
  if (doing && !verb) {
    q.kind = QuestionKind::kDoing;
    return q;
  }
  if (!verb) return Unparsed("the question", words, field);
  if (!q.agent.empty()) return Unparsed("the words", {q.agent}, field);
  // "what is stirring", "what stirs", "what is used to stir", "what is being
  // stirred with": the actor; "what is being stirred", "which anchor is
  // stirred": what is acted on (a passive: "being", or a participle).
  const bool acts = used || trailing_with || !(being || IsParticiple(*verb));
  q.kind = acts ? QuestionKind::kWhichActs : QuestionKind::kWhichIsActedOn;
  return q;
}

}  // namespace anchoring::language
