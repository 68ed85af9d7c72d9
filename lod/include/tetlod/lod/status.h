// Status and StatusOr: how every tetlod module reports failure on untrusted input.
// A broken caller contract is an assert; a bad file, config or mesh is a Status whose message
// names the file, the line or byte offset, and what was expected. No exception leaves a module.
#pragma once

#include <cassert>
#include <optional>
#include <string>
#include <utility>

namespace tetlod {

/// What went wrong, coarse enough for a caller to branch on.
enum class StatusCode {
  kOk = 0,
  kInvalidArgument,  ///< a parameter or option outside its allowed range
  kIoError,          ///< the file system refused (missing file, permission, full disk)
  kParseError,       ///< malformed text or binary content
  kTruncated,        ///< the file ends before the data it announces
  kUnsupported,      ///< a valid but unsupported variant (version, datatype, element type)
  kOutOfRange,       ///< an index or count outside what the data allows
  kNonFinite,        ///< NaN or infinite coordinate or value
  kInvalidMesh,      ///< a mesh that breaks the invariants a caller requires
  kNotLayered,       ///< a mesh given to a layered method that is not layered
  kUnreachable,      ///< valid input, but the result asked for cannot be reached (a rate too
                     ///< high for a tiny input, a local step that cannot be completed)
  kInternal,         ///< a bug in tetlod: please report it
};

/// Short stable name of a code, e.g. "parse_error".
const char* statusCodeName(StatusCode code);

/// Result of an operation: ok, or a code with a human-readable message.
class Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}
  static Status ok() { return Status(); }

  bool isOk() const { return code_ == StatusCode::kOk; }
  explicit operator bool() const { return isOk(); }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  /// "parse_error: mesh.msh:12: expected 4 node indices" (or "ok").
  std::string toString() const;
  /// Returns a copy whose message is prefixed with `context` + ": ".
  Status withContext(const std::string& context) const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

/// A value or the Status explaining why there is none.
template <typename T>
class StatusOr {
 public:
  StatusOr(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design
  StatusOr(Status status) : status_(std::move(status)) {  // NOLINT: implicit by design
    assert(!status_.isOk() && "StatusOr needs an error status or a value");
  }

  bool isOk() const { return status_.isOk(); }
  explicit operator bool() const { return isOk(); }
  const Status& status() const { return status_; }
  /// Precondition: isOk().
  T& value() & { assert(isOk()); return *value_; }
  const T& value() const& { assert(isOk()); return *value_; }
  T&& value() && { assert(isOk()); return std::move(*value_); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  Status status_;
  std::optional<T> value_;
};

}  // namespace tetlod

/// Returns early from the enclosing function when `expr` (a Status) is not ok.
#define TETLOD_RETURN_IF_ERROR(expr)          \
  do {                                        \
    ::tetlod::Status tetlod_status_ = (expr); \
    if (!tetlod_status_.isOk()) return tetlod_status_; \
  } while (0)
