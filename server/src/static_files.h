// The dashboard's static files (web/), served from a doc_root folder as
// Beast's http_server examples do: GET / is index.html, GET /app.js is
// doc_root/app.js. Requests that no API route matches come here
// (Router::SetFallback), so /api/... keeps its JSON 404s.
//
// What is served: regular files under doc_root only. A path with a segment
// that starts with '.' (dotfiles; ".." never reaches here, ParseTarget
// refuses it) before or after its symlinks are resolved, a backslash, or
// that leaves doc_root through a symlink is 404, as is a directory (no
// listings), a FIFO or device, or a file over 4 MB. The media type
// comes from the extension; an unknown one is application/octet-stream.
// Responses carry Cache-Control: no-cache (the browser revalidates, so a
// new build shows at once), X-Content-Type-Options: nosniff and a
// Content-Security-Policy that allows this origin only (no CDN can load).
// Pure function of the request and the folder's contents; thread-safe.
#ifndef ANCHORING_SERVER_SRC_STATIC_FILES_H_
#define ANCHORING_SERVER_SRC_STATIC_FILES_H_

#include <string>
#include <string_view>

#include "router.h"

namespace anchoring::server {

/// The media type of a file name, by its extension ("index.html" -> "text/html; charset=utf-8").
std::string MediaTypeOf(std::string_view file_name);

/// GET `request.path` from `doc_root`: the file, or kNotFound naming "path".
Result<Reply> ServeStaticFile(const ApiRequest& request, const std::string& doc_root);

}  // namespace anchoring::server

#endif  // ANCHORING_SERVER_SRC_STATIC_FILES_H_
