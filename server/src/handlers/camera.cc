// GET /api/v1/camera.jpg: the last frame's colour image (the dashboard's
// camera view is streamed; this is the same image for curl and scripts).
#include "camera_jpeg.h"
#include "handlers/handlers.h"
#include <cstdio>

#include "json_codec.h"

namespace anchoring::server {

Result<Reply> GetCameraJpeg(const ApiRequest& request, const pipeline::Engine& engine, CameraJpeg& jpeg) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {}));
  const std::shared_ptr<const pipeline::CameraView> view = engine.camera();
  if (!view) return UnavailableError("no frame has arrived yet (source: " + engine.status().source + ")");
  ANCHORING_ASSIGN_OR_RETURN(std::shared_ptr<const std::string> bytes, jpeg.Encode(*view));
  char stamp[32];
  std::snprintf(stamp, sizeof stamp, "%.6f", ToSeconds(view->stamp));
  Reply reply;
  reply.text = *bytes;
  reply.content_type = "image/jpeg";
  reply.headers = {{"Cache-Control", "no-store"},
                   {"X-Anchord-Frame", std::to_string(view->frame)},
                   {"X-Anchord-Stamp", stamp}};
  return reply;
}

}  // namespace anchoring::server
