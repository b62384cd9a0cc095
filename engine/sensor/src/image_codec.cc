#include "anchoring/sensor/image_codec.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace anchoring::sensor {

Result<std::string> EncodeJpeg(int width, int height, const std::vector<Rgb8>& pixels, int quality) {
  if (width <= 0 || height <= 0 || pixels.size() != static_cast<std::size_t>(width) * height)
    return InvalidArgumentError("an image of " + std::to_string(width) + "x" + std::to_string(height) + " needs " +
                                std::to_string(static_cast<long long>(width) * height) + " pixels, not " +
                                std::to_string(pixels.size()));
  if (quality < 1 || quality > 100) return InvalidArgumentError("JPEG quality must be 1-100");
  static_assert(sizeof(Rgb8) == 3, "Rgb8 must be packed r, g, b");
  // OpenCV's encoders take BGR; the frame is RGB.
  const cv::Mat rgb(height, width, CV_8UC3, const_cast<Rgb8*>(pixels.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".jpg", bgr, bytes, {cv::IMWRITE_JPEG_QUALITY, quality}))
    return InternalError("OpenCV could not encode the JPEG");
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace anchoring::sensor
