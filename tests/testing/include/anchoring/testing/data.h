// Where the tests find ../shared/data, the real recordings nobody here made.
#ifndef ANCHORING_TESTING_DATA_H_
#define ANCHORING_TESTING_DATA_H_

#include <filesystem>
#include <optional>
#include <string>

namespace anchoring::testing {

/// $ANCHORING_SHARED_DATA, else the folder configured at build time
/// (../shared/data beside the checkout); nullopt when it does not exist.
std::optional<std::filesystem::path> SharedDataDir();

}  // namespace anchoring::testing

/// Puts the path of `relative` (inside ../shared/data) in `var`, or skips the
/// test with a clear message when it is absent.
#define ANCHORING_SHARED_DATA_OR_SKIP(var, relative)                                                 \
  std::filesystem::path var;                                                                        \
  do {                                                                                              \
    auto anchoring_root_ = ::anchoring::testing::SharedDataDir();                                   \
    if (!anchoring_root_ || !std::filesystem::exists(*anchoring_root_ / (relative)))                \
      GTEST_SKIP() << "shared data '" << (relative) << "' is absent (../shared/data); skipping";    \
    var = *anchoring_root_ / (relative);                                                            \
  } while (0)

#endif  // ANCHORING_TESTING_DATA_H_
