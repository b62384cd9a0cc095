#include "anchoring/core/status.h"

#include <gtest/gtest.h>

namespace anchoring {
namespace {

Result<int> Half(int x) {
  if (x % 2 != 0) return InvalidArgumentError("odd").WithDetail("x", std::to_string(x));
  return x / 2;
}

Result<int> Quarter(int x) {
  ANCHORING_ASSIGN_OR_RETURN(int half, Half(x));
  ANCHORING_ASSIGN_OR_RETURN(int quarter, Half(half));
  return quarter;
}

// A failure keeps its code, message and details through ASSIGN_OR_RETURN.
TEST(StatusTest, PropagatesTheFirstFailure) {
  EXPECT_EQ(*Quarter(8), 2);
  const Status s = Quarter(6).status();
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "odd");
  EXPECT_EQ(s.details().at("x"), "3");
  EXPECT_EQ(s.ToString(), "INVALID_ARGUMENT: odd");
}

TEST(StatusTest, OkDropsMessageAndDetails) {
  const Status ok = Status(StatusCode::kOk, "ignored").WithDetail("k", "v");
  EXPECT_TRUE(ok.ok());
  EXPECT_EQ(ok.message(), "");
  EXPECT_TRUE(ok.details().empty());
  EXPECT_EQ(ok.ToString(), "OK");
}

// Reading the value of a failed Result is a programmer error, not a crash.
TEST(StatusTest, ValueOfFailureThrows) {
  Result<int> r = NotFoundError("nope");
  EXPECT_FALSE(r.ok());
  EXPECT_THROW(r.value(), ProgrammerError);
  EXPECT_EQ(r.value_or(7), 7);
  const Status ok;
  EXPECT_THROW(Result<int>{ok}, ProgrammerError);
}

TEST(StatusTest, CodeNamesAreGoogleRpcNames) {
  EXPECT_EQ(StatusCodeName(StatusCode::kFailedPrecondition), "FAILED_PRECONDITION");
  EXPECT_EQ(StatusCodeName(StatusCode::kResourceExhausted), "RESOURCE_EXHAUSTED");
  EXPECT_EQ(StatusCodeName(StatusCode::kDataLoss), "DATA_LOSS");
}

TEST(StatusTest, ThrowUnlessNamesTheValues) {
  try {
    const int max_anchors = -1;
    ANCHORING_THROW_UNLESS(max_anchors > 0, max_anchors);
    FAIL() << "did not throw";
  } catch (const ProgrammerError& e) {
    EXPECT_NE(std::string(e.what()).find("max_anchors > 0 with -1"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace anchoring
