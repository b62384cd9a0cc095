#include "handlers/handlers.h"
#include "json_codec.h"

namespace anchoring::server {

Result<nlohmann::json> GetHealth(const ApiRequest& request, const pipeline::Engine& engine, const std::string& version) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {}));
  nlohmann::json body = HealthJson(engine.status(), version, SystemClock().Now());
  if (const std::optional<affordance::ConceptNetHealth> cn = engine.ConceptNetHealth()) {
    body["conceptnet"] = {{"offline", cn->offline},
                          {"upstream", cn->offline ? nlohmann::json() : nlohmann::json(cn->upstream)},
                          {"breaker", affordance::BreakerStateName(cn->client.breaker)},
                          {"cache_hits", cn->cache_hits},
                          {"cache_misses", cn->cache_misses},
                          {"stale_served", cn->stale_served},
                          {"offline_answers", cn->offline_answers},
                          {"upstream_requests", cn->client.requests},
                          {"upstream_failures", cn->client.failures},
                          {"fast_failures", cn->client.fast_failures},
                          {"queue_dropped", cn->dropped}};
  }
  return body;
}

}  // namespace anchoring::server
