// The transport's security rules as pure functions (server/src/security.h):
// the token comparison, the bearer check, the UTF-8 and strict JSON checks,
// and the per-client token bucket driven by explicit times (no sleeping).
#include "security.h"

#include <gtest/gtest.h>

#include <string>

#include "errors.h"

namespace anchoring::server {
namespace {

constexpr const char* kToken = "s3cret-token-0123456789";

TEST(SecurityTest, ConstantTimeEqualsComparesWholeStrings) {
  EXPECT_TRUE(ConstantTimeEquals(kToken, kToken));
  EXPECT_FALSE(ConstantTimeEquals("s3cret-token-012345678", kToken));    // a prefix
  EXPECT_FALSE(ConstantTimeEquals("s3cret-token-01234567890", kToken));  // longer
  EXPECT_FALSE(ConstantTimeEquals("S3cret-token-0123456789", kToken));
  EXPECT_FALSE(ConstantTimeEquals("", kToken));
  EXPECT_TRUE(ConstantTimeEquals("", ""));
  EXPECT_FALSE(ConstantTimeEquals(std::string("s3cret-token-0123456789\0", 24), kToken));
}

TEST(SecurityTest, BearerCheck) {
  EXPECT_TRUE(CheckBearer("", "").ok()) << "no token configured: writes are open";
  EXPECT_TRUE(CheckBearer(std::string("Bearer ") + kToken, kToken).ok());
  EXPECT_TRUE(CheckBearer(std::string("bearer  ") + kToken + " ", kToken).ok());
  const Status missing = CheckBearer("", kToken);
  EXPECT_EQ(missing.code(), StatusCode::kUnauthenticated);
  EXPECT_EQ(HttpStatusFor(missing), 401);
  EXPECT_EQ(missing.details().at("field"), "Authorization");
  EXPECT_EQ(CheckBearer(std::string("Basic ") + kToken, kToken).code(), StatusCode::kUnauthenticated);
  EXPECT_EQ(CheckBearer(kToken, kToken).code(), StatusCode::kUnauthenticated);
  const Status wrong = CheckBearer("Bearer guess", kToken);
  EXPECT_EQ(wrong.code(), StatusCode::kPermissionDenied);
  EXPECT_EQ(HttpStatusFor(wrong), 403);
  EXPECT_EQ(wrong.message().find("guess"), std::string::npos) << "never echo a token";
}

TEST(SecurityTest, TokenSyntax) {
  EXPECT_TRUE(CheckTokenSyntax("").ok());
  EXPECT_TRUE(CheckTokenSyntax(kToken).ok());
  EXPECT_EQ(CheckTokenSyntax("short").details().at("field"), "token");
  EXPECT_FALSE(CheckTokenSyntax("has a space in the middle").ok());
  EXPECT_FALSE(CheckTokenSyntax(std::string(257, 'a')).ok());
}

TEST(SecurityTest, Utf8) {
  EXPECT_EQ(FirstInvalidUtf8("plain ascii"), std::nullopt);
  EXPECT_EQ(FirstInvalidUtf8("caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x8d\xb2"), std::nullopt);  // é € 🍲
  EXPECT_EQ(FirstInvalidUtf8("ab\xff"), 2u);
  EXPECT_EQ(FirstInvalidUtf8("\xc3"), 0u);                // truncated
  EXPECT_EQ(FirstInvalidUtf8("a\x80"), 1u);               // a lone continuation byte
  EXPECT_EQ(FirstInvalidUtf8("\xc0\xaf"), 0u);            // overlong '/'
  EXPECT_EQ(FirstInvalidUtf8("\xe0\x80\xaf"), 0u);        // overlong '/'
  EXPECT_EQ(FirstInvalidUtf8("x\xed\xa0\x80"), 1u);       // a surrogate, U+D800
  EXPECT_EQ(FirstInvalidUtf8("\xf4\x90\x80\x80"), 0u);    // above U+10FFFF
  EXPECT_EQ(FirstInvalidUtf8("\xe2\x82"), 0u);
}

TEST(SecurityTest, JsonBodyChecks) {
  EXPECT_TRUE(CheckJsonBody("", "").ok()) << "an empty body has nothing to check";
  EXPECT_TRUE(CheckJsonBody("application/json", R"({"text": "caf\u00e9", "n": [1, 2.5, null]})").ok());
  EXPECT_TRUE(CheckJsonBody("Application/JSON; charset=UTF-8", "{}").ok());
  const Status type = CheckJsonBody("text/plain", "{}");
  EXPECT_EQ(HttpStatusFor(type), 415);
  EXPECT_EQ(type.message(), "the request body must be application/json, not text/plain");
  EXPECT_EQ(HttpStatusFor(CheckJsonBody("", "{}")), 415);
  EXPECT_EQ(HttpStatusFor(CheckJsonBody("application/json; charset=latin1", "{}")), 415);
  EXPECT_EQ(CheckJsonBody("application/json", "{\"t\": \"\xff\"}").message(),
            "the request body is not valid UTF-8 (byte 7)");
  EXPECT_EQ(CheckJsonBody("application/json", R"({"a": 1, "a": 2})").message(),
            "the request body is not strict JSON: the key 'a' is given twice");
  EXPECT_TRUE(CheckJsonBody("application/json", R"({"a": {"a": 1}})").ok()) << "the same key in another object";
  EXPECT_EQ(CheckJsonBody("application/json", R"({"a": 1} x)").message(),
            "the request body is not strict JSON: syntax error at byte 9");
  EXPECT_FALSE(CheckJsonBody("application/json", "{\"a\": 1 /* no */}").ok()) << "no comments";
  EXPECT_FALSE(CheckJsonBody("application/json", "[NaN]").ok());
  EXPECT_FALSE(CheckJsonBody("application/json", "[1e999]").ok());
  EXPECT_EQ(CheckJsonBody("application/json", std::string(65, '[') + std::string(65, ']')).message(),
            "the request body is not strict JSON: nesting is deeper than 64");
  EXPECT_TRUE(CheckJsonBody("application/json", std::string(64, '[') + std::string(64, ']')).ok());
  EXPECT_EQ(CheckJsonBody("application/json", "{").details().at("field"), "body");
}

// burst 2, then one request a second; Retry-After rounds up.
TEST(SecurityTest, RateLimiterIsATokenBucketPerClient) {
  RateLimiter limiter(/*rate=*/1, /*burst=*/2);
  const RateLimiter::TimePoint t0{};
  EXPECT_EQ(limiter.Take("10.0.0.1", t0), 0);
  EXPECT_EQ(limiter.Take("10.0.0.1", t0), 0);
  EXPECT_EQ(limiter.Take("10.0.0.1", t0), 1);
  EXPECT_EQ(limiter.Take("10.0.0.2", t0), 0) << "another client has its own bucket";
  EXPECT_EQ(limiter.Take("10.0.0.1", t0 + std::chrono::milliseconds(500)), 1);
  EXPECT_EQ(limiter.Take("10.0.0.1", t0 + std::chrono::milliseconds(1000)), 0);
  EXPECT_EQ(limiter.Take("10.0.0.1", t0 + std::chrono::milliseconds(1000)), 1);
  EXPECT_EQ(limiter.Take("10.0.0.1", t0 + std::chrono::seconds(100)), 0) << "refills up to the burst only";
  EXPECT_EQ(limiter.Take("10.0.0.1", t0 + std::chrono::seconds(100)), 0);
  EXPECT_EQ(limiter.Take("10.0.0.1", t0 + std::chrono::seconds(100)), 1);
  RateLimiter slow(/*rate=*/0.1, /*burst=*/1);
  EXPECT_EQ(slow.Take("a", t0), 0);
  EXPECT_EQ(slow.Take("a", t0), 10);
}

// Memory stays bounded however many addresses a client spoofs or rotates.
TEST(SecurityTest, RateLimiterForgetsIdleClientsWhenFull) {
  RateLimiter limiter(/*rate=*/1, /*burst=*/1);
  const RateLimiter::TimePoint t0{};
  for (std::size_t i = 0; i < RateLimiter::kMaxClients; ++i) EXPECT_EQ(limiter.Take("c" + std::to_string(i), t0), 0);
  EXPECT_EQ(limiter.Take("c0", t0), 1) << "c0 is still remembered";
  EXPECT_EQ(limiter.Take("new", t0), 0) << "a full table makes room";
  EXPECT_EQ(limiter.Take("new", t0), 1);
}

}  // namespace
}  // namespace anchoring::server
