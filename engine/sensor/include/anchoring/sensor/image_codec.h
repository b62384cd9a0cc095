// Image encoding for the frames' colour images (the dashboard's camera view,
// GET /api/v1/camera.jpg). OpenCV stays in the .cc. Pure functions; thread-safe.
#ifndef ANCHORING_SENSOR_IMAGE_CODEC_H_
#define ANCHORING_SENSOR_IMAGE_CODEC_H_

#include <string>
#include <vector>

#include "anchoring/core/frame.h"
#include "anchoring/core/status.h"

namespace anchoring::sensor {

/// A width x height row-major RGB image as baseline JPEG bytes at `quality`
/// (1-100). kInvalidArgument when the sizes do not match or are not positive.
Result<std::string> EncodeJpeg(int width, int height, const std::vector<Rgb8>& pixels, int quality = 80);

}  // namespace anchoring::sensor

#endif  // ANCHORING_SENSOR_IMAGE_CODEC_H_
