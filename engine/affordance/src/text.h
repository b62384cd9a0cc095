// Private text helpers shared by the knowledge base, the scoring and the
// ConceptNet client: URI segments, labels, words.
#ifndef ANCHORING_AFFORDANCE_SRC_TEXT_H_
#define ANCHORING_AFFORDANCE_SRC_TEXT_H_

#include <algorithm>
#include <cctype>
#include <string>
#include <vector>

#include "anchoring/affordance/knowledge_base.h"

namespace anchoring::affordance::internal {

inline std::vector<std::string> Split(const std::string& path, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : path) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

// "/c/en/spoon/n/wn" -> "/c/en/spoon"; anything else is returned as is.
inline std::string Concept(const std::string& uri) {
  const std::vector<std::string> parts = Split(uri, '/');  // "", "c", "en", "spoon", ...
  if (parts.size() >= 4 && parts[0].empty() && parts[1] == "c") return "/c/" + parts[2] + "/" + parts[3];
  return uri;
}
inline bool English(const std::string& uri) { return uri.rfind("/c/en/", 0) == 0; }
inline std::string TermLabel(const std::string& uri) {
  const std::vector<std::string> parts = Split(uri, '/');
  std::string term = parts.size() >= 4 ? parts[3] : uri;
  std::replace(term.begin(), term.end(), '_', ' ');
  return term;
}

// The words of a label, lower-case letters only.
inline std::vector<std::string> Words(const std::string& text) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : text) {
    if (std::isalpha(static_cast<unsigned char>(c))) {
      cur += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    } else if (!cur.empty()) {
      out.push_back(cur);
      cur.clear();
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

inline bool NamesAction(const std::string& label, const std::string& stem) {
  for (const std::string& w : Words(label))
    if (Stem(w) == stem) return true;
  return false;
}

}  // namespace anchoring::affordance::internal

#endif  // ANCHORING_AFFORDANCE_SRC_TEXT_H_
