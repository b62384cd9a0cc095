// The API's handlers: each is one line of glue over the Engine's queries and
// json_codec (userver style); none touches a socket.
#ifndef ANCHORING_SERVER_SRC_HANDLERS_HANDLERS_H_
#define ANCHORING_SERVER_SRC_HANDLERS_HANDLERS_H_

#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

#include "anchoring/pipeline/engine.h"
#include "anchoring/server/server.h"
#include "camera_jpeg.h"
#include "metrics.h"
#include "router.h"

namespace anchoring::server {

/// GET /api/v1/health
Result<nlohmann::json> GetHealth(const ApiRequest& request, const pipeline::Engine& engine, const std::string& version);

/// GET /api/v1/anchors (?category=, ?state=active|lost, ?at=TIME for the past)
Result<nlohmann::json> ListAnchors(const ApiRequest& request, const pipeline::Engine& engine);
/// The body of GET /api/v1/anchors without parameters (what dashboards
/// poll), serialised once per anchor snapshot (a new one after each frame)
/// and shared by the requests until the next. Thread-safe.
class LiveAnchorsCache {
 public:
  std::shared_ptr<const std::string> Body(const pipeline::Engine& engine);

 private:
  std::mutex mutex_;  // guards the pair; the serialisation runs outside it
  std::shared_ptr<const anchors::AnchorSet> snapshot_;
  std::shared_ptr<const std::string> body_;
};
/// ListAnchors, answering from `cache` when the request has no parameters.
Result<Reply> ListAnchorsCached(const ApiRequest& request, const pipeline::Engine& engine, LiveAnchorsCache& cache);
/// GET /api/v1/anchors/{anchor_id}
Result<nlohmann::json> GetAnchor(const ApiRequest& request, const pipeline::Engine& engine);
/// GET /api/v1/anchors/{anchor_id}/history (?from=&to=&limit=)
Result<nlohmann::json> GetAnchorHistory(const ApiRequest& request, const pipeline::Engine& engine);
/// GET /api/v1/events (?from=&to=&limit=&anchor_id=&kind=)
Result<nlohmann::json> ListEvents(const ApiRequest& request, const pipeline::Engine& engine);

/// GET /api/v1/actions (?anchor_id= keeps the actions that anchor takes part in)
Result<nlohmann::json> ListActions(const ApiRequest& request, const pipeline::Engine& engine);

/// GET /api/v1/affordances?concept=wooden_spoon&action=stir (upstream, cache or offline base;
/// X-Anchord-Source and "source" say which)
Result<Reply> GetAffordance(const ApiRequest& request, const pipeline::Engine& engine);
/// GET /api/v1/conceptnet/query?start=&end=&rel=&node=&other=&limit= and
/// /api/v1/conceptnet/c/{language}/{term}: ConceptNet's own answers (X-Anchord-Source).
Result<Reply> ConceptNetQuery(const ApiRequest& request, const pipeline::Engine& engine);
Result<Reply> ConceptNetNode(const ApiRequest& request, const pipeline::Engine& engine);
/// GET /api/v1/conceptnet/relatedness?node1=&node2= (upstream's, measure "conceptnet"; else the
/// offline graph's, measure "graph")
Result<Reply> ConceptNetRelatedness(const ApiRequest& request, const pipeline::Engine& engine);
/// GET /api/v1/conceptnet/uri?language=en&text=Wooden Spoon -> {"@id": "/c/en/wooden_spoon"}
Result<Reply> ConceptNetUri(const ApiRequest& request, const pipeline::Engine& engine);

/// GET /api/v1/query?action=stir[&role=mover|partner|tool|patient][&at=TIME]
Result<nlohmann::json> GetQuery(const ApiRequest& request, const pipeline::Engine& engine);
/// POST /api/v1/ask {"question": "which anchor is being stirred?"}
Result<nlohmann::json> PostAsk(const ApiRequest& request, const pipeline::Engine& engine);
/// POST /api/v1/sentences {"text", "from", "to"}: 201 with the stored episode
Result<Reply> PostSentence(const ApiRequest& request, pipeline::Engine& engine);

/// POST /api/v1/models/train {"kind", "signals", "builtin_data", "labelled", "activate", "max_epochs"}
/// (all optional): 202 with the job and a Location header; 409 while a job runs.
Result<Reply> StartTraining(const ApiRequest& request, pipeline::Engine& engine);
/// GET /api/v1/models: the model recognising now ("active") and the model files.
Result<nlohmann::json> ListModels(const ApiRequest& request, const pipeline::Engine& engine);
/// GET /api/v1/jobs and /api/v1/jobs/{job_id}: training jobs with their progress.
Result<nlohmann::json> ListJobs(const ApiRequest& request, const pipeline::Engine& engine);
Result<nlohmann::json> GetJob(const ApiRequest& request, const pipeline::Engine& engine);
/// GET /api/v1/episodes (?action=, ?limit=) and /api/v1/episodes/{episode_id}
Result<nlohmann::json> ListEpisodes(const ApiRequest& request, const pipeline::Engine& engine);
Result<nlohmann::json> GetEpisode(const ApiRequest& request, const pipeline::Engine& engine);
/// GET /metrics: Prometheus text format 0.0.4 (engine status + server counters).
Result<Reply> GetMetrics(const ApiRequest& request, const pipeline::Engine& engine, const Metrics& metrics);
/// The page itself, a pure function of the two.
std::string MetricsText(const pipeline::EngineStatus& status, const MetricsSnapshot& metrics);
/// GET /api/v1/stream without an upgrade: 400 FAILED_PRECONDITION naming the Upgrade header.
Result<nlohmann::json> GetStreamWithoutUpgrade(const ApiRequest& request);
/// GET /api/v1/camera.jpg: the last frame's image (image/jpeg; X-Anchord-Frame, X-Anchord-Stamp);
/// 503 before the first frame and for sources without pixels.
Result<Reply> GetCameraJpeg(const ApiRequest& request, const pipeline::Engine& engine, CameraJpeg& jpeg);
/// GET /api/v1/openapi.json: the OpenAPI 3.1 document of this API.
Result<nlohmann::json> GetOpenApi(const ApiRequest& request);
/// schema/api/openapi.json's text, embedded at build time (generated openapi_document.cc).
const std::string& OpenApiDocument();

/// Registers every route of the API on `router`.
void AddRoutes(Router& router, pipeline::Engine& engine, const ServerOptions& options);
/// Registers /metrics, the stream's plain-HTTP answer and the camera image
/// (they share the server's metrics and JPEG cache with the stream), and the
/// dashboard's static files from `web_root` (static_files.h) when it is set.
void AddServiceRoutes(Router& router, const pipeline::Engine& engine, const Metrics& metrics, CameraJpeg& jpeg,
                      const std::string& web_root);

}  // namespace anchoring::server

#endif  // ANCHORING_SERVER_SRC_HANDLERS_HANDLERS_H_
