#include "security.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <vector>

namespace anchoring::server {

namespace {

std::string Lower(std::string_view text) {
  std::string out(text);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string_view Trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  return text;
}

// Validates without building a DOM: keeps, per open object, the keys seen so
// far (duplicates are an error: RFC 8259 leaves them undefined and nlohmann
// would silently keep the last), and the depth.
class StrictSax final : public nlohmann::json_sax<nlohmann::json> {
 public:
  std::string error;
  bool null() override { return true; }
  bool boolean(bool) override { return true; }
  bool number_integer(number_integer_t) override { return true; }
  bool number_unsigned(number_unsigned_t) override { return true; }
  bool number_float(number_float_t value, const string_t&) override {
    if (std::isfinite(value)) return true;
    error = "a number is out of range";
    return false;
  }
  bool string(string_t&) override { return true; }
  bool binary(binary_t&) override { return true; }
  bool start_object(std::size_t) override {
    keys_.emplace_back();
    return Deeper();
  }
  bool key(string_t& key) override {
    if (keys_.back().insert(key).second) return true;
    std::size_t cut = std::min<std::size_t>(key.size(), 64);
    while (cut > 0 && cut < key.size() && (static_cast<unsigned char>(key[cut]) & 0xC0) == 0x80) --cut;  // whole characters
    error = "the key '" + key.substr(0, cut) + "' is given twice";
    return false;
  }
  bool end_object() override {
    keys_.pop_back();
    --depth_;
    return true;
  }
  bool start_array(std::size_t) override {
    keys_.emplace_back();
    return Deeper();
  }
  bool end_array() override {
    keys_.pop_back();
    --depth_;
    return true;
  }
  bool parse_error(std::size_t position, const std::string&, const nlohmann::detail::exception&) override {
    error = "syntax error at byte " + std::to_string(position > 0 ? position - 1 : 0);
    return false;
  }

 private:
  bool Deeper() {
    if (++depth_ <= kMaxJsonDepth) return true;
    error = "nesting is deeper than " + std::to_string(kMaxJsonDepth);
    return false;
  }
  int depth_ = 0;
  std::vector<std::set<std::string>> keys_;
};

}  // namespace

bool IsWriteMethod(std::string_view method) {
  return method == "POST" || method == "PUT" || method == "PATCH" || method == "DELETE";
}

bool ConstantTimeEquals(std::string_view given, std::string_view expected) {
  // Every byte of `expected` is compared against something, whatever `given`
  // is; volatile keeps the compiler from ending the loop early.
  volatile unsigned char diff = given.size() == expected.size() ? 0 : 1;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const unsigned char g = i < given.size() ? static_cast<unsigned char>(given[i]) : 0;
    diff = diff | (g ^ static_cast<unsigned char>(expected[i]));
  }
  return diff == 0;
}

Status CheckBearer(std::string_view authorization, const std::string& token) {
  if (token.empty()) return OkStatus();
  authorization = Trim(authorization);
  if (authorization.empty())
    return UnauthenticatedError("this request changes the daemon's state and needs 'Authorization: Bearer TOKEN'")
        .WithDetail("field", "Authorization");
  const std::size_t space = authorization.find(' ');
  if (space == std::string_view::npos || Lower(authorization.substr(0, space)) != "bearer")
    return UnauthenticatedError("the Authorization header is not a bearer token ('Bearer TOKEN')")
        .WithDetail("field", "Authorization");
  if (!ConstantTimeEquals(Trim(authorization.substr(space + 1)), token))
    return PermissionDeniedError("the bearer token is not the daemon's token").WithDetail("field", "Authorization");
  return OkStatus();
}

Status CheckTokenSyntax(const std::string& token) {
  if (token.empty()) return OkStatus();
  bool printable = true;
  for (char c : token) printable &= c > 0x20 && c < 0x7f;
  if (token.size() < 16 || token.size() > 256 || !printable)
    return InvalidArgumentError("the token must be 16 to 256 printable ASCII characters without spaces (got " +
                                std::to_string(token.size()) + " characters)")
        .WithDetail("field", "token");
  return OkStatus();
}

