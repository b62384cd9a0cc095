// The lexicon's word classes, private to the parsers (parser.h lists them).
// Immutable tables built once; thread-safe.
#ifndef ANCHORING_LANGUAGE_SRC_LEXICON_H_
#define ANCHORING_LANGUAGE_SRC_LEXICON_H_

#include <optional>
#include <string>

#include "anchoring/language/parser.h"

namespace anchoring::language {

/// Subjects, auxiliaries, determiners, adverbs and conjunctions that a
/// sentence may contain around its verb and nouns; they carry no meaning here.
bool IsFiller(const std::string& word);
/// Determiners and possessives, dropped at the start of a noun phrase.
bool IsDeterminer(const std::string& word);
/// Adjectives of colour, size and state, dropped inside a noun phrase.
bool IsAdjective(const std::string& word);
/// Mass nouns that name no anchor (water, milk, ...), singular.
bool IsSubstance(const std::string& word);
/// The role a preposition gives the phrase after it: with -> tool, ...
std::optional<Role> RoleOfPreposition(const std::string& word);
/// Agents a question may ask about: "person", "robot" (and synonyms mapped to them).
std::optional<std::string> AgentOf(const std::string& word);

}  // namespace anchoring::language

#endif  // ANCHORING_LANGUAGE_SRC_LEXICON_H_
