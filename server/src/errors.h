// The one mapping from Status to HTTP, and the one JSON error shape
// (../shared/STYLE.md §6): {"error": {code, status, message, details, request_id}}.
#ifndef ANCHORING_SERVER_SRC_ERRORS_H_
#define ANCHORING_SERVER_SRC_ERRORS_H_

#include <nlohmann/json.hpp>
#include <string>

#include "anchoring/core/status.h"

namespace anchoring::server {

/// google.rpc.Code's HTTP mapping, with 413 for a body over the limit
/// (kResourceExhausted with detail "limit") and 415 for a body that is not
/// JSON by its Content-Type (kInvalidArgument with detail "content_type").
int HttpStatusFor(const Status& status);

/// The error body for a failed Status.
nlohmann::json ErrorJson(const Status& status, const std::string& request_id);

/// The body for a wrong method on a known route (status METHOD_NOT_ALLOWED).
nlohmann::json MethodNotAllowedJson(const std::string& method, const std::string& path, const std::string& allow,
                                    const std::string& request_id);

}  // namespace anchoring::server

#endif  // ANCHORING_SERVER_SRC_ERRORS_H_