std::optional<std::size_t> FirstInvalidUtf8(std::string_view text) {
  const auto* s = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  std::size_t i = 0;
  while (i < n) {
    const unsigned char c = s[i];
    if (c < 0x80) {
      ++i;
      continue;
    }
    std::size_t length;
    unsigned char low = 0x80, high = 0xBF;  // the allowed range of the second byte
    if (c >= 0xC2 && c <= 0xDF) {
      length = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      length = 3;
      if (c == 0xE0) low = 0xA0;   // overlong
      if (c == 0xED) high = 0x9F;  // surrogates U+D800..DFFF
    } else if (c >= 0xF0 && c <= 0xF4) {
      length = 4;
      if (c == 0xF0) low = 0x90;   // overlong
      if (c == 0xF4) high = 0x8F;  // above U+10FFFF
    } else {
      return i;  // a continuation byte, an overlong C0/C1 lead, or F5..FF
    }
    if (i + length > n) return i;
    if (s[i + 1] < low || s[i + 1] > high) return i;
    for (std::size_t k = 2; k < length; ++k)
      if (s[i + k] < 0x80 || s[i + k] > 0xBF) return i;
    i += length;
  }
  return std::nullopt;
}

Status CheckJsonBody(std::string_view content_type, std::string_view body) {
  if (body.empty()) return OkStatus();
  const std::size_t semicolon = content_type.find(';');
  const std::string media = Lower(Trim(content_type.substr(0, semicolon)));
  bool json = media == "application/json";
  if (json && semicolon != std::string_view::npos) {
    std::string parameter = Lower(Trim(content_type.substr(semicolon + 1)));
    parameter.erase(std::remove(parameter.begin(), parameter.end(), '"'), parameter.end());
    json = parameter == "charset=utf-8";
  }
  if (!json) {
    std::string shown = content_type.empty() ? "none" : std::string(content_type.substr(0, 64));
    for (char& c : shown)
      if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
    return InvalidArgumentError("the request body must be application/json, not " + shown)
        .WithDetail("field", "Content-Type")
        .WithDetail("content_type", shown);
  }
  if (const auto bad = FirstInvalidUtf8(body))
    return InvalidArgumentError("the request body is not valid UTF-8 (byte " + std::to_string(*bad) + ")")
        .WithDetail("field", "body")
        .WithDetail("offset", std::to_string(*bad));
  StrictSax sax;
  const bool ok = nlohmann::json::sax_parse(body, &sax, nlohmann::json::input_format_t::json, /*strict=*/true,
                                            /*ignore_comments=*/false);
  if (!ok) return InvalidArgumentError("the request body is not strict JSON: " + sax.error).WithDetail("field", "body");
  return OkStatus();
}

RateLimiter::RateLimiter(double rate, double burst) : rate_(rate), burst_(burst) {
  ANCHORING_THROW_UNLESS(rate > 0 && burst >= 1, rate, burst);
}

long RateLimiter::Take(const std::string& client, TimePoint now) {
  std::lock_guard lock(mutex_);
  auto it = buckets_.find(client);
  if (it == buckets_.end()) {
    if (buckets_.size() >= kMaxClients) Evict(now);
    it = buckets_.emplace(client, Bucket{burst_, now}).first;
  }
  Bucket& b = it->second;
  const double elapsed = std::chrono::duration<double>(now - b.last).count();
  if (elapsed > 0) b.tokens = std::min(burst_, b.tokens + elapsed * rate_);
  b.last = std::max(b.last, now);
  if (b.tokens >= 1) {
    b.tokens -= 1;
    return 0;
  }
  return std::max(1L, static_cast<long>(std::ceil((1 - b.tokens) / rate_)));
}

void RateLimiter::Evict(TimePoint now) {
  // Full buckets carry no state worth keeping: a new bucket starts full.
  std::erase_if(buckets_, [&](const auto& entry) {
    return entry.second.tokens + std::chrono::duration<double>(now - entry.second.last).count() * rate_ >= burst_;
  });
  if (buckets_.size() < kMaxClients) return;
  auto oldest = std::min_element(buckets_.begin(), buckets_.end(),
                                 [](const auto& a, const auto& b) { return a.second.last < b.second.last; });
  buckets_.erase(oldest);
}

}  // namespace anchoring::server
