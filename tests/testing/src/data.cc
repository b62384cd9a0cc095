#include "anchoring/testing/data.h"

#include <cstdlib>

namespace anchoring::testing {

std::optional<std::filesystem::path> SharedDataDir() {
  std::filesystem::path dir = ANCHORING_SHARED_DATA_DIR;
  if (const char* env = std::getenv("ANCHORING_SHARED_DATA"); env && *env) dir = env;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return std::nullopt;
  return std::filesystem::canonical(dir, ec);
}

}  // namespace anchoring::testing
