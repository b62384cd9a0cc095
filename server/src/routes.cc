// Every route of the API, in one table.
#include "handlers/handlers.h"
#include "static_files.h"

namespace anchoring::server {

void AddRoutes(Router& router, pipeline::Engine& engine, const ServerOptions& options) {
  router.Add("GET", "/api/v1/health",
             [&engine, version = options.version](const ApiRequest& r) { return GetHealth(r, engine, version); });
  router.AddWithHeaders("GET", "/api/v1/anchors", [&engine, cache = std::make_shared<LiveAnchorsCache>()](
                                                      const ApiRequest& r) { return ListAnchorsCached(r, engine, *cache); });
  router.Add("GET", "/api/v1/anchors/{anchor_id}", [&engine](const ApiRequest& r) { return GetAnchor(r, engine); });
  router.Add("GET", "/api/v1/anchors/{anchor_id}/history",
             [&engine](const ApiRequest& r) { return GetAnchorHistory(r, engine); });
  router.Add("GET", "/api/v1/events", [&engine](const ApiRequest& r) { return ListEvents(r, engine); });
  router.Add("GET", "/api/v1/actions", [&engine](const ApiRequest& r) { return ListActions(r, engine); });
  router.AddWithHeaders("GET", "/api/v1/affordances", [&engine](const ApiRequest& r) { return GetAffordance(r, engine); });
  router.AddWithHeaders("GET", "/api/v1/conceptnet/query",
                        [&engine](const ApiRequest& r) { return ConceptNetQuery(r, engine); });
  router.AddWithHeaders("GET", "/api/v1/conceptnet/relatedness",
                        [&engine](const ApiRequest& r) { return ConceptNetRelatedness(r, engine); });
  router.AddWithHeaders("GET", "/api/v1/conceptnet/uri", [&engine](const ApiRequest& r) { return ConceptNetUri(r, engine); });
  router.AddWithHeaders("GET", "/api/v1/conceptnet/c/{language}/{term}",
                        [&engine](const ApiRequest& r) { return ConceptNetNode(r, engine); });
  router.Add("GET", "/api/v1/query", [&engine](const ApiRequest& r) { return GetQuery(r, engine); });
  router.Add("POST", "/api/v1/ask", [&engine](const ApiRequest& r) { return PostAsk(r, engine); });
  router.AddWithHeaders("POST", "/api/v1/sentences", [&engine](const ApiRequest& r) { return PostSentence(r, engine); });
  router.Add("GET", "/api/v1/episodes", [&engine](const ApiRequest& r) { return ListEpisodes(r, engine); });
  router.Add("GET", "/api/v1/episodes/{episode_id}", [&engine](const ApiRequest& r) { return GetEpisode(r, engine); });
  router.AddWithHeaders("POST", "/api/v1/models/train", [&engine](const ApiRequest& r) { return StartTraining(r, engine); });
  router.Add("GET", "/api/v1/models", [&engine](const ApiRequest& r) { return ListModels(r, engine); });
  router.Add("GET", "/api/v1/jobs", [&engine](const ApiRequest& r) { return ListJobs(r, engine); });
  router.Add("GET", "/api/v1/jobs/{job_id}", [&engine](const ApiRequest& r) { return GetJob(r, engine); });
  router.Add("GET", "/api/v1/openapi.json", [](const ApiRequest& r) { return GetOpenApi(r); });
}

void AddServiceRoutes(Router& router, const pipeline::Engine& engine, const Metrics& metrics, CameraJpeg& jpeg,
                      const std::string& web_root) {
  router.AddWithHeaders("GET", "/metrics",
                        [&engine, &metrics](const ApiRequest& r) { return GetMetrics(r, engine, metrics); });
  router.Add("GET", "/api/v1/stream", [](const ApiRequest& r) { return GetStreamWithoutUpgrade(r); });
  router.AddWithHeaders("GET", "/api/v1/camera.jpg",
                        [&engine, &jpeg](const ApiRequest& r) { return GetCameraJpeg(r, engine, jpeg); });
  if (!web_root.empty())
    router.SetFallback([web_root](const ApiRequest& r) { return ServeStaticFile(r, web_root); });
}

}  // namespace anchoring::server
