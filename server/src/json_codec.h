// The only place JSON meets engine types (to JSON, and request checks).
// Field names are the glossary's, spelled as in SQL and C++ (README.md).
#ifndef ANCHORING_SERVER_SRC_JSON_CODEC_H_
#define ANCHORING_SERVER_SRC_JSON_CODEC_H_

#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>

#include "anchoring/pipeline/engine.h"
#include "router.h"

namespace anchoring::server {

/// The /health body.
nlohmann::json HealthJson(const pipeline::EngineStatus& status, const std::string& version, Time now);

/// kInvalidArgument naming the first query parameter not in `allowed`.
Status RejectQuery(const ApiRequest& request, std::initializer_list<const char*> allowed);

}  // namespace anchoring::server

#endif  // ANCHORING_SERVER_SRC_JSON_CODEC_H_
