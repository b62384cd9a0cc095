// Private helpers shared by the recorded sources.
#ifndef ANCHORING_SENSOR_SRC_FILE_NAMES_H_
#define ANCHORING_SENSOR_SRC_FILE_NAMES_H_

#include <filesystem>
#include <string>
#include <vector>

#include "anchoring/core/status.h"

namespace anchoring::sensor {

/// Regular files in `dir` whose names end with `suffix`, sorted by name.
/// kNotFound when dir is not a directory.
Result<std::vector<std::filesystem::path>> FilesEndingWith(const std::filesystem::path& dir,
                                                           const std::string& suffix);

}  // namespace anchoring::sensor

#endif  // ANCHORING_SENSOR_SRC_FILE_NAMES_H_
