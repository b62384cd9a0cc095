#include "anchoring/core/percept.h"

namespace anchoring {

const std::string& Percept::top_category() const {
  static const std::string kUnknown = "unknown";
  return categories.empty() ? kUnknown : categories.front().category;
}

}  // namespace anchoring
