// Status and Result<T>: how every expected failure travels in anchord.
//
// Shaped like absl::Status / absl::StatusOr (see ../shared/STYLE.md §6): a closed
// set of codes with absl's meanings, a message written for whoever reads it, and
// optional details (field names and values) that the API edge turns into the
// JSON error's "details" object. Codes know nothing of HTTP; server/ maps them.
//
// Value types; thread-compatible (a const Status may be read from any thread).
#ifndef ANCHORING_CORE_STATUS_H_
#define ANCHORING_CORE_STATUS_H_

#include <cassert>
#include <map>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace anchoring {

/// The closed set of failure kinds, copied from absl::StatusCode with the same
/// meanings. Choose the most specific one.
enum class StatusCode {
  kOk = 0,
  kCancelled = 1,
  kUnknown = 2,
  kInvalidArgument = 3,
  kDeadlineExceeded = 4,
  kNotFound = 5,
  kAlreadyExists = 6,
  kPermissionDenied = 7,
  kResourceExhausted = 8,
  kFailedPrecondition = 9,
  kAborted = 10,
  kOutOfRange = 11,
  kUnimplemented = 12,
  kInternal = 13,
  kUnavailable = 14,
  kDataLoss = 15,
  kUnauthenticated = 16,
};

/// "INVALID_ARGUMENT" for kInvalidArgument, and so on (google.rpc.Code names).
std::string_view StatusCodeName(StatusCode code);

/// Success, or a failure with a code, a message and named details.
class Status {
 public:
  /// An OK status.
  Status() = default;
  /// A failure (or OK when code is kOk, in which case message is dropped).
  Status(StatusCode code, std::string message);

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  /// Named values that explain the failure, e.g. {"field": "/rate"}.
  const std::map<std::string, std::string>& details() const { return details_; }

  /// Returns a copy with one more detail; for chaining at the failure site.
  Status WithDetail(std::string key, std::string value) const&;
  Status WithDetail(std::string key, std::string value) &&;

  /// "NOT_FOUND: anchor 'a-42' does not exist", or "OK".
  std::string ToString() const;

  friend bool operator==(const Status& a, const Status& b) {
    return a.code_ == b.code_ && a.message_ == b.message_ && a.details_ == b.details_;
  }

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
  std::map<std::string, std::string> details_;
};

std::ostream& operator<<(std::ostream& os, const Status& status);

inline Status OkStatus() { return Status(); }
inline Status InvalidArgumentError(std::string m) { return {StatusCode::kInvalidArgument, std::move(m)}; }
inline Status NotFoundError(std::string m) { return {StatusCode::kNotFound, std::move(m)}; }
inline Status AlreadyExistsError(std::string m) { return {StatusCode::kAlreadyExists, std::move(m)}; }
inline Status FailedPreconditionError(std::string m) { return {StatusCode::kFailedPrecondition, std::move(m)}; }
inline Status ResourceExhaustedError(std::string m) { return {StatusCode::kResourceExhausted, std::move(m)}; }
inline Status UnavailableError(std::string m) { return {StatusCode::kUnavailable, std::move(m)}; }
inline Status OutOfRangeError(std::string m) { return {StatusCode::kOutOfRange, std::move(m)}; }
inline Status UnimplementedError(std::string m) { return {StatusCode::kUnimplemented, std::move(m)}; }
inline Status InternalError(std::string m) { return {StatusCode::kInternal, std::move(m)}; }
inline Status DataLossError(std::string m) { return {StatusCode::kDataLoss, std::move(m)}; }
inline Status AbortedError(std::string m) { return {StatusCode::kAborted, std::move(m)}; }
inline Status DeadlineExceededError(std::string m) { return {StatusCode::kDeadlineExceeded, std::move(m)}; }
inline Status CancelledError(std::string m) { return {StatusCode::kCancelled, std::move(m)}; }
inline Status UnauthenticatedError(std::string m) { return {StatusCode::kUnauthenticated, std::move(m)}; }
inline Status PermissionDeniedError(std::string m) { return {StatusCode::kPermissionDenied, std::move(m)}; }

/// Thrown when a programmer misuses a public entry point (Drake style); never
/// used for expected failures, which are Status values.
class ProgrammerError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

/// A value of type T, or the Status that explains why there is none.
/// Constructing a Result from an OK Status is a programmer error.
template <typename T>
class Result {
 public:
  Result(T value) : state_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Status status) : state_(std::move(status)) {  // NOLINT: implicit by design
    if (std::get<Status>(state_).ok()) throw ProgrammerError("Result constructed from an OK Status");
  }

  bool ok() const { return std::holds_alternative<T>(state_); }
  /// OK when a value is held.
  Status status() const { return ok() ? OkStatus() : std::get<Status>(state_); }

  /// The value; throws ProgrammerError when there is none (check ok() first).
  const T& value() const& { Check(); return std::get<T>(state_); }
  T& value() & { Check(); return std::get<T>(state_); }
  T&& value() && { Check(); return std::get<T>(std::move(state_)); }

  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  T&& operator*() && { return std::move(*this).value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

  /// The value, or fallback when there is none.
  T value_or(T fallback) const& { return ok() ? std::get<T>(state_) : std::move(fallback); }

 private:
  void Check() const {
    if (!ok()) throw ProgrammerError("Result has no value: " + std::get<Status>(state_).ToString());
  }
  std::variant<T, Status> state_;
};

namespace internal {
template <typename... Args>
std::string StreamAll(const Args&... args) {
  std::ostringstream os;
  ((os << args << ' '), ...);
  return os.str();
}
}  // namespace internal

}  // namespace anchoring

#define ANCHORING_CONCAT_INNER_(a, b) a##b
#define ANCHORING_CONCAT_(a, b) ANCHORING_CONCAT_INNER_(a, b)

/// Returns the Status from the enclosing function unless it is OK.
#define ANCHORING_RETURN_IF_ERROR(expr)                  \
  do {                                                   \
    ::anchoring::Status anchoring_status_ = (expr);      \
    if (!anchoring_status_.ok()) return anchoring_status_; \
  } while (0)

/// `ANCHORING_ASSIGN_OR_RETURN(T x, Compute());` unwraps a Result<T> or returns its Status.
#define ANCHORING_ASSIGN_OR_RETURN(lhs, expr) \
  ANCHORING_ASSIGN_OR_RETURN_IMPL_(ANCHORING_CONCAT_(anchoring_result_, __LINE__), lhs, expr)
#define ANCHORING_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                                    \
  if (!tmp.ok()) return tmp.status();                   \
  lhs = std::move(tmp).value()

/// Throws ProgrammerError naming the condition and the offending values.
#define ANCHORING_THROW_UNLESS(cond, ...)                                                   \
  do {                                                                                      \
    if (!(cond))                                                                            \
      throw ::anchoring::ProgrammerError(std::string("failed: " #cond " with ") +          \
                                         ::anchoring::internal::StreamAll(__VA_ARGS__) +    \
                                         "at " __FILE__ ":" + std::to_string(__LINE__));   \
  } while (0)

#endif  // ANCHORING_CORE_STATUS_H_
