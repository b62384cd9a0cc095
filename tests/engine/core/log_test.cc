#include "anchoring/core/log.h"

#include <gtest/gtest.h>

#include <string>

namespace anchoring {
namespace {

// Restores the process's log level after each test.
class LogTest : public ::testing::Test {
 protected:
  void TearDown() override { SetLogLevel(saved_); }
  LogLevel saved_ = GetLogLevel();
};

TEST_F(LogTest, WritesOneLineWithTheLevelAndTheWholeChain) {
  SetLogLevel(LogLevel::kInfo);
  ::testing::internal::CaptureStderr();
  LOG_WARNING << "disk " << 93 << "% full";
  const std::string out = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(out.find("WARN"), std::string::npos) << out;
  EXPECT_NE(out.find("disk 93% full\n"), std::string::npos) << out;
  EXPECT_EQ(out.find('\n'), out.size() - 1) << out;
}

// Below the level, nothing is written and the streamed expressions are not
// even evaluated (a LOG_DEBUG costs nothing in production).
TEST_F(LogTest, BelowTheLevelNothingIsEvaluated) {
  SetLogLevel(LogLevel::kWarning);
  int evaluated = 0;
  auto count = [&] { return ++evaluated; };
  ::testing::internal::CaptureStderr();
  LOG_INFO << "never " << count();
  LOG_DEBUG << count();
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(evaluated, 0);
}

// The macro is one expression, so it can be the body of an unbraced if with
// an else (the if/else macro it replaced drew -Wdangling-else there).
TEST_F(LogTest, AnElseAfterItBelongsToTheEnclosingIf) {
  SetLogLevel(LogLevel::kInfo);
  bool took_else = false;
  ::testing::internal::CaptureStderr();
  const bool condition = false;
  if (condition)
    LOG_ERROR << "not written";
  else
    took_else = true;
  EXPECT_TRUE(took_else);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

}  // namespace
}  // namespace anchoring
