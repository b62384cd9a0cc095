#include "camera_jpeg.h"

#include "anchoring/sensor/image_codec.h"

namespace anchoring::server {

Result<std::shared_ptr<const std::string>> CameraJpeg::Encode(const pipeline::CameraView& view) {
  if (view.pixels.empty())
    return UnavailableError("the source gives no image (" + std::to_string(view.width) + "x" +
                            std::to_string(view.height) + " frames without pixels, such as external detections)");
  {
    std::lock_guard lock(mutex_);
    if (jpeg_ && frame_ == view.frame) return jpeg_;
  }
  ANCHORING_ASSIGN_OR_RETURN(std::string bytes,
                             sensor::EncodeJpeg(view.width, view.height, view.pixels, kCameraJpegQuality));
  auto jpeg = std::make_shared<const std::string>(std::move(bytes));
  std::lock_guard lock(mutex_);
  if (view.frame >= frame_) {
    frame_ = view.frame;
    jpeg_ = jpeg;
  }
  return jpeg;
}

}  // namespace anchoring::server
