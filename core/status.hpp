// Error values of sonarmap: a Status (ok or code + message) and Result<T> (a value or a Status).
// Bad data is never an exception across a component boundary and never a print: readers return
// a Result whose message names the file, the line or scan, and what was expected.
#pragma once

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace sonarmap {

enum class ErrorCode {
    kOk = 0,
    kInvalidArgument = 1,  // the caller passed something that cannot be used
    kNotFound = 2,         // a file or key that must exist does not
    kParseError = 3,       // a file exists but its content is malformed
    kIoError = 4,          // the operating system refused a read or a write
    kOutOfRange = 5,       // a value outside what the model supports
    kInternal = 6,         // a bug in sonarmap
};

[[nodiscard]] const char* ErrorCodeName(ErrorCode code);

class [[nodiscard]] Status {
  public:
    Status() = default;  // ok
    Status(ErrorCode code, std::string message) : code_(code), message_(std::move(message)) {}

    static Status Ok() { return {}; }

    bool ok() const { return code_ == ErrorCode::kOk; }
    ErrorCode code() const { return code_; }
    const std::string& message() const { return message_; }
    // "parse error: scans/index.csv:4: timestamp 2.0 is not after 2.2".
    std::string ToString() const;

  private:
    ErrorCode code_ = ErrorCode::kOk;
    std::string message_;
};

inline Status InvalidArgument(std::string message) {
    return {ErrorCode::kInvalidArgument, std::move(message)};
}
inline Status NotFound(std::string message) { return {ErrorCode::kNotFound, std::move(message)}; }
inline Status ParseError(std::string message) {
    return {ErrorCode::kParseError, std::move(message)};
}
inline Status IoError(std::string message) { return {ErrorCode::kIoError, std::move(message)}; }
inline Status OutOfRange(std::string message) {
    return {ErrorCode::kOutOfRange, std::move(message)};
}

// A value of type T, or the Status that says why there is none.
template <typename T>
class [[nodiscard]] Result {
  public:
    Result(T value) : data_(std::move(value)) {}        // NOLINT(google-explicit-constructor)
    Result(Status status) : data_(std::move(status)) {  // NOLINT(google-explicit-constructor)
        assert(!std::get<Status>(data_).ok() && "a Result holding no value needs an error");
    }

    bool ok() const { return std::holds_alternative<T>(data_); }
    const Status& status() const {
        static const Status kOk;
        return ok() ? kOk : std::get<Status>(data_);
    }
    const T& value() const& {
        assert(ok());
        return std::get<T>(data_);
    }
    T& value() & {
        assert(ok());
        return std::get<T>(data_);
    }
    T&& value() && {
        assert(ok());
        return std::get<T>(std::move(data_));
    }
    const T& operator*() const& { return value(); }
    T& operator*() & { return value(); }
    const T* operator->() const { return &value(); }
    T* operator->() { return &value(); }

  private:
    std::variant<T, Status> data_;
};

}  // namespace sonarmap

// Returns the Status of `expr` from the enclosing function when it is an error.
#define SONARMAP_RETURN_IF_ERROR(expr)                       \
    do {                                                     \
        ::sonarmap::Status sonarmap_status_ = (expr);        \
        if (!sonarmap_status_.ok()) return sonarmap_status_; \
    } while (false)
