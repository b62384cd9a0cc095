#include "static_files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <filesystem>

namespace anchoring::server {

namespace fs = std::filesystem;

namespace {

constexpr std::uintmax_t kMaxFileBytes = 4u << 20;

// Same origin only: the dashboard's own scripts, styles, images (data: and
// blob: for the camera view) and its own API and stream.
constexpr const char* kContentSecurityPolicy =
    "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data: blob:; connect-src 'self'; "
    "object-src 'none'; base-uri 'none'; form-action 'self'; frame-ancestors 'none'";

Status NotFound(const std::string& path, const std::string& why) {
  return NotFoundError("no file for " + path + (why.empty() ? "" : ": " + why)).WithDetail("path", path);
}

}  // namespace

std::string MediaTypeOf(std::string_view name) {
  const auto dot = name.rfind('.');
  std::string ext(dot == std::string_view::npos ? std::string_view() : name.substr(dot + 1));
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == "html" || ext == "htm") return "text/html; charset=utf-8";
  if (ext == "js" || ext == "mjs") return "text/javascript; charset=utf-8";
  if (ext == "css") return "text/css; charset=utf-8";
  if (ext == "json" || ext == "map") return "application/json";
  if (ext == "svg") return "image/svg+xml";
  if (ext == "png") return "image/png";
  if (ext == "jpg" || ext == "jpeg") return "image/jpeg";
  if (ext == "ico") return "image/vnd.microsoft.icon";
  if (ext == "webmanifest") return "application/manifest+json";
  if (ext == "txt" || ext == "md") return "text/plain; charset=utf-8";
  return "application/octet-stream";
}

Result<Reply> ServeStaticFile(const ApiRequest& request, const std::string& doc_root) {
  const std::string& path = request.path;
  std::string relative = path == "/" ? "index.html" : path.substr(1);
  if (!relative.empty() && relative.back() == '/') relative += "index.html";
  // ParseTarget has refused "..", NUL and bad UTF-8 already; dotfiles and
  // backslashes are refused here.
  if (path.empty() || path.front() != '/' || relative.find('\\') != std::string::npos) return NotFound(path, "");
  for (std::size_t start = 0; start <= relative.size();) {
    const std::size_t end = std::min(relative.find('/', start), relative.size());
    if (end == start || relative[start] == '.') return NotFound(path, "");
    start = end + 1;
  }
  std::error_code ec;
  const fs::path root = fs::canonical(doc_root, ec);
  if (ec) return NotFound(path, "the dashboard's folder " + doc_root + " is missing (anchord serve --web-root DIR)");
  const fs::path file = fs::canonical(root / relative, ec);
  if (ec) return NotFound(path, "");
  // Inside the root after symlinks (root is a prefix of file, component-wise),
  // and no dotfile there either: a symlink named x.txt may point at .env.
  const auto [r, f] = std::mismatch(root.begin(), root.end(), file.begin(), file.end());
  if (r != root.end() || f == file.end()) return NotFound(path, "");
  for (auto part = f; part != file.end(); ++part)
    if (part->native().empty() || part->native().front() == '.') return NotFound(path, "");
  // Opened without blocking (a FIFO must not hold an I/O thread), then
  // checked on the open descriptor, so nothing can be swapped in between;
  // exactly the size fstat gave is read.
  const int fd = ::open(file.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) return NotFound(path, "");
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || st.st_size < 0 ||
      static_cast<std::uintmax_t>(st.st_size) > kMaxFileBytes)
    return NotFound(path, "");
  std::string bytes(static_cast<std::size_t>(st.st_size), '\0');
  std::size_t got = 0;
  while (got < bytes.size()) {
    const ssize_t n = ::read(fd, bytes.data() + got, bytes.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return NotFound(path, "");
    got += static_cast<std::size_t>(n);
  }
  Reply reply;
  reply.text = std::move(bytes);
  reply.content_type = MediaTypeOf(file.filename().string());
  reply.headers = {{"Cache-Control", "no-cache"},
                   {"X-Content-Type-Options", "nosniff"},
                   {"Content-Security-Policy", kContentSecurityPolicy}};
  return reply;
}

}  // namespace anchoring::server
