// GET /api/v1/openapi.json: schema/api/openapi.json, compiled into the binary
// by server/CMakeLists.txt (as history embeds schema/sql), so the installed
// daemon needs no source tree.
#include "handlers/handlers.h"
#include "json_codec.h"

namespace anchoring::server {

Result<nlohmann::json> GetOpenApi(const ApiRequest& request) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {}));
  // Parsed once (thread-safe static initialisation); the build checks it is JSON.
  static const nlohmann::json kDocument = nlohmann::json::parse(OpenApiDocument());
  return kDocument;
}

}  // namespace anchoring::server
