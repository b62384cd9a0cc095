// The camera view's JPEG (the dashboard's camera image): encoded at most
// once per frame, shared by GET /api/v1/camera.jpg and the stream's camera
// messages. Thread-safe.
#ifndef ANCHORING_SERVER_SRC_CAMERA_JPEG_H_
#define ANCHORING_SERVER_SRC_CAMERA_JPEG_H_

#include <memory>
#include <mutex>
#include <string>

#include "anchoring/pipeline/engine.h"

namespace anchoring::server {

inline constexpr int kCameraJpegQuality = 75;

class CameraJpeg {
 public:
  /// `view`'s image as JPEG, from the cache when it is the frame encoded
  /// last. kUnavailable when the view has no pixels (a detections source).
  Result<std::shared_ptr<const std::string>> Encode(const pipeline::CameraView& view);

 private:
  std::mutex mutex_;  // guards the pair; the encoding runs outside it
  std::uint64_t frame_ = 0;
  std::shared_ptr<const std::string> jpeg_;
};

}  // namespace anchoring::server

#endif  // ANCHORING_SERVER_SRC_CAMERA_JPEG_H_
