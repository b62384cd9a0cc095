// What every session shares: the routes, the options, the request counter,
// the metrics and the stream's EventHub. Immutable after Server::Start() but
// for the atomic counter and the metrics (thread-safe themselves).
#ifndef ANCHORING_SERVER_SRC_SHARED_STATE_H_
#define ANCHORING_SERVER_SRC_SHARED_STATE_H_

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include <memory>

#include "anchoring/server/server.h"
#include "camera_jpeg.h"
#include "metrics.h"
#include "router.h"
#include "security.h"

namespace anchoring::server {

class EventHub;

struct SharedState {
  ServerOptions options;
  Router router;
  std::uint64_t id_seed = 0;
  std::atomic<std::uint64_t> requests{0};
  Metrics metrics;
  std::shared_ptr<EventHub> hub;  // the stream's fan-out
  CameraJpeg camera_jpeg;         // shared by the hub's camera messages and GET /api/v1/camera.jpg
  std::unique_ptr<RateLimiter> rate_limiter;  // null when options.rate_limit is 0; thread-safe

  /// A fresh 8-hex-digit request id, for the error body and the log.
  std::string NextRequestId();
};

}  // namespace anchoring::server

#endif  // ANCHORING_SERVER_SRC_SHARED_STATE_H_
